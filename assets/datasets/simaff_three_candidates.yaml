# The paper's simulated protocol: every scene holds three candidates, one object that affords
# the image's task (SCSO) and two that do not, all three visible. Every group is a test group,
# so scenes draw every task (seen and unseen), every category (held-out ones too) and every
# shape variant. `afx evaluate` recognises this config and reports top-1 success and mAP.
#   afx dataset generate --config assets/datasets/simaff_three_candidates.yaml --out data/three_candidates
seed: 11
num_images: 300
group_size: 100
split_ratios: {train: 0.0, val: 0.0, test: 1.0}
width: 320
height: 240
fov_y_deg: 55.0
lighting_variants: 3
# Drake's YAML loader merges maps with the defaults, so the other types are zeroed explicitly.
composition_ratios: {MCMO: 0.0, SCMO: 0.0, SCSO: 1.0, none: 0.0}
max_instances: 1
distractors: [2, 2]
require_visible_distractors: true
min_visible_pixels: 30
