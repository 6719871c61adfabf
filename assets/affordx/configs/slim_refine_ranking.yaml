# The crop refiner with the listwise ranking term beside its per-pair BCE (RefineConfig's
# ranking_weight, perception/affordx/refiner_train.py): in each batch of crops, up to 64
# crops on an object each name a task their category serves, every crop of the batch is
# scored for it, and the softmax over the batch is fitted to the knowledge base's preference.
# The network and memory bank are the shipped checkpoint's, as in slim_refine.yaml, and the
# crops are the same (the cache file is shared with slim_refine.yaml run with the same
# crop_cache), so the two refiners differ only in the loss:
#   afx train --config assets/affordx/configs/slim_refine.yaml --data data/simaff --out runs/refine_bce \
#       --set '{refine: {crop_cache: runs/refine_crops.pt}}' --threads 1
#   afx train --config assets/affordx/configs/slim_refine_ranking.yaml --data data/simaff --out runs/refine_ranking --threads 1
size: slim
seed: 0
train_groups: 0
refine: {images: 3000, batch_size: 256, crop: {side: 128, context: 2.0, proposals: 16},
         ranking_weight: 1.0, ranking_anchors: 64, crop_cache: runs/refine_crops.pt}
stages:
  - {name: refine, steps: 2000, lr: 1.0e-3, init_checkpoint: assets/affordx/slim.safetensors}
