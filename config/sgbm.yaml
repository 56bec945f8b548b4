# stereo:=sgbm: stereo_image_proc/disparity's StereoSGBM settings (its dynamic_reconfigure names,
# stereo_image_proc's Disparity.cfg). launch/stereo.launch loads this file into that nodelet;
# fiv_batch --stereo sgbm runs OpenCV's StereoSGBM with the same values (fiv::stereo::SgbmParams,
# keys sgbm/<name> of the stereo stage).
stereo_algorithm: 1            # 1 = StereoSGBM
prefilter_cap: 31              # bound on the normalised pixel values
correlation_window_size: 5     # px, odd: SAD window
min_disparity: 0               # px
disparity_range: 64            # px, multiple of 16: disparities 0..63, the graph cut's labels
uniqueness_ratio: 10.0         # %: the best cost must beat the second best by this
speckle_size: 100              # px: smaller disparity regions are removed
speckle_range: 2               # px: disparity variation within a region
fullDP: false                  # full two-pass dynamic programming
P1: 200.0                      # 8 * 5^2 (mono): penalty of a disparity change of 1
P2: 800.0                      # 32 * 5^2: penalty of larger changes
disp12MaxDiff: 1               # px: left-right check tolerance
queue_size: 10                 # the nodelet's synchroniser queue (ROS only)
