# The crop refiner trained on SimAff and on the robot's own head-camera views of the rooms
# (afx dataset room-views, docs/dataset.md): the shipped network and memory bank stay as they
# are; the refiner learns from both datasets' crops that the robot's arm, walls and furniture
# are no objects and what the room's small, distant objects look like.
#   afx dataset room-views --config assets/datasets/room_views.yaml --out data/room_views
#   afx train --config assets/affordx/configs/slim_room_refine.yaml --data data/simaff --out runs/affordx_room_refine --threads 1
# extra_data is relative to where afx train runs (the repository's root above).
size: slim
seed: 0
train_groups: 0
refine:
  images: 2000
  extra_data: data/room_views
  extra_images: 0
  batch_size: 256
  crop: {side: 128, context: 2.0, proposals: 16}
stages:
  - {name: refine, steps: 2000, lr: 1.0e-3, init_checkpoint: assets/affordx/slim.safetensors}
