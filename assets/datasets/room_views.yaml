# Room views: the robot's own head-camera frames of the scenario rooms, in SimAff's format
# (docs/dataset.md, "Room views"). 80 scenes of 25 views = 2,000 images at 640x480; scene k
# is a layout drawn with random_seed 1000 + k (clear of the sweeps' seeds 0-19), in the
# build_workspace room for even k and the grasp-trial room for odd k. Scenes with k mod 10 = 8
# are val, 9 test (every category and variant), the rest train (seen categories only).
seed: 0
rooms: [scenarios/build_workspace.yaml, scenarios/grasp_trial_room.yaml]
scenes: 80
views_per_scene: 25
val_scenes: [8]
test_scenes: [9]
first_layout_seed: 1000
objects: [6, 12]
view_distance: [0.8, 3.0]
heading_jitter_deg: 20.0
tilt_jitter_deg: 6.0
arm_jitter: 0.1
min_visible_pixels: 40
