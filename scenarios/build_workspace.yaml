# The main demo: "build up a space for working". A room with a desk (the goal place) and
# the things a workspace needs (lamp, laptop, notebook, pen, mug) spread over the other
# furniture among distractors. In this release the robot drives a short scripted motion
# while the head camera records; the task executor makes it do the task.
random_seed: 7
simulation_duration: 6.0
room:
  size: [6.0, 5.0]
  furniture:
    - {name: desk, kind: desk, xy: [2.45, 1.2], yaw_deg: 90}
    - {name: table, kind: table, xy: [0.9, -0.6], yaw_deg: 90}
    - {name: shelf, kind: shelf, xy: [-0.6, 2.25], yaw_deg: 0}
    - {name: side_table, kind: side_table, xy: [0.9, 1.2]}
    - {name: counter, kind: counter, xy: [-1.8, -2.15]}
objects:
  # Things that serve the workspace, away from the desk.
  - {category: laptop, surface: table, xy: [0.15, -0.1], yaw_deg: -90}
  - {category: lamp, surface: side_table, xy: [0.0, 0.0]}
  - {category: notebook, surface: table, xy: [-0.35, 0.15], yaw_deg: 80}
  - {category: pen, surface: table, xy: [-0.35, -0.2], yaw_deg: 10}
  - {category: mug, surface: table, xy: [0.4, 0.25]}
  # Distractors.
  - {category: bowl, surface: table, xy: [-0.05, 0.25]}
  - {category: plate, surface: counter, xy: [0.4, 0.0]}
  - {category: bottle, surface: counter, xy: [-0.2, 0.05]}
  - {category: cup, surface: counter, xy: [-0.5, -0.1]}
  - {category: book, surface: shelf, level: 1, xy: [-0.2, 0.0], yaw_deg: 90}
  - {category: box, surface: shelf, level: 2, xy: [0.15, 0.0]}
  - {category: sponge, surface: counter, xy: [0.0, -0.1]}
sample_objects:
  - {count: 2, categories: [book, box, bowl], surfaces: [shelf]}
robot:
  base_xy: [-0.6, -0.4]
  base_yaw_deg: 0
  head_tilt_deg: 30
  # Look over the table, then turn towards the side table and the desk.
  motion:
    - {time: 2.0, base: [-0.3, -0.4, 0.0], head_tilt_deg: 35}
    - {time: 4.0, base: [-0.3, -0.2, 35.0], head_tilt_deg: 25}
    - {time: 6.0, base: [0.0, 0.0, 40.0], head_tilt_deg: 25}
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
output:
  frame_stride: 20
