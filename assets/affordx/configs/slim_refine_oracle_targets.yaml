# The crop refiner with the oracle's preference scores as its affordance targets
# (refine.affordance_target: oracle_score; perception.oracle.rank_score: 0.99 for the most
# preferred category, 0.87, 0.83, ... for the next, 0 for one that does not serve) instead of
# 1 / rank. With 1 / rank a serving object of rank 2 or lower cannot pass the paper's 0.7
# threshold (score sqrt(P(object) x P(affords)) <= sqrt(1/2) = 0.71), and the executor then
# finds nothing for a sub-task whose best object is not in the room. The network, memory bank
# and crops are those of slim_refine.yaml (the crop cache is shared when it is given the same
# crop_cache), so the two differ only in the targets:
#   afx train --config assets/affordx/configs/slim_refine.yaml --data data/simaff --out runs/refine_bce \
#       --set '{refine: {crop_cache: runs/refine_crops.pt}}' --threads 1
#   afx train --config assets/affordx/configs/slim_refine_oracle_targets.yaml --data data/simaff --out runs/refine_oracle --threads 1
size: slim
seed: 0
train_groups: 0
refine: {images: 3000, batch_size: 256, crop: {side: 128, context: 2.0, proposals: 16},
         affordance_target: oracle_score, crop_cache: runs/refine_crops.pt}
stages:
  - {name: refine, steps: 2000, lr: 1.0e-3, init_checkpoint: assets/affordx/slim.safetensors}
