# Completion stage (CompletionNodelet), paper §3.4 / §4.2 / §4.3. Units in the comments;
# the defaults are the core structs' defaults (docs/completion.md explains each).
input: scene_flow               # scene_flow | visible_mesh | points (PointCloud2 with normals)
queue_size: 60                  # frames in the ExactTime synchroniser (live: the images wait for the slower scene flow)
max_frame_gap: 2.0              # s: a larger stamp gap (or a jump back) restarts from stereo only
marker_stride: 20               # every n-th vertex gets a velocity arrow
marker_scale: 0.2               # s: arrow length = velocity * this (m)

# Screened Poisson surface completion on a regular grid
resolution: 72                  # cells along the longest side of the solve domain
padding: 0.15                   # domain margin, fraction of the points' extent
hidden_depth: 0.6               # extra domain depth behind the points, fraction of their extent
screening: 4.0                  # screening weight alpha
cg_tolerance: 1.0e-5            # relative CG residual per level
cg_max_iterations: 400          # per level
coarse_levels: 2                # coarse-to-fine levels below the finest
min_points: 20                  # fewer oriented points: error, previous shape kept

# Viewing-line points of the left silhouette (§3.4)
viewing_line_step: 2            # pixels between sampled contour pixels
viewing_line_depth_fraction: 0.8  # line length behind the contour, fraction of the local silhouette half-width
viewing_line_max_samples: 24    # points per line at most
viewing_line_weight: 1.0        # relative to a stereo point
viewing_lines_every_frame: false  # also when a prediction exists
# Crease prior (box edges): hidden face at a right angle to the visible face (surface_completion.h)
crease_prior: true
crease_probe_fraction: 0.2      # probe distance inward, fraction of the local silhouette half-width
crease_max_bend_deg: 5.0        # degrees: median chord bend below this = a straight face
crease_min_angle_deg: 20.0      # degrees: the visible face at least this far off the ray
crease_length_factor: 2.0       # hidden face length, in units of the smooth viewing-line length
# Central-symmetry prior (surface_completion.h symmetryPoints): a point-symmetric silhouette's
# visible points reflected through the estimated body centre become hidden-side points.
symmetry_prior: true
symmetry_min_iou: 0.85          # silhouette IoU with its 180-degree rotation needed
symmetry_weight: 2.0            # reflected point relative to a stereo point
symmetry_min_behind: 0.01       # m: a reflected point must lie this far behind the visible depth
symmetry_every_frame: true      # also with a prediction (keeps the hidden side from drifting)

# Shape prediction (§4.3)
use_prediction: true
carve: true                     # by the left and right silhouettes
predicted_weight: 0.5           # advected vertex relative to a stereo point
stereo_override_depth: 0.03     # m: predicted vertices in front of stereo depth + this are replaced by stereo
stereo_override_px: 2           # pixels: stereo search window around a predicted vertex
visible_radius: 0.02            # m: vertices within this of a stereo point are flagged visible
min_stereo_points: 50           # fewer: stereo missing, prediction published
max_prediction_distance: 0.08   # m: median stereo-to-prediction distance above this: prediction published
min_component_vertices: 30      # smaller components are dropped
preserve_volume: false          # keep the enclosed volume near the first frame's (paper §8)
volume_tolerance: 0.02          # relative

# Velocity completion (§4.2)
velocity_match_radius: 0.02     # m: nearest measured scene-flow vertex within this gives the velocity
velocity_laplacian_weight: 1.0e-2  # regulariser weight relative to the rigidity term
velocity_tolerance: 1.0e-6      # relative CG residual
velocity_max_iterations: 2000

# Implicit input (input: implicit; implicit_input.h)
implicit_topic: object_field       # fluid_in_video/VoxelGrid
implicit_convention: auto       # auto (from quantity: level_set/sdf -> sdf, else indicator) | sdf | indicator
implicit_iso: 0.5               # indicator level (sdf: 0)
implicit_icp_iterations: 20     # rigid ICP per component against the previous mesh (velocities)
implicit_max_match_distance: 0.1  # m: ICP correspondences farther than this are ignored
