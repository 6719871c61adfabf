# Scene mapping (docs/mapping.md): the main demo room of build_workspace.yaml, mapped by
# driving the robot twice round the table and once round the west half of the room
# (23 m, ending where it started) while the head camera records 320x240 depth at 10 Hz.
# KISS-ICP odometry, simulated wheel odometry and loop closures are fused in a GTSAM pose
# graph; `afx map scenarios/mapping_tour.yaml --out runs/mapping_tour` writes the map, the
# occupancy grid and metrics.json (trajectory errors against the simulator's ground truth).
random_seed: 7
simulation_duration: 78.5
room:
  size: [6.0, 5.0]
  furniture:
    - {name: desk, kind: desk, xy: [2.45, 1.2], yaw_deg: 90}
    - {name: table, kind: table, xy: [0.9, -0.6], yaw_deg: 90}
    - {name: shelf, kind: shelf, xy: [-0.6, 2.25], yaw_deg: 0}
    - {name: side_table, kind: side_table, xy: [0.9, 1.2]}
    - {name: counter, kind: counter, xy: [-1.8, -2.15]}
objects:
  - {category: laptop, surface: table, xy: [0.15, -0.1], yaw_deg: -90}
  - {category: lamp, surface: side_table, xy: [0.0, 0.0]}
  - {category: notebook, surface: table, xy: [-0.35, 0.15], yaw_deg: 80}
  - {category: pen, surface: table, xy: [-0.35, -0.2], yaw_deg: 10}
  - {category: mug, surface: table, xy: [0.4, 0.25]}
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
  base_xy: [-0.25, -1.75]
  base_yaw_deg: 45
  head_tilt_deg: 30
  # Arm tucked over the base, inside its footprint and out of the head camera's view (the
  # default stow posture reaches 0.57 m past the base's right side).
  arm: [0.0, -1.2, 0.0, 2.0, 0.0, -1.5, 0.0]
  # The tour: [x, y, yaw_deg] knots of the holonomic base (at most 0.35 m/s and 30 deg/s
  # on average). The camera mostly looks into the room, at furniture: a depth camera's
  # narrow view of one bare wall and the floor leaves ICP free to slide along the wall.
  # Lap 1 round the table, looking at it: east, north, west (sideways), south.
  motion:
    - {time: 1.5, base: [-0.25, -1.75, 45]}
    - {time: 7.5, base: [1.75, -1.75, 135]}
    - {time: 9.0, base: [1.75, -1.75, 180]}
    - {time: 15.5, base: [1.7, 0.475, 180]}
    - {time: 21.5, base: [-0.25, 0.475, 180]}
    - {time: 26.0, base: [-0.25, 0.475, 315]}
    - {time: 32.5, base: [-0.25, -1.75, 405]}
    # Lap 2 over the same ground looking north, at the desk and the side table (loop
    # closures against lap 1 where the views overlap).
    - {time: 38.5, base: [1.75, -1.75, 450]}
    - {time: 45.0, base: [1.7, 0.475, 450]}
    - {time: 51.0, base: [-0.25, 0.475, 450]}
    # Round the west half: up to the shelf, along the north and west walls, back along
    # the counter looking at it.
    - {time: 54.0, base: [-0.25, 1.5, 450]}
    - {time: 60.0, base: [-2.3, 1.5, 540]}
    - {time: 68.0, base: [-2.3, -1.3, 675]}
    - {time: 74.0, base: [-0.25, -1.3, 675]}
    # Home: the start pose.
    - {time: 77.0, base: [-0.25, -1.75, 765]}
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
mapping: !SlamMapping
  cameras: [head]
  voxel_size: 0.05
  max_range: 5.0
  depth_noise: {enabled: true}
  wheel_odometry: {enabled: true}
output:
  frame_stride: 0
