"""Transformer encoder over image + text tokens and a decoder of queries with reference boxes.

The decoder follows the fast-converging DETR variants: every query carries a reference box
(cx, cy, w, h); its positional query is an MLP of the box's sine embedding (DAB-DETR), each
layer predicts a refinement in inverse-sigmoid space (Deformable DETR's iterative refinement),
and the next layer starts from the refined, detached box.
"""

from __future__ import annotations

import math

import torch
from torch import nn


def inverse_sigmoid(x: torch.Tensor, eps: float = 1e-4) -> torch.Tensor:
    x = x.clamp(eps, 1 - eps)
    return torch.log(x / (1 - x))


def sine_embedding(coords: torch.Tensor, d: int, temperature: float = 20.0) -> torch.Tensor:
    """[..., k] coordinates in [0, 1] -> [..., k * d // k] sine/cosine features."""
    k = coords.shape[-1]
    per = d // k
    freqs = temperature ** (2 * (torch.arange(per // 2, device=coords.device) / per))
    angles = coords[..., None] * 2 * math.pi / freqs
    return torch.cat([angles.sin(), angles.cos()], dim=-1).flatten(-2)


def grid_positions(h: int, w: int, d: int, device) -> tuple[torch.Tensor, torch.Tensor]:
    """Sine positional embedding [h*w, d] and the cell centres [h*w, 2] (x, y in [0, 1])."""
    ys = (torch.arange(h, device=device, dtype=torch.float32) + 0.5) / h
    xs = (torch.arange(w, device=device, dtype=torch.float32) + 0.5) / w
    yy, xx = torch.meshgrid(ys, xs, indexing="ij")
    centres = torch.stack([xx.flatten(), yy.flatten()], dim=-1)
    return sine_embedding(centres, d), centres


class MLP(nn.Module):
    def __init__(self, d_in: int, d_hidden: int, d_out: int, layers: int):
        super().__init__()
        dims = [d_in] + [d_hidden] * (layers - 1) + [d_out]
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in zip(dims[:-1], dims[1:]))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        for i, layer in enumerate(self.layers):
            x = layer(x)
            if i < len(self.layers) - 1:
                x = torch.relu(x)
        return x


class EncoderLayer(nn.Module):
    def __init__(self, d: int, heads: int, ffn: int, dropout: float):
        super().__init__()
        self.attention = nn.MultiheadAttention(d, heads, dropout=dropout, batch_first=True)
        self.norm1 = nn.LayerNorm(d)
        self.ffn = nn.Sequential(nn.Linear(d, ffn), nn.ReLU(), nn.Dropout(dropout), nn.Linear(ffn, d))
        self.norm2 = nn.LayerNorm(d)

    def forward(self, x, pos, mask):
        q = x + pos
        x = self.norm1(x + self.attention(q, q, x, key_padding_mask=~mask)[0])
        return self.norm2(x + self.ffn(x))


class DecoderLayer(nn.Module):
    def __init__(self, d: int, heads: int, ffn: int, dropout: float):
        super().__init__()
        self.self_attention = nn.MultiheadAttention(d, heads, dropout=dropout, batch_first=True)
        self.norm1 = nn.LayerNorm(d)
        self.cross_attention = nn.MultiheadAttention(d, heads, dropout=dropout, batch_first=True)
        self.norm2 = nn.LayerNorm(d)
        self.ffn = nn.Sequential(nn.Linear(d, ffn), nn.ReLU(), nn.Dropout(dropout), nn.Linear(ffn, d))
        self.norm3 = nn.LayerNorm(d)

    def forward(self, query, query_pos, memory, memory_pos, memory_mask):
        q = query + query_pos
        query = self.norm1(query + self.self_attention(q, q, query)[0])
        attended = self.cross_attention(query + query_pos, memory + memory_pos, memory,
                                        key_padding_mask=~memory_mask)[0]
        query = self.norm2(query + attended)
        return self.norm3(query + self.ffn(query))


class Encoder(nn.Module):
    def __init__(self, d: int, heads: int, ffn: int, layers: int, dropout: float):
        super().__init__()
        self.layers = nn.ModuleList(EncoderLayer(d, heads, ffn, dropout) for _ in range(layers))

    def forward(self, x, pos, mask):
        for layer in self.layers:
            x = layer(x, pos, mask)
        return x


class Decoder(nn.Module):
    """Decoder layers with iterative box refinement; returns per-layer queries and boxes."""

    def __init__(self, d: int, heads: int, ffn: int, layers: int, dropout: float):
        super().__init__()
        self.layers = nn.ModuleList(DecoderLayer(d, heads, ffn, dropout) for _ in range(layers))
        self.query_pos = MLP(d, d, d, 2)
        self.box_delta = nn.ModuleList(MLP(d, d, 4, 3) for _ in range(layers))
        self.d = d
        for head in self.box_delta:
            nn.init.zeros_(head.layers[-1].weight)
            nn.init.zeros_(head.layers[-1].bias)

    def forward(self, query, reference, memory, memory_pos, memory_mask):
        hidden, boxes = [], []
        for layer, delta in zip(self.layers, self.box_delta):
            pos = self.query_pos(sine_embedding(reference, self.d))
            query = layer(query, pos, memory, memory_pos, memory_mask)
            refined = (inverse_sigmoid(reference) + delta(query)).sigmoid()
            hidden.append(query)
            boxes.append(refined)
            reference = refined.detach()
        return hidden, boxes
