# Resolution experiment, shipped layout (docs/affordx_evaluation.md, "What limits the model"):
# a 1,500-step teacher on the first 4 train groups at 320 x 240 with stride-16 + 32 tokens.
#   afx train --config assets/affordx/configs/resolution_320.yaml --data data/simaff --out runs/resolution_320 --threads 1
size: slim
seed: 0
batch_size: 8
warmup_steps: 50
checkpoint_every: 250
train_groups: 4
stages:
  - {name: teacher, steps: 1500, lr: 3.0e-4}
