# Liquid scene for the multicam_room bag of pipeline_swap_multicam.test (fiv_world of
# fiv_make_multicam_bag: checkerboard frame flipped to z up, floor z = 0, metres). The visual hull
# of the seated person + chair, measured on the first 3 video frames, spans x -0.07..0.73,
# y -0.62..0.08, z 0..1.21: a shallow pool around it and a hose from -x aimed at the torso.
# 46 x 38 x 32 cells of 5 cm.
domain_min: [-0.8, -1.2, 0.0]
domain_max: [1.5, 0.7, 1.6]
voxel_size: 0.05
volumes:
  - {shape: box, min: [-0.8, -1.2, 0.0], max: [1.5, 0.7, 0.1]}
emitters:
  - {position: [-0.7, -0.27, 0.9], direction: [1.0, 0.0, 0.2], radius: 0.06, speed: 3.5, rate: 0.008,
     start: 0.0, duration: -1.0}
drains: []
