"""The Afford-X network on top of frozen encoder features.

Inputs are the backbone's multi-scale maps (strides 8/16/32) and the text encoder's per-token
features, so the frozen encoders can run once per image / prompt and be cached in training.
Order of the parts, as in the paper: text projection -> Verb Attention -> image projection ->
Bi-Fusion -> transformer encoder over image + text tokens -> (two-stage) reference boxes from
the encoder's dense proposals -> decoder of learnable queries -> heads per decoder layer:
boxes, logits over text positions with a no-object slot, contrastive alignment projections,
and, for the last layer, MDETR-style masks from query embeddings over an FPN map at stride 8.
"""

from __future__ import annotations

from typing import Callable

import torch
from torch import nn
from torch.nn import functional as F

from perception.affordx.backbone import LEVEL_CHANNELS
from perception.affordx.config import ModelConfig
from perception.affordx.fusion import BiFusion, VerbAttention
from perception.affordx.text import TEXT_DIM
from perception.affordx.transformer import (MLP, Decoder, Encoder, grid_positions,
                                            inverse_sigmoid)


Selector = Callable[[torch.Tensor], tuple[torch.Tensor, torch.Tensor]]


def masked_mean(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Mean of x [B, T, d] over the True positions of mask [B, T]."""
    weights = mask.to(x.dtype).unsqueeze(-1)
    return (x * weights).sum(1) / weights.sum(1).clamp(min=1.0)


class AffordXNet(nn.Module):
    """Everything of Afford-X that trains (the encoders stay frozen outside it)."""

    def __init__(self, config: ModelConfig):
        super().__init__()
        self.config = config
        d = config.d_model
        self.text_proj = nn.Sequential(nn.Linear(TEXT_DIM, d), nn.LayerNorm(d))
        self.verb_attention = VerbAttention(d, config.heads) if config.verb_attention else None
        self.image_proj = nn.ModuleDict({
            str(s): nn.Sequential(nn.Conv2d(LEVEL_CHANNELS[s], d, 1), nn.GroupNorm(8, d))
            for s in config.levels})
        self.level_embed = nn.Parameter(torch.zeros(len(config.levels), d))
        self.bi_fusion = (BiFusion(d, config.heads, config.ffn, config.fusion_layers)
                          if config.bi_fusion else None)
        self.encoder = Encoder(d, config.heads, config.ffn, config.encoder_layers, config.dropout)
        # Dense proposals on the encoder's image tokens: (objectness, affordance) and a box.
        self.dense_logits = nn.Linear(d, 2)
        self.dense_box = MLP(d, d, 4, 3)
        nn.init.zeros_(self.dense_box.layers[-1].weight)
        nn.init.zeros_(self.dense_box.layers[-1].bias)
        self.query_embed = nn.Embedding(config.queries, d)
        if not config.two_stage:
            grid = torch.linspace(0.1, 0.9, config.queries)
            self.query_reference = nn.Parameter(inverse_sigmoid(torch.stack(
                [grid, grid.roll(config.queries // 2), torch.full_like(grid, 0.15),
                 torch.full_like(grid, 0.15)], dim=-1)))
        self.decoder = Decoder(d, config.heads, config.ffn, config.decoder_layers, config.dropout)
        self.token_head = nn.Linear(d, config.max_text_len + 1)
        self.contrast_query = nn.Linear(d, config.contrastive_dim)
        self.contrast_text = nn.Linear(d, config.contrastive_dim)
        self.mask_embed = MLP(d, d, config.mask_dim, 3)
        self.mask_lateral = nn.Sequential(nn.Conv2d(LEVEL_CHANNELS[8], config.mask_dim, 1),
                                          nn.GroupNorm(8, config.mask_dim))
        self.mask_lateral16 = nn.Conv2d(LEVEL_CHANNELS[16], config.mask_dim, 1)
        self.mask_top = nn.Conv2d(d, config.mask_dim, 1)
        self.mask_out = nn.Sequential(nn.Conv2d(config.mask_dim, config.mask_dim, 1),
                                      nn.GroupNorm(8, config.mask_dim), nn.ReLU())

    # -- the text side, split out so distillation can read and replace the object feature --

    def encode_text(self, text: torch.Tensor, text_mask: torch.Tensor,
                    verb_index: torch.Tensor) -> torch.Tensor:
        x = self.text_proj(text)
        if self.verb_attention is not None:
            x = self.verb_attention(x, text_mask, verb_index)
        return x

    def forward(self, features: dict[int, torch.Tensor], text: torch.Tensor,
                text_mask: torch.Tensor, verb_index: torch.Tensor, object_tokens: torch.Tensor,
                select: Selector | None = None) -> dict:
        """``select`` maps the object feature [B, d] (the encoder's output at the object
        phrase) to (replacement [B, d], rows to replace [B] bool): the distillation's cluster
        selector, which swaps the pronoun feature for its nearest memory-bank centre."""
        cfg = self.config
        batch = text.shape[0]
        device = text.device
        text_x = self.encode_text(text, text_mask, verb_index)

        tokens, positions, centres, shapes = [], [], [], []
        for i, stride in enumerate(cfg.levels):
            fmap = self.image_proj[str(stride)](features[stride])
            h, w = fmap.shape[-2:]
            pos, centre = grid_positions(h, w, cfg.d_model, device)
            tokens.append(fmap.flatten(2).transpose(1, 2))
            positions.append(pos + self.level_embed[i])
            centres.append(torch.cat([centre, torch.full_like(centre, 2.0 * stride / cfg.input_width)], -1))
            shapes.append((h, w))
        image = torch.cat(tokens, 1)
        image_pos = torch.cat(positions, 0).unsqueeze(0).expand(batch, -1, -1)
        anchors = torch.cat(centres, 0)
        if self.bi_fusion is not None:
            image, text_x = self.bi_fusion(image, image_pos, text_x, text_mask)

        n_image = image.shape[1]
        memory = self.encoder(
            torch.cat([image, text_x], 1),
            torch.cat([image_pos, torch.zeros_like(text_x)], 1),
            torch.cat([torch.ones(batch, n_image, dtype=torch.bool, device=device), text_mask], 1))
        memory_image, memory_text = memory[:, :n_image], memory[:, n_image:]
        object_feature = masked_mean(memory_text, object_tokens)
        if select is not None:
            replacement, replace = select(object_feature)
            swap = (object_tokens & replace[:, None]).unsqueeze(-1)
            memory_text = torch.where(swap, replacement[:, None, :].to(memory_text.dtype), memory_text)
            memory = torch.cat([memory_image, memory_text], 1)
        memory_mask = torch.cat([torch.ones(batch, n_image, dtype=torch.bool, device=device),
                                 text_mask], 1)
        memory_pos = torch.cat([image_pos, torch.zeros_like(memory_text)], 1)

        dense_logits = self.dense_logits(memory_image)
        dense_boxes = (inverse_sigmoid(anchors)[None] + self.dense_box(memory_image)).sigmoid()
        if cfg.two_stage:
            rank = dense_logits[..., 0] + dense_logits[..., 1]
            top = rank.topk(min(cfg.queries, n_image), dim=1).indices
            reference = torch.gather(dense_boxes, 1, top[..., None].expand(-1, -1, 4)).detach()
        else:
            reference = self.query_reference.sigmoid()[None].expand(batch, -1, -1)
        query = self.query_embed.weight[None].expand(batch, -1, -1)
        hidden, boxes = self.decoder(query, reference, memory, memory_pos, memory_mask)

        length = cfg.max_text_len
        valid = torch.zeros(batch, length + 1, dtype=torch.bool, device=device)
        valid[:, : text_mask.shape[1]] = text_mask[:, :length]
        valid[:, -1] = True
        text_proj = F.normalize(self.contrast_text(memory_text), dim=-1)
        layers = []
        for h, box in zip(hidden, boxes):
            logits = self.token_head(h).masked_fill(~valid[:, None, :], -1e4)
            layers.append({"logits": logits, "boxes": box,
                           "proj_queries": F.normalize(self.contrast_query(h), dim=-1)})
        out = layers[-1]
        out["masks"] = self._masks(hidden[-1], features, memory_image, shapes[0])
        out["aux"] = layers[:-1]
        out["proj_tokens"] = text_proj
        out["text_mask"] = text_mask
        out["object_feature"] = object_feature
        out["dense_logits"] = dense_logits
        out["dense_boxes"] = dense_boxes
        out["anchors"] = anchors
        out["level_shapes"] = shapes
        return out

    def _masks(self, hidden, features, memory_image, shape) -> torch.Tensor:
        """FPN at stride 8: the stride-8 and stride-16 backbone maps plus the encoder's first
        level, summed after 1x1 projections; masks are query embeddings dotted with it."""
        h, w = shape
        top = memory_image[:, : h * w].transpose(1, 2).reshape(len(hidden), -1, h, w)
        lateral = self.mask_lateral(features[8])
        size = lateral.shape[-2:]
        pixel = (lateral + F.interpolate(self.mask_lateral16(features[16]), size=size,
                                         mode="bilinear", align_corners=False)
                 + F.interpolate(self.mask_top(top), size=size, mode="bilinear", align_corners=False))
        pixel = self.mask_out(pixel)
        return torch.einsum("bqc,bchw->bqhw", self.mask_embed(hidden), pixel)


def scores_from_logits(logits: torch.Tensor) -> torch.Tensor:
    """s = 1 - P(no-object)."""
    return 1.0 - logits.softmax(-1)[..., -1]


def count_parameters(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters() if p.requires_grad)
