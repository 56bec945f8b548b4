# The default liquid scene (pipeline.launch without scene:=): placed in the footage, so that it
# works on any bag (anchored_scene.h, docs/fluid.md "Scenes placed in the footage"). At the first
# object mesh the fluid stage measures the background's floor plane and extent and the object's
# box, and places:
#   - a shallow pool on the floor over the whole domain floor (the compositor continues it across
#     the open side faces, so it reads as water on the floor, hidden by the real walls);
#   - a pour 0.4 m above the object's top, pointing down, that follows the object;
#   - the domain around the object's path (its motion extrapolated path_horizon s ahead) plus
#     `margin`, inside the room's extent, from the floor to above the pour.
# The walker scenes (scene_walker_*.yaml) are examples in fixed world coordinates.
# object_cells: N > 0 sizes the voxel to N cells across the object instead (max_cells not applied;
# cost ~ (1/voxel)^4, docs/fluid.md "Resolution for the look").
domain: {fit: true, margin: 0.5, headroom: 0.25, max_cells: 120000, object_cells: 0, clip_to_background: true}
pool: {anchor: floor, depth: 0.15}
path_horizon: 2.0             # s the object's motion is extrapolated when the domain is fitted
anchor_frames: 3              # object frames seen before the scene is placed (the heading needs two)
volumes: []
emitters:
  - {anchor: object_top, position: [0.0, 0.0, 0.4], direction: [0.0, 0.0, -1.0], radius: 0.07, speed: 1.5,
     rate: 0.0231, start: 0.0, duration: -1.0, follow: true}   # rate = pi r^2 speed: a full column
drains: []
