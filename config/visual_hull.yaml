# Visual-hull stage (completion/visual_hull_stage.h, fluid_in_video/VisualHull, paper §7), for
# multi-camera bags from fiv_make_multicam_bag. Units in the comments.
cameras: [cam1, cam2, cam3, cam4]   # topics <camera_namespace><name>/image_raw and .../camera_info
world_frame: fiv_world              # tf frame of the output mesh (z up)
camera_namespace: ""                # "" = the nodelet's namespace; completion.launch sets "/" (the bag's /camN topics)
max_pending: 20                     # stamps waiting for all cameras before the oldest is dropped
background_frames: 30               # leading frames of the empty scene (by stamp): the per-camera segmenters learn them
frame_period: 0.0                   # s between frames, 0 = estimated from the image and camera_info stamps
background_duration: 0.0            # s after the first stamp that are background, 0 = background_frames x frame period
# Silhouettes: one segmenter per camera, the segmentation stage's (keys as in config/segmentation.yaml)
backend: background_cut             # background_cut | mog2
bc_gmm_components: 8                # global background colour GMM components
bc_gmm_samples: 6000                # pixels sampled from the background frames for it
bc_min_sigma: 4.0                   # grey levels, floor of the per-pixel standard deviation
bc_mix_alpha: 0.1                   # weight of the global GMM in the background likelihood
bc_fg_components: 5                 # foreground GMM components (learned from the previous frame)
bc_fg_min_pixels: 200               # fewer confident foreground pixels: uniform foreground density
bc_fg_uniform_weight: 0.2           # weight of the uniform density in the foreground likelihood
bc_lambda: 8.0                      # contrast term weight (-log likelihood units)
bc_attenuation_k: 5.0               # background-edge attenuation K
bc_attenuation_sigma_z: 10.0        # grey levels, attenuation sigma_z
bc_min_blob_area: 30                # pixels, smaller foreground components removed
mog2_history: 500                   # frames
mog2_var_threshold: 16.0            # squared Mahalanobis distance
mog2_learning_rate: 0.0             # after the background frames (0 = frozen, -1 = automatic)
mog2_open_size: 3                   # pixels, morphological opening (0 = off)
mog2_min_blob_area: 30              # pixels
min_area: 400                       # pixels: smaller silhouette components dropped before carving
# Carving
voxel_size: 0.03                    # m, fine carving pass
coarse_voxel_size: 0.08             # m, coarse pass over the box of the camera centres
margin: 0.2                         # m around the coarse result
floor_z: 0.0                        # m, lowest world z carved (the floor; floor shadows would pierce it)
max_misses: 0                       # cameras allowed to see background at an occupied voxel
estimate_velocities: true           # per-camera optic flow to the previous frame + its hull (hull_velocity.h), velocity completion for the rest
max_velocity_gap: 1.0               # s: a larger gap to the previous frame gives zero velocities
max_hold_gap: 1.0                   # s: a bad frame (empty silhouette in some camera, missing camera_info/tf, hull carved away) keeps the previous shape while the last hull is at most this old, else an empty mesh
marker_stride: 20                   # every n-th vertex gets a velocity arrow on markers/completion
marker_scale: 0.2                   # s: arrow length = velocity * scale (m)
