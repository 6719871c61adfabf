# The crop refiner (the second stage, perception/affordx/refiner.py) added to an already trained
# checkpoint: its network and memory bank are kept as they are, the refiner's heads are trained
# on crops around that network's own proposals and written beside them.
#   afx train --config assets/affordx/configs/slim_refine.yaml --data data/simaff --out runs/affordx_slim_refine --threads 1
# init_checkpoint is the shipped checkpoint; a refiner already in it is replaced. To train
# everything from scratch in one command, use slim.yaml (whose last stage is this one).
size: slim
seed: 0
train_groups: 0
refine: {images: 3000, batch_size: 256, crop: {side: 128, context: 2.0, proposals: 16}}
stages:
  - {name: refine, steps: 2000, lr: 1.0e-3, init_checkpoint: assets/affordx/slim.safetensors}
