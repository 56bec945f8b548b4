# fluid_in_video/Segmentation (private parameters). Defaults = the core structs'.
backend: background_cut        # background_cut | mog2
background_frames: 5           # frames of the empty scene at the start (models trained on the pairs stamped in them)
frame_period: 0.0              # s between frames, 0 = estimated from the pair and camera_info stamps (set it for live sources that drop at start)
background_duration: 0.0       # s after the first stamp that are background, 0 = background_frames x frame period
restore_background: true       # a (re)started node whose first pair is past the recorded background restores the saved model
use_geometry: true             # background_cut: the background's disparity (graph-cut stereo of the mean background pair) as evidence: cast shadows and flicker stay background (false = colour only)
geometry_max_disparity: 63     # px, largest disparity of that background stereo (the stereo stage's max_disparity)
background_cache_dir: ""       # where the background pairs are saved, "" = this run's ROS log folder (~/.ros/log/<run_id>/fluid_in_video)
queue_size: 10                 # synchroniser queue, pairs
approximate_sync: false        # a pair has identical stamps
# Background Cut (Sun et al. 2006); live: rosrun rqt_reconfigure rqt_reconfigure (config/Segmentation.cfg)
bc_gmm_components: 8           # global background colour GMM components
bc_gmm_samples: 6000           # pixels sampled from the background frames for it
bc_min_sigma: 4.0              # grey levels, floor of the per-pixel standard deviation
bc_mix_alpha: 0.1              # weight of the global GMM in the background likelihood (rest: per-pixel model)
bc_fg_components: 5            # foreground GMM components (learned from the previous frame)
bc_fg_min_pixels: 200          # fewer confident foreground pixels: uniform foreground density
bc_fg_uniform_weight: 0.2      # weight of the uniform density in the foreground likelihood
bc_lambda: 8.0                 # contrast term weight (-log likelihood units)
bc_attenuation_k: 5.0          # background-edge attenuation K
bc_attenuation_sigma_z: 10.0   # grey levels, attenuation sigma_z
bc_min_blob_area: 30           # pixels, smaller foreground components removed
# MOG2 (OpenCV BackgroundSubtractorMOG2)
mog2_history: 500              # frames
mog2_var_threshold: 16.0       # squared Mahalanobis distance
mog2_learning_rate: 0.0        # after the background frames (0 = frozen, -1 = automatic)
mog2_open_size: 3              # pixels, morphological opening (0 = off)
mog2_min_blob_area: 30         # pixels
