# The default SimAff training set: 20,000 images at 320x240 in groups of 1,000 scenes that
# share one object pool (3 instances per category, new shapes and colours per group).
# Splits are by group (80 / 10 / 10): train and val hold seen tasks, non-held-out categories
# and variants; test holds every task, category and variant. Compositions follow the
# paper: 40 % MCMO, 40 % SCMO, 10 % SCSO, 10 % no target.
seed: 0
num_images: 20000
group_size: 1000
split_ratios: {train: 0.8, val: 0.1, test: 0.1}
width: 320
height: 240
fov_y_deg: 55.0
lighting_variants: 3
composition_ratios: {MCMO: 0.4, SCMO: 0.4, SCSO: 0.1, none: 0.1}
max_instances: 3
distractors: [1, 4]
min_visible_pixels: 30
