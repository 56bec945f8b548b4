# Per-frame processing report of one pipeline stage (published on /fiv/stats).
std_msgs/Header header     # stamp of the frame processed
string stage               # e.g. "stereo"
float32 processing_ms      # wall time spent on this frame
uint32 frames_processed    # since start
uint32 frames_dropped      # since start, with the reason in the log
string drop_reason         # this frame was dropped: why, in a few words (the run summary groups by it); else empty
