# Default liquid scene for the synthetic "walker" bag (fiv_world: z up, floor z = 0, camera at
# (0, 0, 1.42) looking along +y; the figure walks along +x at y = 2 m): a shallow pool around
# its feet and a hose from the left aimed at its torso. 60 x 30 x 32 cells of 4 cm.
domain_min: [-0.8, 1.4, 0.0]
domain_max: [1.6, 2.6, 1.28]
voxel_size: 0.04
volumes:
  - {shape: box, min: [-0.8, 1.4, 0.0], max: [1.6, 2.6, 0.12]}
emitters:
  - {position: [-0.7, 2.0, 1.05], direction: [1.0, 0.0, 0.15], radius: 0.06, speed: 3.0, rate: 0.008,
     start: 0.0, duration: -1.0}
drains: []
