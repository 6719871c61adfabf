# The main demo: "build up a space for working". The scripted decomposer splits the goal into
# five sub-tasks (type / write notes / light up the desk / hold pens / drink coffee with
# something); for each the executor finds the object that serves it with the affordance
# backend (the oracle here; Afford-X with `perception: !AffordXPerception {}`), drives to a
# viewpoint, re-perceives, grasps, carries it to the desk and puts it down.
# The serving objects (phone, pen, candle, pencil cup, mug / cup) are placed at random on the
# table and the side table, so `--scenario-text '{random_seed: N}'` gives a new layout;
# distractors (bowl, plate, sponge, bottle, book) serve none of the sub-tasks.
random_seed: 7
room:
  size: [6.0, 5.0]
  furniture:
    - {name: desk, kind: desk, xy: [2.45, 1.2], yaw_deg: 90}
    - {name: table, kind: table, xy: [0.9, -0.6], yaw_deg: 90}
    - {name: shelf, kind: shelf, xy: [-0.6, 2.25], yaw_deg: 0}
    - {name: side_table, kind: side_table, xy: [0.9, 1.2]}
    - {name: counter, kind: counter, xy: [-1.8, -2.15]}
sample_objects:  # serving objects on the two free-standing pieces (reachable all round)
  - {count: 1, categories: [phone], surfaces: [table, side_table]}
  - {count: 1, categories: [pen], surfaces: [table]}
  - {count: 1, categories: [candle], surfaces: [table, side_table]}
  - {count: 1, categories: [pencil_cup], surfaces: [table]}
  - {count: 1, categories: [mug, cup], surfaces: [table, side_table]}
  - {count: 3, categories: [bowl, plate, sponge, bottle], surfaces: [table, counter]}
  - {count: 2, categories: [book, box, bowl], surfaces: [shelf]}
robot:
  base_xy: [-0.6, -0.4]
  base_yaw_deg: 0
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
  room:
    name: room
    width: 640
    height: 480
    fps: 2.0
    focal: !FovDegrees {y: 65.0}
    z_far: 12.0
    X_PB:
      translation: [-2.7, -2.2, 2.2]
      rotation: !Rpy {deg: [-118.0, 0.0, -52.0]}
task:
  goal: "build up a space for working"
  goal_place: desk
perception: !OraclePerception {}
decomposer: !ScriptedDecomposer {}
executor:
  enabled: true
  grasp_mode: physics
  snapshot_camera: room
# The episode as a Meshcat replay in report.html (docs/evaluation.md: about 3-5 MB, no
# measurable time).
output:
  replay: true
