# The crop refiner with both of the changes measured on 2026-12-25: the oracle's preference
# scores as affordance targets (slim_refine_oracle_targets.yaml) and the listwise ranking term
# (slim_refine_ranking.yaml). Crops shared with slim_refine.yaml through the same crop_cache:
#   afx train --config assets/affordx/configs/slim_refine_oracle_ranking.yaml --data data/simaff --out runs/refine_oracle_ranking --threads 1
size: slim
seed: 0
train_groups: 0
refine: {images: 3000, batch_size: 256, crop: {side: 128, context: 2.0, proposals: 16},
         affordance_target: oracle_score, ranking_weight: 1.0, ranking_anchors: 64, crop_cache: runs/refine_crops.pt}
stages:
  - {name: refine, steps: 2000, lr: 1.0e-3, init_checkpoint: assets/affordx/slim.safetensors}
