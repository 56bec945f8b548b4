# Visual-hull path of the completion stage (VisualHullNodelet, paper §7), for multi-camera bags
# from fiv_make_multicam_bag. Units in the comments.
cameras: [cam1, cam2, cam3, cam4]   # topics /<name>/image_raw and /<name>/camera_info
world_frame: fiv_world              # tf frame of the output mesh (z up)
background_frames: 30               # leading frames per camera (empty scene) for the median background
threshold: 30.0                     # grey levels: foreground when a channel differs more
morph_px: 2                         # pixels, opening + closing radius of the silhouettes
min_area: 400                       # pixels: smaller silhouette blobs dropped
voxel_size: 0.03                    # m, fine carving pass
coarse_voxel_size: 0.08             # m, coarse pass over the box of the camera centres
margin: 0.2                         # m around the coarse result
floor_z: 0.0                        # m, lowest world z carved (the floor; floor shadows would pierce it)
max_misses: 0                       # cameras allowed to see background at an occupied voxel
max_pending: 20                     # stamps waiting for all cameras before the oldest is dropped
estimate_velocities: true           # per-camera optic flow to the previous frame + its hull (hull_velocity.h), velocity completion for the rest
max_velocity_gap: 1.0               # s: a larger gap to the previous frame gives zero velocities
max_hold_gap: 1.0                   # s: a bad frame (empty silhouette in some camera, missing camera_info/tf, hull carved away) keeps the previous shape while the last hull is at most this old, else an empty mesh
marker_stride: 20                   # every n-th vertex gets a velocity arrow on /fiv/markers/completion
marker_scale: 0.2                   # s: arrow length = velocity * scale (m)
