# Resolution experiment at 640 x 480 (the SimAff images upsampled, the head camera's size) with
# stride-32 tokens only: the same cell size in the image and about as many tokens as slim.
#   afx train --config assets/affordx/configs/resolution_640.yaml --data data/simaff --out runs/resolution_640 --threads 1
size: slim
model: {input_width: 640, input_height: 480, levels: [32]}
seed: 0
batch_size: 8
warmup_steps: 50
checkpoint_every: 250
train_groups: 4
stages:
  - {name: teacher, steps: 1500, lr: 3.0e-4}
