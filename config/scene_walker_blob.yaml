# Liquid blob dropped on the walker (paper Fig. 7 in spirit): a 0.22 m sphere of liquid above
# the figure's shoulders, falling on it. 60 x 30 x 50 cells of 4 cm.
domain_min: [-1.2, 1.4, 0.0]
domain_max: [1.2, 2.6, 2.0]
voxel_size: 0.04
volumes:
  - {shape: sphere, centre: [-0.2, 2.0, 1.73], radius: 0.22}
emitters: []
drains: []
