# diagnostic_aggregator of pipeline.launch (diagnostics:=true): every stage's status
# ("<nodelet>: frames", src/fiv_ros/stage_diagnostics.h) under /fluid_in_video/Stages on
# /diagnostics_agg (rqt_robot_monitor shows it); a stage silent for 10 s turns stale.
pub_rate: 15.0            # per second of /clock: offline, the lockstep player moves it one frame (1/15 s) per pair
base_path: fluid_in_video
analyzers:
  stages:
    type: diagnostic_aggregator/GenericAnalyzer
    path: Stages
    contains: [': frames']
    timeout: 10.0
