"""Which library goal a goal in other words means: cosine similarity of sentence embeddings.

Each goal is represented by all its phrasings (name and aliases); its score for a query is
the best cosine similarity over them. The library's embeddings are computed once per
matcher. Below ``min_similarity`` nothing matches, and the caller gets the nearest goals to
show the user instead of a guess.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planning.decomposition.goal_library import Goal, GoalLibrary

# texts -> unit-length embeddings [len(texts), d]; perception.text_embedding provides one.
EncodeFn = Callable[[list[str]], np.ndarray]


@dataclass(frozen=True)
class GoalMatch:
    goal: Goal | None  # None when the best score is below the threshold
    similarity: float  # best score over the library
    nearest: list[tuple[str, float]]  # goal names by score, best first


def normalise_goal_text(text: str) -> str:
    """Lower case, single spaces, no trailing punctuation: what the library's phrasings are."""
    return " ".join(text.split()).lower().rstrip(".!?")


class GoalMatcher:
    def __init__(self, library: GoalLibrary, encode: EncodeFn):
        self.library = library
        self._encode = encode
        self._owners: list[int] = []
        phrasings: list[str] = []
        for index, goal in enumerate(library.goals):
            for words in goal.phrasings():
                phrasings.append(words)
                self._owners.append(index)
        self._phrasings = phrasings
        self._embeddings: np.ndarray | None = None

    def _library_embeddings(self) -> np.ndarray:
        if self._embeddings is None:
            self._embeddings = np.asarray(self._encode(self._phrasings), dtype=np.float32)
        return self._embeddings

    def scores(self, text: str) -> np.ndarray:
        """Best cosine similarity of ``text`` to each goal, in library order."""
        query = np.asarray(self._encode([normalise_goal_text(text)]), dtype=np.float32)[0]
        per_phrasing = self._library_embeddings() @ query
        best = np.full(len(self.library.goals), -1.0, dtype=np.float32)
        np.maximum.at(best, np.asarray(self._owners), per_phrasing)
        return best

    def match(self, text: str, min_similarity: float, n_nearest: int = 3) -> GoalMatch:
        scores = self.scores(text)
        order = np.argsort(-scores, kind="stable")
        nearest = [(self.library.goals[i].name, float(scores[i])) for i in order[:n_nearest]]
        best = int(order[0])
        goal = self.library.goals[best] if scores[best] >= min_similarity else None
        return GoalMatch(goal, float(scores[best]), nearest)
