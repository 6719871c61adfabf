# A single sub-task: "drink water with something". A mug, a glass and a bottle serve it (the
# knowledge base ranks mug > paper cup > bottle > glass > cup); a bowl, a sponge and a book do
# not. The executor picks the highest-scoring object the head camera finds, drives to a
# viewpoint, re-perceives, grasps it (friction only), carries it to the desk and puts it down.
random_seed: 3
room:
  size: [5.0, 4.0]
  furniture:
    - {name: table, kind: table, xy: [0.6, -0.9], yaw_deg: 0}
    - {name: desk, kind: desk, xy: [-1.2, 1.45], yaw_deg: 0}
objects:
  - {category: mug, surface: table, xy: [0.2, 0.05], yaw_deg: 30}
  - {category: glass, surface: table, xy: [-0.3, 0.1]}
  - {category: bowl, surface: table, xy: [0.0, -0.2]}
  - {category: sponge, surface: table, xy: [0.4, -0.2]}
  - {category: bottle, surface: desk, xy: [0.5, 0.1]}
robot:
  base_xy: [-0.8, -0.3]
  base_yaw_deg: -20
  head_tilt_deg: 28
cameras:
  head:
    name: head
    width: 640
    height: 480
    fps: 10.0
    focal: !FovDegrees {y: 58.0}
    z_far: 8.0
    X_PB:
      base_frame: afx_base::head_camera_link
      rotation: !Rpy {deg: [-90.0, 0.0, -90.0]}
task:
  goal: "drink water with something"
  goal_place: desk
decomposer: !ScriptedDecomposer {}
perception: !OraclePerception {}
executor:
  enabled: true
  grasp_mode: physics
# The episode as a Meshcat replay in report.html (docs/evaluation.md: about 3-5 MB, no
# measurable time).
output:
  replay: true
