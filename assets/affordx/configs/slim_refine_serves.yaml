# The shipped refiner's recipe (slim_refine_ranking.yaml: 1 / rank targets and the listwise
# ranking term for the preference output) plus a second output, "serves at all" (RefineConfig's
# serves_weight; target 1 for every serving category, whatever its rank). At inference the
# serves output answers the paper's 0.7 question and the preference output only chooses
# between the serving objects of one frame (perception/affordx/inference.py), so a rank-2 cup
# with no mug in view may pass while a mug beside it still wins. Same crops as the other
# refiners. The network is the shipped one (its weights are those of git fb3562c, which the
# crop cache was made from; only the refiner's tensors differ), so the run of 2026-12-25 started
# from that file to reuse the cache (the cache key holds the source file's hash):
#   git show fb3562c:assets/affordx/slim.safetensors > runs/slim_fb3562c.safetensors
#   git show fb3562c:assets/affordx/slim.json > runs/slim_fb3562c.json
#   sed 's#init_checkpoint: assets/affordx/slim.safetensors#init_checkpoint: runs/slim_fb3562c.safetensors#' \
#       assets/affordx/configs/slim_refine_serves.yaml > runs/refine_serves.yaml
#   afx train --config runs/refine_serves.yaml --data data/simaff --out runs/refine_serves --threads 1
# From the shipped file as written here, the same run crops anew (about 15 minutes more):
#   afx train --config assets/affordx/configs/slim_refine_serves.yaml --data data/simaff --out runs/refine_serves --threads 1
size: slim
seed: 0
train_groups: 0
refine: {images: 3000, batch_size: 256, crop: {side: 128, context: 2.0, proposals: 16},
         ranking_weight: 1.0, ranking_anchors: 64, serves_weight: 1.0, crop_cache: runs/refine_crops.pt}
stages:
  - {name: refine, steps: 2000, lr: 1.0e-3, init_checkpoint: assets/affordx/slim.safetensors}
