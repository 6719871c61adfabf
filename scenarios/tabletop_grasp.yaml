# The fixed-base arm on a table top picks up a tall box from above and lifts it 10 cm.
# The joint knots were solved once with Drake's InverseKinematics for the tool frame
# 10 cm above, then 3 cm below the box's top, pointing down (tests/test_station.py solves the
# same grasp afresh); the gripper closes between them and holds the box by friction.
random_seed: 3
simulation_duration: 5.5
room:
  size: [4.0, 4.0]
  furniture:
    - {name: table, kind: table, xy: [0.0, 0.0]}
objects:
  - {name: target, category: box, variant: 3, seed: 3, surface: table, xy: [0.1, 0.0]}
  - {category: mug, surface: table, xy: [0.3, 0.28], yaw_deg: 200}
  - {category: bottle, surface: table, xy: [0.3, -0.28]}
robot:
  model: fixed
  mount_on: table
  base_xy: [-0.45, 0.0]
  arm: [0.0, 0.3, 0.0, -1.6, 0.0, 1.2, 0.0]
  gripper_width: 0.11
  motion:
    - {time: 1.5, arm: [0.0, 0.4837, 0.0, -1.5266, 0.0, 1.1513, 0.0]}
    - {time: 2.5, arm: [0.0, 0.5944, 0.0, -1.6398, 0.0, 0.923, 0.0]}
    - {time: 3.2, gripper_width: 0.0}
    - {time: 4.5, arm: [0.0, 0.4837, 0.0, -1.5266, 0.0, 1.1513, 0.0]}
cameras:
  side:
    name: side
    width: 640
    height: 480
    fps: 10.0
    focal: !FovDegrees {y: 50.0}
    z_far: 8.0
    X_PB:
      translation: [0.3, -1.5, 1.25]
      rotation: !Rpy {deg: [-110.0, 0.0, 0.0]}
task:
  goal: "pick up the box"
  goal_place: table
output:
  frame_stride: 11
