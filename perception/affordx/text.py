"""Prompts and their frozen MiniLM-L6 token features, with the verb and object token positions.

Afford-X needs, per prompt, the per-token features of the text encoder, the position of the
first verb (Verb Attention keys on it) and the tokens of the object phrase: the pronoun
("something") in the student's prompt, the noun phrase ("a mug") in the teacher's. The text
encoder is frozen, so features are computed once per distinct prompt and cached.
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from perception.knowledge.model import PLACEHOLDER, PRONOUN, Task
from perception.knowledge.categories import noun_phrase
from perception.text_embedding import EMBEDDING_DIM, minilm_model_path

TEXT_DIM = EMBEDDING_DIM
_ARTICLES = {"a", "an", "the"}


@dataclass(frozen=True)
class Prompt:
    """A prompt text and the character range of its object phrase."""

    text: str
    object_start: int
    object_end: int


def pronoun_prompt(task_text: str) -> Prompt:
    """The student's prompt: the task as written; its last "something" is the object phrase."""
    text = " ".join(task_text.split())
    start = text.lower().rfind(PRONOUN)
    if start < 0:  # free text without the pronoun: the last word stands in for the object
        start = text.rfind(" ") + 1
        return Prompt(text, start, len(text))
    return Prompt(text, start, start + len(PRONOUN))


def noun_prompt(task: Task, category: str) -> Prompt:
    """The teacher's prompt: the task's noun template filled with the category's noun phrase."""
    phrase = noun_phrase(category)
    template = task.noun_template
    start = template.index(PLACEHOLDER)
    text = template.replace(PLACEHOLDER, phrase)
    return Prompt(text, start, start + len(phrase))


@dataclass
class EncodedPrompt:
    """Frozen token features [T, 384] and the positions Afford-X uses."""

    features: np.ndarray
    verb_index: int
    object_tokens: np.ndarray  # bool [T]


class PromptEncoder:
    """MiniLM-L6 per-token features for prompts, cached by prompt text (it is frozen)."""

    def __init__(self, max_len: int, model_path: Path | None = None, device: str = "cpu"):
        os.environ.setdefault("HF_HUB_OFFLINE", "1")
        os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
        from transformers import AutoModel, AutoTokenizer
        from transformers.utils import logging as hf_logging

        hf_logging.disable_progress_bar()
        path = Path(model_path) if model_path is not None else minilm_model_path()
        self._tokenizer = AutoTokenizer.from_pretrained(str(path), local_files_only=True)
        self._model = AutoModel.from_pretrained(str(path), local_files_only=True).eval().to(device)
        for parameter in self._model.parameters():
            parameter.requires_grad_(False)
        self.max_len = max_len
        self.device = device
        self._cache: dict[Prompt, EncodedPrompt] = {}
        self._lock = threading.Lock()

    def encode(self, prompts: list[Prompt]) -> list[EncodedPrompt]:
        with self._lock:
            missing = list(dict.fromkeys(p for p in prompts if p not in self._cache))
            for start in range(0, len(missing), 128):
                self._encode_batch(missing[start:start + 128])
            return [self._cache[p] for p in prompts]

    def _encode_batch(self, prompts: list[Prompt]) -> None:
        batch = self._tokenizer([p.text for p in prompts], padding=True, truncation=True,
                                max_length=self.max_len, return_offsets_mapping=True,
                                return_tensors="pt")
        offsets = batch.pop("offset_mapping").numpy()
        ids = batch["input_ids"].numpy()
        with torch.inference_mode():
            hidden = self._model(**{k: v.to(self.device) for k, v in batch.items()})
        hidden = hidden.last_hidden_state.float().cpu().numpy()
        mask = batch["attention_mask"].numpy().astype(bool)
        for row, prompt in enumerate(prompts):
            length = int(mask[row].sum())
            spans = offsets[row, :length]
            words = self._tokenizer.convert_ids_to_tokens(ids[row, :length].tolist())
            inside = ((spans[:, 0] < prompt.object_end) & (spans[:, 1] > prompt.object_start)
                      & (spans[:, 1] > spans[:, 0]))
            inside &= np.array([w not in _ARTICLES for w in words])
            if not inside.any():  # truncated away: the last real token stands in
                inside[max(length - 2, 1)] = True
            self._cache[prompt] = EncodedPrompt(hidden[row, :length].copy(), 1, inside)

    def batch(self, prompts: list[Prompt], device: str | torch.device = "cpu") -> dict[str, torch.Tensor]:
        """Padded tensors for the network: text [B,T,384], text_mask, verb_index, object_tokens."""
        encoded = self.encode(prompts)
        length = max(len(e.features) for e in encoded)
        text = np.zeros((len(encoded), length, TEXT_DIM), np.float32)
        valid = np.zeros((len(encoded), length), bool)
        objects = np.zeros((len(encoded), length), bool)
        for i, e in enumerate(encoded):
            n = len(e.features)
            text[i, :n], valid[i, :n], objects[i, :n] = e.features, True, e.object_tokens
        return {"text": torch.from_numpy(text).to(device),
                "text_mask": torch.from_numpy(valid).to(device),
                "verb_index": torch.tensor([e.verb_index for e in encoded], device=device),
                "object_tokens": torch.from_numpy(objects).to(device)}

    def sentence_embeddings(self, texts: list[str]) -> np.ndarray:
        """Mean-pooled unit sentence vectors (for matching an unseen task to a seen one)."""
        batch = self._tokenizer(texts, padding=True, truncation=True, max_length=self.max_len,
                                return_tensors="pt")
        with torch.inference_mode():
            hidden = self._model(**{k: v.to(self.device) for k, v in batch.items()}).last_hidden_state
        weights = batch["attention_mask"].to(hidden.device).unsqueeze(-1).float()
        pooled = (hidden * weights).sum(1) / weights.sum(1).clamp(min=1e-9)
        return torch.nn.functional.normalize(pooled, dim=1).cpu().numpy().astype(np.float32)


_shared: dict[tuple[int, str], PromptEncoder] = {}
_shared_lock = threading.Lock()


def shared_prompt_encoder(max_len: int, device: str = "cpu") -> PromptEncoder:
    """One encoder per process and device: loading MiniLM takes seconds."""
    with _shared_lock:
        key = (max_len, str(device))
        if key not in _shared:
            _shared[key] = PromptEncoder(max_len, device=device)
        return _shared[key]
