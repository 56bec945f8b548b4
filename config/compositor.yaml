# fluid_in_video/Compositor (paper §6). Units in brackets; defaults = fiv::render::CompositorParams.
# --- EGL / synchronisation ---
egl_platform: auto          # auto (hardware EGL device, then Mesa surfaceless, then software device) | device | surfaceless
camera_frame: stereo_left_optical  # used when camera_info has no frame_id
wait_for_fluid: true        # once /fiv/fluid/volume has delivered, a frame waits for the volume with its stamp
wait_for_depth: true        # once /fiv/depth has delivered, a frame waits for the depth with its stamp
sync_timeout: 5.0           # [s, wall] longest wait (keep below the lockstep player's timeout, 10 s); then the newest older inputs are used
queue_size: 10              # subscriber queues (offline runs use the lockstep player)
chain_stages: "segmentation stereo stereo_sgbm"  # a frame one of these reports dropped on /fiv/stats gets no depth or fluid: it is not waited for
background_min_disparity: 0.0  # [px] background disparities at or below are unknown
planar_background: true     # the background's planes (floor, walls: RANSAC in disparity) take their fitted depth
planar_background_disparity: 0.3  # [px] a background pixel this close to a plane in disparity is on it
light_from_background: true   # the highlight's light estimated from the background's shading on the first frame (else light_direction)
surface_voxel_size: 0.02    # [m] voxel of the level set made from /fiv/fluid/surface (when it is newer than the level_set volume)
surface_band_voxels: 3      # [voxels] exact-distance band of that level set
# --- liquid ---
ior: 1.33                   # index of refraction
absorption: [1.5, 0.45, 0.25]  # [1/m] Beer-Lambert per RGB channel inside the liquid (tint)
reflection_scale: 1.0       # multiplies the Fresnel reflectance (1 = physical, 0 = refraction only)
specular: 0.35              # light highlight strength
shininess: 300.0            # Phong exponent
max_trace_steps: 512        # sphere-tracing / in-liquid steps per ray
min_step_voxels: 0.25       # [voxels] smallest sphere-tracing step
max_internal_bounces: 3     # total internal reflections followed inside the liquid
continued_fade: 0.2         # [m] past a continued side face, its edge goes over to a flat pool within this (0 = each column goes on as it is)
extend_faces: [true, true, true, true, false, false]  # grid faces (x-, x+, y-, y+, z-, z+; fiv_world: z up) across which the liquid's edge cells continue (open sides of the domain)
# --- ray / scene depth map intersection ---
hierarchical_march: true    # exact per-pixel march over a min-depth pyramid; false: the fixed steps below + bisection
march_step_px: 2.0          # [px] fixed march: the projection moves this much per step
march_step: 0.1             # [m] fixed march: longest step (rays running along the view direction)
max_march_steps: 400        # march steps per secondary ray
bisection_steps: 6          # refinements of a surface crossing (false position) or of a fixed-march hit (bisection)
discontinuity_bias: true    # at a depth discontinuity take the colour of the far side
discontinuity_threshold: 0.1  # [m] depth jump treated as a discontinuity
far_side_offset_px: 1.5     # [px] how far into the far side the colour is fetched
near_plane: 0.01            # [m]
# --- smoke ---
smoke_extinction: 1.0       # extinction per unit density (density is in 1/m)
smoke_albedo: 0.8           # scattering / extinction
smoke_rgb: [0.9, 0.9, 0.92] # scattering colour
smoke_ambient: 0.25         # ambient light fraction
smoke_step_voxels: 0.5      # [voxels] ray-marching step
smoke_light_resolution: 64  # [cells per axis, at most] light transmittance volume (cost ~ n^4)
# --- light (left camera frame: x right, y down, z forward) ---
light_direction: [0.3, -1.0, -0.3]  # towards the light
light_rgb: [1.0, 1.0, 1.0]
