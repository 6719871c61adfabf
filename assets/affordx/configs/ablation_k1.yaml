# Ablation: K = 1 memory-bank centre per task.
# Same data, seed and schedule as slim.yaml. Stages whose weights equal the slim run's (the
# teacher, where the architecture is unchanged) can be reused by copying runs/affordx_slim/teacher
# into OUT first; afx train then skips them as finished.
#   afx train --config assets/affordx/configs/ablation_k1.yaml --data data/simaff --out runs/ablation_k1 --threads 1
size: slim
seed: 0
batch_size: 8
warmup_steps: 50
checkpoint_every: 250
train_groups: 0

stages:
  - {name: teacher, steps: 4000, lr: 3.0e-4, minutes: 60}
  - {name: distill, steps: 4000, lr: 2.0e-4, init_from: teacher, minutes: 70}
distill: {mode: cluster, clusters: 1, bank_size: 32}
