# slim.yaml with the distillation stage twice as long (8,000 steps), run to test whether the
# slim model (train and test mAP equal) is short of steps. It is not: the training loss stayed
# at 9.2 and the test figures moved by about a point (docs/affordx.md, "Longer distillation");
# the shipped checkpoint is slim.yaml's.
#   afx train --config assets/affordx/configs/slim_long.yaml --data data/simaff --out runs/affordx_slim_long --threads 1
# To continue slim's finished run instead of starting over, copy its teacher/ and
# distill/last.* (the step-4,000 state) into OUT first: the distill stage resumes there with
# this longer cosine schedule (a warm restart; see docs/affordx.md).
size: slim
seed: 0
batch_size: 8
warmup_steps: 50
checkpoint_every: 250
train_groups: 0
stages:
  - {name: teacher, steps: 4000, lr: 3.0e-4, minutes: 60}
  - {name: distill, steps: 8000, lr: 2.0e-4, init_from: teacher, minutes: 150}
distill: {mode: cluster, clusters: 3, bank_size: 32}
