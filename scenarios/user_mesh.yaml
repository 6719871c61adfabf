# Bring your own object (docs/user_assets.md): the mug mesh that ships in pybullet_data,
# repaired, decomposed into convex pieces (CoACD, cached by file hash) and placed on the
# table beside library objects. `afx run scenarios/user_mesh.yaml --out runs/user_mesh`
random_seed: 2
simulation_duration: 1.0
room:
  size: [4.0, 4.0]
  furniture:
    - name: table
      kind: table
      xy: [1.1, 0.0]
      yaw_deg: 90
objects:
  - name: scanned_mug
    category: mug                 # what it is, for the knowledge base and the oracle
    mesh: package://pybullet_data/objects/mug.obj
    units: m                      # m, cm or mm
    up_axis: z                    # z, or y (glTF, many scans)
    mass: 0.3                     # kg (or density: kg/m^3)
    friction: 0.8
    color: [0.85, 0.2, 0.2, 1.0]
    surface: table
    xy: [0.0, 0.12]
    yaw_deg: 40
  - {category: box, surface: table, xy: [0.15, -0.2], yaw_deg: 20}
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
