# Default liquid scene for the synthetic "walker" bag (fiv_world: z up, floor z = 0, camera at
# (0, 0, 1.42) looking along +y; the figure, x -0.58..-0.02 m at its first frame, walks along +x
# at y = 2 m, 0.3 m/s; top of the head 1.46 m): a pool already filled round its feet and a hose
# from the left, in view, aimed at its chest. 60 x 30 x 30 cells of 4 cm, 58 k particles at start.
# Visibility in the composite (issue 6): the pool is 0.16 m deep (was 0.12: the compositor's
# absorption made it an invisible tint) and the jet a full column (rate = pi r^2 speed, was 20 %
# of it: too sparse for the level set, the jet never showed). Measured with fiv_batch on 15
# frames of bags/walker.bag, both scenes in parallel (load ~18): fluid 5.7 s/frame against 4.6 s
# with the old scene (+24 %), the whole run 153 s against 137 s (+12 %).
domain_min: [-1.2, 1.4, 0.0]
domain_max: [1.2, 2.6, 1.2]
voxel_size: 0.04
volumes:
  - {shape: box, min: [-1.2, 1.4, 0.0], max: [1.2, 2.6, 0.16]}
emitters:
  - {position: [-1.0, 2.0, 0.95], direction: [1.0, 0.0, 0.3], radius: 0.06, speed: 3.0, rate: 0.034,
     start: 0.0, duration: -1.0}
drains: []
