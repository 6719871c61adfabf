# Ablation: no noun-pronoun distillation: the student trains on pronoun prompts from the teacher's weights, without memory bank, cluster selector or distillation losses.
# Same data, seed and schedule as slim.yaml. Stages whose weights equal the slim run's (the
# teacher, where the architecture is unchanged) can be reused by copying runs/affordx_slim/teacher
# into OUT first; afx train then skips them as finished.
#   afx train --config assets/affordx/configs/ablation_no_distillation.yaml --data data/simaff --out runs/ablation_no_distillation --threads 1
size: slim
seed: 0
batch_size: 8
warmup_steps: 50
checkpoint_every: 250
train_groups: 0

stages:
  - {name: teacher, steps: 4000, lr: 3.0e-4, minutes: 60}
  - {name: student, steps: 4000, lr: 2.0e-4, init_from: teacher, minutes: 70}

