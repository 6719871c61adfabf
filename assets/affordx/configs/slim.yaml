# The shipped model: slim size, a teacher on noun prompts, then the student distilled from it
# (cluster selector over K = 3 memory-bank centres, cluster + soft binary target losses).
#   afx train --config assets/affordx/configs/slim.yaml --data data/simaff --out runs/affordx_slim --threads 1
# The step counts and the train_groups limit fit about an hour on the shared 2-core machine;
# on a GPU raise them (see docs/affordx.md).
size: slim
seed: 0
batch_size: 8
warmup_steps: 50
checkpoint_every: 100
train_groups: 4
stages:
  - {name: teacher, steps: 800, lr: 3.0e-4, minutes: 22}
  - {name: distill, steps: 1200, lr: 2.0e-4, init_from: teacher, minutes: 38}
distill: {mode: cluster, clusters: 3, bank_size: 32}
