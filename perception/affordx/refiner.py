"""Afford-X's second look: each dense proposal re-seen through a zoomed crop, scored for the task.

Why a second stage: the frozen EfficientNet-Lite0 at the model's 320 x 240 input sees most
SimAff objects in one or two stride-16 cells. A linear probe on its features pooled under the
ground-truth masks names the category of only about half of the unseen object instances
(``benchmarks/affordx_feature_probe.py``), and the dense proposals cover only about half of the
objects at IoU >= 0.5, though nearly all at IoU >= 0.1. Cropping a window around a proposal
(``context`` times its longer side) and resampling it to ``side`` pixels gives the same frozen
backbone three to four times the resolution on the object, as Fast R-CNN's second stage does
with RoI features. From the crop's features the refiner predicts, in the crop's coordinates,
the object's box and mask, whether a single object is there at all (objectness), and, from
the task's MiniLM sentence embedding, how much that object serves the task (trained towards
1 / rank of its category in the knowledge base, the oracle's preference score), and,
optionally, whether it serves the task at all (any rank).

Everything here is the network and its geometry; training is in ``refiner_train``.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from perception.affordx.backbone import EfficientNetLite0
from perception.affordx.boxes import cxcywh_to_xyxy
from perception.affordx.config import RefinerConfig

TEXT_DIM = 384  # MiniLM-L6 sentence embedding


def crop_windows(boxes: torch.Tensor, config: RefinerConfig) -> torch.Tensor:
    """[N, 4] xyxy pixel boxes -> [N, 4] square xyxy windows centred on them."""
    centre = (boxes[:, :2] + boxes[:, 2:]) / 2
    side = ((boxes[:, 2:] - boxes[:, :2]).amax(1) * config.context).clamp(min=config.min_window)
    half = side[:, None] / 2
    return torch.cat([centre - half, centre + half], 1)


def sample_crops(image: torch.Tensor, windows: torch.Tensor, side: int) -> torch.Tensor:
    """Bilinear crops: [C, H, W] float image, [N, 4] xyxy windows -> [N, C, side, side].

    Outside the image the crop is zero (the backbone's normalised mean grey is not needed:
    the training crops pad the same way)."""
    _, height, width = image.shape
    scale = torch.tensor([width, height], dtype=torch.float32, device=windows.device)
    centre = (windows[:, :2] + windows[:, 2:]) / scale - 1.0  # in [-1, 1]
    half = (windows[:, 2:] - windows[:, :2]) / scale
    theta = torch.zeros(len(windows), 2, 3, device=windows.device)
    theta[:, 0, 0], theta[:, 0, 2] = half[:, 0], centre[:, 0]
    theta[:, 1, 1], theta[:, 1, 2] = half[:, 1], centre[:, 1]
    grid = F.affine_grid(theta, [len(windows), image.shape[0], side, side], align_corners=False)
    return F.grid_sample(image[None].expand(len(windows), -1, -1, -1), grid.to(image.dtype),
                         mode="bilinear", padding_mode="zeros", align_corners=False)


def crop_features(backbone: EfficientNetLite0, image_uint8: torch.Tensor, windows: torch.Tensor,
                  side: int) -> dict[int, torch.Tensor]:
    """The frozen backbone's stride-8/16/32 features of each window of a [3, H, W] uint8 image."""
    crops = sample_crops(image_uint8.float(), windows, side)
    with torch.inference_mode():
        return backbone.features(EfficientNetLite0.normalize(crops))


def to_window(boxes: torch.Tensor, windows: torch.Tensor) -> torch.Tensor:
    """xyxy pixel boxes -> xyxy in [0, 1] window coordinates (row-wise)."""
    origin, size = windows[:, :2], windows[:, 2:] - windows[:, :2]
    return torch.cat([(boxes[:, :2] - origin) / size, (boxes[:, 2:] - origin) / size], 1)


def from_window(boxes: torch.Tensor, windows: torch.Tensor) -> torch.Tensor:
    origin, size = windows[:, :2], windows[:, 2:] - windows[:, :2]
    return torch.cat([origin + boxes[:, :2] * size, origin + boxes[:, 2:] * size], 1)


class CropRefiner(nn.Module):
    """Crop features (+ a task embedding) -> box, mask, objectness and affordance logits."""

    def __init__(self, config: RefinerConfig):
        super().__init__()
        self.config = config
        hidden = config.hidden
        cells16 = (config.side // 16) ** 2
        cells32 = (config.side // 32) ** 2
        self.reduce16 = nn.Conv2d(112, 32, 1)
        self.reduce32 = nn.Conv2d(320, 64, 1)
        self.trunk = nn.Sequential(
            nn.Linear(32 * cells16 + 64 * cells32 + 320, hidden), nn.LayerNorm(hidden), nn.ReLU(),
            nn.Linear(hidden, hidden), nn.ReLU())
        self.box_head = nn.Linear(hidden, 4)
        self.objectness_head = nn.Linear(hidden, 1)
        self.image_gate = nn.Linear(hidden, hidden)
        self.text_gate = nn.Linear(TEXT_DIM, hidden)
        self.affordance_head = nn.Sequential(nn.ReLU(), nn.Linear(hidden, hidden // 2), nn.ReLU(),
                                             nn.Linear(hidden // 2, 1))
        # "serves at all", on the same joint crop-task features (RefinerConfig.serves_head)
        self.serves_head = (nn.Sequential(nn.ReLU(), nn.Linear(hidden, hidden // 2), nn.ReLU(),
                                          nn.Linear(hidden // 2, 1)) if config.serves_head else None)
        self.mask_head = nn.Sequential(nn.Conv2d(40 + 32, 32, 3, padding=1), nn.ReLU(),
                                       nn.Conv2d(32, 1, 3, padding=1))

    def encode(self, features: dict[int, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Task-free part: the crop's vector, its box (window xyxy), objectness and mask logits."""
        f8, f16, f32 = (features[s].float() for s in (8, 16, 32))
        r16 = F.relu(self.reduce16(f16))
        r32 = F.relu(self.reduce32(f32))
        vector = self.trunk(torch.cat([r16.flatten(1), r32.flatten(1), f32.mean((2, 3))], 1))
        box = cxcywh_to_xyxy(self.box_head(vector).sigmoid())
        up16 = F.interpolate(r16, size=f8.shape[-2:], mode="bilinear", align_corners=False)
        masks = self.mask_head(torch.cat([f8, up16], 1))
        masks = F.interpolate(masks, size=(self.config.mask_size,) * 2, mode="bilinear",
                              align_corners=False)[:, 0]
        return {"vector": vector, "boxes": box, "objectness": self.objectness_head(vector)[:, 0],
                "masks": masks}

    def affordance_and_serves(self, vector: torch.Tensor,
                              text: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """[N, hidden] crop vectors x [N, 384] task embeddings -> [N] preference logits and [N]
        serves logits (None without a serves output), the gates computed once for both."""
        joint = self.image_gate(vector) * self.text_gate(text)
        serves = self.serves_head(joint)[:, 0] if self.serves_head is not None else None
        return self.affordance_head(joint)[:, 0], serves

    def affordance_grid(self, vector: torch.Tensor, text: torch.Tensor) -> torch.Tensor:
        """[N, hidden] crop vectors x [T, 384] task embeddings -> [T, N] logits: every task
        against every crop, the gates computed once per crop and once per task."""
        joint = self.text_gate(text)[:, None] * self.image_gate(vector)[None]
        return self.affordance_head(joint)[..., 0]
