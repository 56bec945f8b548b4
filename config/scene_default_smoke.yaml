# The default smoke scene (pipeline.launch fluid:=smoke without scene:=): placed in the footage
# (anchored_scene.h): a warm source on the floor at the object's feet that follows it, rising
# around it, in a domain fitted around the object's path (see scene_default.yaml).
domain: {fit: true, margin: 0.4, headroom: 0.6, max_cells: 120000, clip_to_background: true}
path_horizon: 2.0
anchor_frames: 3
volumes: []
emitters:
  - {anchor: object_bottom, position: [0.0, 0.0, 0.06], direction: [0.0, 0.0, 1.0], radius: 0.12, speed: 0.5,
     rate: 0.03, temperature: 10.0, start: 0.0, duration: -1.0, follow: true}
drains: []
