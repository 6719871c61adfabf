# The shipped network adapted to the robot's own head-camera views of the rooms: the distilled
# student goes on training on pronoun prompts through its frozen memory bank (the adapt stage),
# half its draws from SimAff's first 8 train groups and half from the room views' train split
# (afx dataset room-views, docs/dataset.md). The source's crop refiner comes along (it reads
# crops, which the adapted proposals only place); the bank never changes.
# The shipped checkpoint is this config's output, so its source is the checkpoint shipped
# before it (sha256 1af016da96e9..., in git at f163008):
#   git show f163008:assets/affordx/slim.safetensors > runs/slim_source.safetensors
#   git show f163008:assets/affordx/slim.json > runs/slim_source.json
#   afx dataset room-views --config assets/datasets/room_views.yaml --out data/room_views
#   afx train --config assets/affordx/configs/slim_room_adapt.yaml --data data/simaff --out runs/affordx_room_adapt --threads 1
# (9.7 min here.) extra_data and init_checkpoint are relative to where afx train runs (the
# repository's root above).
size: slim
seed: 0
batch_size: 8
warmup_steps: 50
checkpoint_every: 250
train_groups: 8
extra_data: data/room_views
extra_fraction: 0.5
stages:
  - {name: adapt, steps: 1500, lr: 1.0e-4, init_checkpoint: runs/slim_source.safetensors, minutes: 45}
