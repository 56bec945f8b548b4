# Parameters of the scene_flow nodelet (fluid_in_video/SceneFlow); see docs/flow.md.
# Optical flow (per camera, on the segmented images)
flow_method: dis             # dis_ultrafast | dis_fast | dis_medium | dis_fine | dis_vr | dis | sparse_to_dense | rlof | deepflow | tvl1 | farneback
mask_mode: fill              # none | fill (background replaced by the mean foreground grey) | weight
mask_dilate: 2               # px, masks dilated before use
weight_radius: 4             # px, confidence ramp of mask_mode=weight
fb_sigma: 0.5                # px, confidence = exp(-e^2 / (2 sigma^2)) of the forward-backward error e
fb_max_error: 1.5            # px, confidence 0 beyond this
vr_iterations: 5             # extra variational refinement iterations (dis_vr only)
temporal_prior: true         # DIS back ends: the previous pair's flow, extrapolated at constant velocity, as the initial flow (chosen leave-one-out; end to end docs/flow.md)
fb_fill: false               # forward-backward inconsistent flow on the mask interpolated from the consistent flow; the confidence stays 0 there (docs/flow.md)
fb_fill_scale: 1.0           # fb_fill's interpolation on the image resized by this (0.5: half resolution, cheaper)
# Scene flow
use_left: true
use_right: true
depth_tolerance: 0.03        # fraction of z, vertex-vs-depth visibility test
discontinuity_threshold: 0.05  # fraction of z, max depth range in the window
discontinuity_radius: 8      # px, half window (discontinuity test and depth fit): chosen end to end on lamp_walker + walker (docs/flow.md)
depth_fit: true              # robust plane fit of the depth windows at t and t+-1 (averages stereo noise)
max_outlier_fraction: 0.1    # window share invalid / off the median before it counts as a discontinuity
min_confidence: 0.05         # flow confidence below this: camera not used for the vertex
max_camera_disagreement: 0.02  # m, left/right displacement predictions further apart: unmeasured
max_speed: 4.0               # m/s, faster: unmeasured (an occlusion artefact: a far object's vertex landing on a near one)
difference: backward         # backward (t-1 -> t, no latency) | forward (t -> t+1, one frame latency)
queue_size: 60               # synchroniser queue (pairs): live, the images wait here for the slower masks/depth/mesh (4 s at 15 pairs/s)
max_frame_gap: 1.0           # s, larger stamp gap: new sequence
flush_timeout: 1.0           # s (wall), forward mode: last frame flushed unmeasured after this
marker_stride: 10            # every n-th measured vertex gets an arrow on /fiv/markers/scene_flow
marker_scale: 0.1            # s, arrow length = velocity * scale
