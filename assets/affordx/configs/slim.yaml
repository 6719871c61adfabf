# The shipped model: slim size, a teacher on noun prompts, then the student distilled from it
# (cluster selector over K = 3 memory-bank centres, cluster + soft binary target losses), then
# the crop refiner trained on crops around the distilled network's proposals (refine).
#   afx train --config assets/affordx/configs/slim.yaml --data data/simaff --out runs/affordx_slim --threads 1
# All 16 train groups; 4,000 + 4,000 steps took about 95 minutes on the shared 2-core machine,
# the refine stage about 24 more (it was added to the shipped network with slim_refine.yaml)
# (the minutes caps are a safety net, not reached); on a GPU raise steps and batch_size
# (see docs/affordx.md).
size: slim
seed: 0
batch_size: 8
warmup_steps: 50
checkpoint_every: 250
train_groups: 0
stages:
  - {name: teacher, steps: 4000, lr: 3.0e-4, minutes: 60}
  - {name: distill, steps: 4000, lr: 2.0e-4, init_from: teacher, minutes: 70}
  - {name: refine, steps: 2000, lr: 1.0e-3, init_from: distill}
distill: {mode: cluster, clusters: 3, bank_size: 32}
refine: {images: 3000, batch_size: 256, crop: {side: 128, context: 2.0, proposals: 16}}
