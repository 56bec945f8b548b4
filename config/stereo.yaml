# The stereo stage (fiv::stereo::StereoStageParams; fluid_in_video/Stereo and SgbmAdapter,
# fiv_batch). Defaults = the core structs' (test_param_agreement checks it). SGBM: config/sgbm.yaml.
method: graphcut               # graphcut | sgbm (OpenCV StereoSGBM, config/sgbm.yaml) | external (the SGBM adapter nodelet)
background_frames: 5           # frames of the empty scene at the start (background geometry from the mean of the pairs stamped in them)
frame_period: 0.0              # s between frames, 0 = estimated from the pair and camera_info stamps
background_duration: 0.0       # s after the first stamp that are background, 0 = background_frames x frame period
restore_background: true       # a (re)started node whose first pair is past the recorded background restores the saved disparity
background_cache_dir: ""       # where the background disparity is saved, "" = this run's ROS log folder
queue_size: 50                 # subscriber + synchroniser queue, pairs (the background stereo blocks for seconds)
approximate_sync: false        # graph cut only; a pair has identical stamps
background_margin: 1.5         # px: foreground disparity >= background disparity - margin
publish_markers: true          # /fiv/markers/stereo
# Graph cut (alpha expansion); live: rqt_reconfigure (config/Stereo.cfg; the SGBM adapter: triangulation only)
min_disparity: 0               # px, smallest label
max_disparity: 63              # px, largest label (64 labels with min_disparity 0)
data_term: bt_census           # bt | census | bt_census
data_truncation: 30            # cost units, truncation of the data cost
census_window: 5               # px, census window side (3, 5, 7)
census_weight: 3               # cost units per differing census bit
smoothness_lambda: 8           # cost units per label step and neighbour pair
smoothness_truncation: 2       # labels, truncated-linear smoothness (1 = Potts)
contrast_threshold: 8          # grey levels: closer neighbours get lambda * contrast_factor
contrast_factor: 3
max_cycles: 4                  # expansion cycles (stops earlier at convergence)
revisit_radius: 2              # px: after the first cycle a move revisits only pixels this close to a label change (< 0: exact)
refined_max_cycles: 1          # cycles at a level initialised by a coarser one (0 = max_cycles)
grid_maxflow: true             # max-flow: our grid Boykov-Kolmogorov (false: Debian's libmaxflow, the same cuts, slower)
threads: 1                     # strips solved in parallel and threads of the per-pixel phases (0 = all cores); 1 here: the other stages share the cores
coarse_to_fine: true           # half-resolution solve first when >= coarse_min_labels labels
coarse_radius: 1               # labels around the coarse solution (docs/stereo.md: 2 is 1.4x slower for 0.8 % fewer bad pixels on teddy)
coarse_min_labels: 20          # fewer labels are searched in full
coarse_level_min_labels: 16    # a half-resolution (or coarser) level with this many labels gets a coarser level too
candidate_margin: 5.0          # cost units: below the coarsest level of coarse-to-fine, drop labels whose 3x3-averaged data cost exceeds the best by more (0 = off)
candidate_labels: 0            # ... and / or keep only this many best labels per pixel (0 = all)
candidate_window: 3            # px, odd: window of that average
subpixel: true                 # parabola fit of a 5x5 SAD
subpixel_prefilter_cap: 31     # grey levels: that SAD on the horizontal Sobel clipped to +-cap (0 = on the colours)
filter_iterations: 4           # iterated 3x3 filter (paper 3.3), 0 = off
filter_max_diff: 3.0           # labels: neighbours this far apart never mix
# Triangulation
max_disparity_jump: 1.0        # px: no triangle across a larger disparity difference
min_depth: 0.05                # m
max_depth: 100.0               # m
boundary_erosion: 1            # px: silhouette pixels this close to an invalid one get no mesh vertex (mixed pixels)
