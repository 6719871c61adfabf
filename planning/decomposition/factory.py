"""Backends built from plain configuration values (what a scenario's ``decomposer`` holds).

Kept apart from the backends so that they take ready objects (an encoder, a client) and can be
tested with any, while users get the packaged goal library, the shared MiniLM encoder and an
API key read from the environment.
"""

from __future__ import annotations

import os
from collections.abc import Collection
from pathlib import Path

from planning.decomposition.goal_library import load_goal_library
from planning.decomposition.llm import LlmBackend
from perception.llm_client import ChatClient
from planning.decomposition.matcher import EncodeFn
from planning.decomposition.scripted import DEFAULT_MIN_SIMILARITY, ScriptedBackend


def _shared_encode() -> EncodeFn:
    from perception.text_embedding import shared_encoder

    return shared_encoder().encode


def make_scripted_backend(min_similarity: float = DEFAULT_MIN_SIMILARITY,
                          library_path: str | Path | None = None,
                          encode: EncodeFn | None = None) -> ScriptedBackend:
    """The goal library (default: the shipped one) with the MiniLM matcher, loaded on first need."""
    library = load_goal_library(library_path)
    if encode is not None:
        return ScriptedBackend(library, encode, min_similarity)
    return ScriptedBackend(library, _shared_encode, min_similarity, lazy_encoder=True)


def make_llm_backend(base_url: str, model: str = "", api_key_env: str = "AFX_LLM_API_KEY",
                     timeout_s: float = 20.0, max_retries: int = 2, *,
                     response_format: str = "json_object",
                     fallback: ScriptedBackend | None = None,
                     known_tasks: Collection[str] | None = None) -> LlmBackend:
    """An OpenAI-compatible endpoint; the key comes from ``$api_key_env`` (empty if unset)."""
    api_key = os.environ.get(api_key_env, "") if api_key_env else ""
    client = ChatClient(base_url, model, api_key, timeout_s, response_format)
    return LlmBackend(client, fallback if fallback is not None else make_scripted_backend(),
                      max_retries, known_tasks=known_tasks)
