# Scene of fluid_nodelet.test: a box round the crate of the synthetic two_objects scene
# (fiv_world, z up, floor z = 0; the 0.54 m crate, tilted and turning, spans x -0.69..0.03,
# y 2.02..2.76, z 0.19..0.91 m in the first 24 frames; the ball passes in front, mostly outside)
# with a 0.44 m pool, so that liquid would flow into the crate if its solid leaked or were lost.
# 25 x 25 x 20 cells of 4 cm, 55 k particles.
domain_min: [-0.9, 1.9, 0.0]
domain_max: [0.1, 2.9, 0.8]
voxel_size: 0.04
volumes:
  - {shape: box, min: [-0.9, 1.9, 0.0], max: [0.1, 2.9, 0.44]}
emitters: []
drains: []
