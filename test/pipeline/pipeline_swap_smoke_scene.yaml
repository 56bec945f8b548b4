# config/scene_walker_smoke.yaml at 8 cm cells (30 x 15 x 25 instead of 60 x 30 x 50) for
# pipeline_swap_smoke.test: with the 4 cm scene the smoke step took 44 s mean / 73 s max per
# frame here under load (the test ran past its 200 s; the player's 60 s ack timeout hit frame 7).
# The test is about the fluid:=smoke wiring; the 4 cm scene's figures are in docs/fluid.md.
domain_min: [-1.2, 1.4, 0.0]
domain_max: [1.2, 2.6, 2.0]
voxel_size: 0.08
volumes: []
emitters:
  - {position: [0.05, 2.0, 0.08], direction: [0.0, 0.0, 1.0], radius: 0.16, speed: 0.5, rate: 0.03,
     temperature: 10.0, start: 0.0, duration: -1.0}
drains: []
