# Smallest useful scenario: one table, three objects, the robot holding still, a small
# head camera. Runs in seconds; the test suite uses it.
random_seed: 1
simulation_duration: 0.5
room:
  size: [4.0, 4.0]
  furniture:
    - name: table
      kind: table
      xy: [1.1, 0.0]
      yaw_deg: 90
objects:
  - {category: mug, surface: table, xy: [0.0, 0.15]}
  - {category: box, surface: table, xy: [0.15, -0.15], yaw_deg: 20}
  - {category: bottle, surface: table, xy: [-0.2, -0.1]}
robot:
  base_xy: [0.0, 0.0]
  head_tilt_deg: 35
cameras:
  head:
    name: head
    width: 320
    height: 240
    fps: 10.0
    focal: !FovDegrees {y: 58.0}
    z_far: 8.0
    X_PB:
      base_frame: afx_base::head_camera_link
      rotation: !Rpy {deg: [-90.0, 0.0, -90.0]}
task:
  goal: "make a drink"
  goal_place: table
