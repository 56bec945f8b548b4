# Smoke for the walker bag: a warm source on the floor in the figure's path, rising around it
# (open top). 60 x 30 x 50 cells of 4 cm.
domain_min: [-1.2, 1.4, 0.0]
domain_max: [1.2, 2.6, 2.0]
voxel_size: 0.04
volumes: []
emitters:
  - {position: [0.05, 2.0, 0.06], direction: [0.0, 0.0, 1.0], radius: 0.12, speed: 0.5, rate: 0.03,
     temperature: 10.0, start: 0.0, duration: -1.0}
drains: []
