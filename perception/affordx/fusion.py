"""Afford-X's two text-image fusion blocks: Verb Attention and Bi-Fusion.

Verb Attention lets the first verb's feature gather the rest of the prompt ("drink" looks at
"water"), and adds that verb context back to every token, so the action rather than the
pronoun drives what the model looks for. Bi-Fusion exchanges information both ways before
the transformer encoder: image tokens attend to the text and text tokens to the image, each
through a LayerNorm and a learnable tanh gate that starts small, so training begins close to
the unfused features.
"""

from __future__ import annotations

import torch
from torch import nn


class VerbAttention(nn.Module):
    """Cross-attention from the verb token to the prompt; the result is added to every token."""

    def __init__(self, d: int, heads: int):
        super().__init__()
        self.attention = nn.MultiheadAttention(d, heads, batch_first=True)
        self.mlp = nn.Sequential(nn.Linear(d, d), nn.ReLU(), nn.Linear(d, d))
        self.norm = nn.LayerNorm(d)

    def forward(self, text: torch.Tensor, text_mask: torch.Tensor,
                verb_index: torch.Tensor) -> torch.Tensor:
        verb = text[torch.arange(len(text), device=text.device), verb_index].unsqueeze(1)
        context, _ = self.attention(verb, text, text, key_padding_mask=~text_mask)
        return self.norm(text + self.mlp(context))


class GatedCrossAttention(nn.Module):
    """x + tanh(gate) * CrossAttention(LN(x), LN(y)), then a gated feed-forward."""

    def __init__(self, d: int, heads: int, ffn: int, gate_init: float = 0.1):
        super().__init__()
        self.norm_q = nn.LayerNorm(d)
        self.norm_kv = nn.LayerNorm(d)
        self.attention = nn.MultiheadAttention(d, heads, batch_first=True)
        self.gate = nn.Parameter(torch.tensor(gate_init))
        self.norm_ffn = nn.LayerNorm(d)
        self.ffn = nn.Sequential(nn.Linear(d, ffn), nn.ReLU(), nn.Linear(ffn, d))
        self.gate_ffn = nn.Parameter(torch.tensor(gate_init))

    def forward(self, x: torch.Tensor, x_pos: torch.Tensor | None, y: torch.Tensor,
                y_pos: torch.Tensor | None, y_mask: torch.Tensor | None) -> torch.Tensor:
        q = self.norm_q(x)
        kv = self.norm_kv(y)
        attended, _ = self.attention(q if x_pos is None else q + x_pos,
                                     kv if y_pos is None else kv + y_pos, kv,
                                     key_padding_mask=None if y_mask is None else ~y_mask)
        x = x + torch.tanh(self.gate) * attended
        return x + torch.tanh(self.gate_ffn) * self.ffn(self.norm_ffn(x))


class BiFusion(nn.Module):
    """Bi-directional gated cross-attention between image tokens and text tokens."""

    def __init__(self, d: int, heads: int, ffn: int, layers: int):
        super().__init__()
        self.image_from_text = nn.ModuleList(GatedCrossAttention(d, heads, ffn) for _ in range(layers))
        self.text_from_image = nn.ModuleList(GatedCrossAttention(d, heads, ffn) for _ in range(layers))

    def forward(self, image: torch.Tensor, image_pos: torch.Tensor, text: torch.Tensor,
                text_mask: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        for to_image, to_text in zip(self.image_from_text, self.text_from_image):
            new_image = to_image(image, image_pos, text, None, text_mask)
            text = to_text(text, None, image, image_pos, None)
            image = new_image
        return image, text
