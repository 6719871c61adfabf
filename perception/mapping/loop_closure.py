"""Loop closures: match a new keyframe against earlier ones and verify the match by ICP.

Candidates are earlier keyframes (at least ``min_separation`` keyframes back, so that a
loop adds information odometry does not already have) whose current pose estimate is within
``radius`` and ``max_angle_deg`` of the new one: a depth camera only overlaps with views
taken from near the same place looking the same way. The nearest few are verified by ICP of
the new keyframe's cloud against a submap around the candidate; a match is kept when the
clouds overlap (fitness) and agree (RMSE), and when the 6-DoF result stays planar, which a
correct match between two views of a robot on a flat floor must.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from perception.mapping.registration import Alignment, RegistrationCloud, align, merge
from perception.mapping.se2 import between, from_transform, to_transform, wrap_angle


@dataclass(frozen=True)
class LoopSettings:
    """Candidate search and verification thresholds."""

    radius: float = 1.0
    max_angle_deg: float = 45.0
    min_separation: int = 5
    max_candidates: int = 3
    min_fitness: float = 0.5
    max_rmse: float = 0.03
    submap_neighbours: int = 2
    voxel_size: float = 0.05
    max_planar_error: tuple[float, float] = (0.03, math.radians(1.5))  # z (m), roll/pitch


@dataclass(frozen=True)
class LoopClosure:
    """Keyframe ``query`` seen from keyframe ``match``: ``delta`` is its pose in match's frame."""

    query: int
    match: int
    delta: np.ndarray
    fitness: float
    rmse: float


class LoopDetector:
    """Keeps each keyframe's cloud (base frame) and finds verified loops for new ones."""

    def __init__(self, settings: LoopSettings = LoopSettings()):
        self.settings = settings
        self._clouds: dict[int, RegistrationCloud] = {}
        self.attempts = 0
        self.last_alignment: Alignment | None = None

    def add(self, key: int, points_B: np.ndarray) -> None:
        self._clouds[key] = RegistrationCloud.from_points(points_B, self.settings.voxel_size)

    def candidates(self, key: int, poses: np.ndarray) -> list[int]:
        """Earlier keyframes near ``poses[key]``, nearest first (at most max_candidates)."""
        s = self.settings
        last = key - s.min_separation
        if last < 0:
            return []
        earlier = poses[: last + 1]
        distance = np.hypot(*(earlier[:, :2] - poses[key, :2]).T)
        angle = np.abs(wrap_angle(earlier[:, 2] - poses[key, 2]))
        ok = (distance <= s.radius) & (angle <= math.radians(s.max_angle_deg))
        order = [int(i) for i in np.argsort(distance + 0.3 * angle) if ok[i]]
        chosen: list[int] = []
        for i in order:  # spread the checks over different parts of the past
            if all(abs(i - c) > 2 * s.submap_neighbours for c in chosen):
                chosen.append(i)
            if len(chosen) == s.max_candidates:
                break
        return chosen

    def match_submap(self, query: int, match: int, keys, poses: np.ndarray) -> LoopClosure | None:
        """ICP of keyframe ``query`` against keyframes ``keys`` placed in ``match``'s frame.

        Starts from the current estimate ``poses`` (K x 3); returns the verified relative
        pose, or None when the clouds do not overlap and agree well enough.
        """
        self.attempts += 1
        parts = [self._clouds[k].transformed(to_transform(between(poses[match], poses[k])))
                 for k in keys]
        if not parts:
            return None
        target = merge(parts)
        initial = to_transform(between(poses[match], poses[query]))
        result = align(self._clouds[query], target, initial)
        self.last_alignment = result
        s = self.settings
        X = result.transform
        tilt = math.acos(float(np.clip(X[2, 2], -1.0, 1.0)))  # of the aligned z axis
        planar = abs(X[2, 3]) <= s.max_planar_error[0] and tilt <= s.max_planar_error[1]
        if result.fitness >= s.min_fitness and result.rmse <= s.max_rmse and planar:
            return LoopClosure(query, match, from_transform(X), result.fitness, result.rmse)
        return None

    def verify(self, query: int, match: int, poses: np.ndarray) -> LoopClosure | None:
        """Match keyframe ``query`` against the submap around the earlier keyframe ``match``."""
        n = self.settings.submap_neighbours
        keys = [k for k in range(match - n, match + n + 1)
                if k in self._clouds and query - k >= self.settings.min_separation]
        return self.match_submap(query, match, keys, poses)

    def detect(self, key: int, poses: np.ndarray) -> list[LoopClosure]:
        """Verified loop closures of keyframe ``key`` given current pose estimates (K x 3)."""
        found = []
        for match in self.candidates(key, poses):
            loop = self.verify(key, match, poses)
            if loop is not None:
                found.append(loop)
        return found

