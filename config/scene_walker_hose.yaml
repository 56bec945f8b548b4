# Default liquid scene for the synthetic "walker" bag (fiv_world: z up, floor z = 0, camera at
# (0, 0, 1.42) looking along +y; the figure, x -0.58..-0.02 m at its first frame, walks along +x
# at y = 2 m, 0.3 m/s; top of the head 1.46 m): a shallow pool around
# its feet and a hose from the left aimed at its torso. 60 x 30 x 32 cells of 4 cm.
domain_min: [-1.2, 1.4, 0.0]
domain_max: [1.2, 2.6, 1.28]
voxel_size: 0.04
volumes:
  - {shape: box, min: [-1.2, 1.4, 0.0], max: [1.2, 2.6, 0.12]}
emitters:
  - {position: [-1.1, 2.0, 1.0], direction: [1.0, 0.0, 0.3], radius: 0.06, speed: 3.5, rate: 0.008,
     start: 0.0, duration: -1.0}
drains: []
