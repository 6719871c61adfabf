"""The scripted decomposer: the goal library, matched by words or by sentence embeddings.

It is the dependable default (no server, no network, same answer every time) and the
fallback of the LLM backend. A goal spelled as one of the library's phrasings is answered
without loading the encoder; anything else goes through :class:`GoalMatcher`.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from planning.decomposition.goal_library import Goal, GoalLibrary
from planning.decomposition.matcher import EncodeFn, GoalMatcher, normalise_goal_text
from planning.decomposition.subtask import (
    DecompositionError, DecompositionResult, GoalNotMatched, SceneSummary, SubTask,
)
from planning.decomposition.validation import validate_subtasks

# Measured on the shipped library (tests/test_decomposition.py): paraphrases score >= 0.60,
# unrelated sentences <= 0.51.
DEFAULT_MIN_SIMILARITY = 0.55


class ScriptedBackend:
    name = "scripted"

    def __init__(self, library: GoalLibrary, encode: EncodeFn | Callable[[], EncodeFn],
                 min_similarity: float = DEFAULT_MIN_SIMILARITY, *, lazy_encoder: bool = False):
        """``encode`` embeds texts; with ``lazy_encoder`` it is a factory called on first need."""
        if not 0.0 < min_similarity <= 1.0:
            raise ValueError(f"min_similarity must be in (0, 1], got {min_similarity}")
        self.library = library
        self.min_similarity = min_similarity
        self._encode_source = encode
        self._lazy = lazy_encoder
        self._matcher: GoalMatcher | None = None
        self._exact = {words: goal for goal in library.goals for words in goal.phrasings()}

    def _get_matcher(self) -> GoalMatcher:
        if self._matcher is None:
            encode = self._encode_source() if self._lazy else self._encode_source
            self._matcher = GoalMatcher(self.library, encode)
        return self._matcher

    def match_goal(self, goal: str) -> tuple[Goal, float]:
        """The library goal meant by ``goal`` and its similarity; raises GoalNotMatched."""
        text = normalise_goal_text(goal)
        if not text:
            raise DecompositionError("the goal is empty")
        if text in self._exact:
            return self._exact[text], 1.0
        found = self._get_matcher().match(text, self.min_similarity)
        if found.goal is None:
            raise GoalNotMatched(goal, found.similarity, self.min_similarity, found.nearest)
        return found.goal, found.similarity

    def decompose_detailed(self, goal: str,
                           scene_summary: SceneSummary | None = None) -> DecompositionResult:
        started = time.perf_counter()
        matched, similarity = self.match_goal(goal)
        outcome = validate_subtasks(list(matched.subtasks), scene_summary)
        if not outcome.ok:
            raise DecompositionError(
                f"goal '{matched.name}' does not fit this room: {'; '.join(outcome.problems)}")
        return DecompositionResult(
            goal=goal, subtasks=outcome.subtasks, backend_used=self.name,
            latency_s=time.perf_counter() - started, matched_goal=matched.name,
            similarity=similarity,
        )

    def decompose(self, goal: str, scene_summary: SceneSummary | None = None) -> list[SubTask]:
        return self.decompose_detailed(goal, scene_summary).subtasks
