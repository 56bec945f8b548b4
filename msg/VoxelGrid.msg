# A dense, axis-aligned scalar voxel grid (cell-centred samples).
# Dense because the fluid domains here are small (64^3..128^3 = 1..8 MB of float32) and a
# dense array is what a compositor uploads as a 3D texture and what Python/numpy reads
# directly (numpy.reshape(data, (nz, ny, nx))). Sparse VDB files are exported separately.
std_msgs/Header header          # frame_id: frame of origin and axes (e.g. fiv_world)
geometry_msgs/Point origin      # world position of the centre of voxel (0,0,0), metres
float32 voxel_size              # edge length of a cubic voxel, metres
uint32[3] dimensions            # nx, ny, nz
string quantity                 # "level_set" (signed distance, m, negative inside liquid),
                                # "density" (smoke density, 1/m extinction scale), "temperature", ...
float32 background              # value implied outside the grid
float32[] data                  # x fastest: data[x + nx*(y + ny*z)]
