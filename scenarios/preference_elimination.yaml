# The paper's preference-elimination experiment: six candidates on a table, the same task
# asked three times; each round the robot takes the highest-scoring object left and brings it
# to the counter, which removes it from the table. The paper's "prepare drinks with" blender >
# pitcher > mug needs a blender, which our library lacks; the nearest ranked triple in the
# knowledge base with objects on hand is "drink water with something": mug (rank 1) > paper
# cup (2) > bottle (3). The three distractors (bowl, sponge, plate) serve it not at all.
# Expected order of choices: mug, paper_cup, bottle (metrics.json: goal.subtasks[k].chosen_category).
# The paper attaches the grasped object (its protocol); set grasp_mode: physics to compare.
random_seed: 11
room:
  size: [5.0, 4.0]
  furniture:
    - {name: table, kind: table, xy: [0.6, -0.5], yaw_deg: 0}
    - {name: counter, kind: counter, xy: [-1.2, 1.6], yaw_deg: 0}
objects:
  - {category: mug, surface: table, xy: [0.35, 0.1], yaw_deg: 200}
  - {category: paper_cup, surface: table, xy: [-0.3, 0.15]}
  - {category: bottle, surface: table, xy: [0.05, -0.15]}
  - {category: bowl, surface: table, xy: [-0.05, 0.2]}
  - {category: sponge, surface: table, xy: [0.4, -0.2]}
  - {category: plate, surface: table, xy: [-0.38, -0.18]}
robot:
  base_xy: [-0.6, -0.2]
  base_yaw_deg: -30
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
  goal_place: counter
perception: !OraclePerception {}
executor:
  enabled: true
  grasp_mode: attach
  repeat: 3
