# The room of the grasping trials (scenarios/grasp_trials.yaml sweeps it): one sub-task per
# trial, candidates on a table and a counter, served objects go to a side table. Run alone it
# is the first trial: scene 1, layout 1, the oracle, "drink water with something".
# The sweep replaces `room` and `sample_objects` (the scene), `random_seed` (the layout),
# `task.goal` (the task) and `perception` (the method).
random_seed: 1
# Furniture stands free with at least 1.2 m around it, so the base has room for viewpoints.
room:
  size: [6.0, 5.0]
  furniture:
    - {name: table, kind: table, xy: [1.1, -0.7], yaw_deg: 0}
    - {name: counter, kind: counter, xy: [-1.3, -2.1], yaw_deg: 0}
    - {name: goal_table, kind: side_table, xy: [-1.5, 1.2]}
# Scene 1's objects at layout 1 (random poses on the table and the counter).
sample_objects:
  - {count: 1, categories: [mug], surfaces: [table, counter]}
  - {count: 1, categories: [spoon], surfaces: [table, counter]}
  - {count: 1, categories: [umbrella], surfaces: [table, counter]}
  - {count: 1, categories: [laptop], surfaces: [table, counter]}
  - {count: 1, categories: [towel], surfaces: [table, counter]}
  - {count: 3, categories: [book, box, bowl, remote, candle], surfaces: [table, counter]}
robot:
  base_xy: [-0.3, 0.4]
  base_yaw_deg: -60
  head_tilt_deg: 30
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
  goal_place: goal_table
decomposer: !ScriptedDecomposer {}
perception: !OraclePerception {}
executor:
  enabled: true
  grasp_mode: physics
