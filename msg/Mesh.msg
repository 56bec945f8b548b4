# A triangle mesh with optional per-vertex normals, velocities and visibility flags.
# Flat arrays: fast to serialize, easy to read from Python.
std_msgs/Header header     # frame_id: frame the positions are expressed in
float32[] positions        # x0 y0 z0 x1 y1 z1 ...  (metres)
float32[] normals          # 3 per vertex, or empty
float32[] velocities       # 3 per vertex (metres/second), or empty
uint8[]   visible          # 1 = measured by stereo this frame, 0 = completed/predicted; or empty
uint32[]  triangles        # i0 j0 k0 i1 j1 k1 ...
