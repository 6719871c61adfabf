"""Plain dataclasses of the object library.

They hold numpy / trimesh data only (no Drake), so that dataset code, renderers and placement
logic in other layers can use an object without building a diagram.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import trimesh

RGBA = tuple[float, float, float, float]

# Bumped whenever a generator changes the geometry, colours or masses it produces, so that
# caches keyed on (category, variant, seed, generator_version) never serve stale objects.
GENERATOR_VERSION = 1


@dataclass(eq=False)
class ObjectPart:
    """One visually distinct piece of an object (a mug's body, its handle).

    Parts are separate so each can carry its own colour and its own convex collision hull;
    ``collision=False`` marks decorative inlays (a laptop's screen, a bottle's label) that lie
    inside another part's hull and would only add contact cost.
    """

    name: str
    mesh: trimesh.Trimesh
    rgba: RGBA
    collision: bool = True


@dataclass(eq=False)
class ObjectSpec:
    """A generated object: its parts in the object frame plus its physical properties.

    The object frame has z up and its origin at the centre of the object's bottom, so the
    object rests on the z = 0 plane when placed at a pose with z = 0.
    """

    category: str
    variant: int
    seed: int
    held_out: bool
    parts: list[ObjectPart]
    mass_kg: float
    friction: float
    generator_version: int = GENERATOR_VERSION

    @property
    def name(self) -> str:
        """A safe identifier (Drake model name, file name) such as ``mug_v0_s12``."""
        return f"{self.category}_v{self.variant}_s{self.seed}"

    def combined_mesh(self) -> trimesh.Trimesh:
        """All parts in one mesh (components are kept apart, vertices are not merged)."""
        return trimesh.util.concatenate([p.mesh for p in self.parts])

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) axis-aligned bounds [[xmin, ymin, zmin], [xmax, ymax, zmax]] in metres."""
        lo = np.min([p.mesh.bounds[0] for p in self.parts], axis=0)
        hi = np.max([p.mesh.bounds[1] for p in self.parts], axis=0)
        return np.array([lo, hi])

    @property
    def extents(self) -> np.ndarray:
        """x, y, z size in metres of the axis-aligned bounding box."""
        b = self.bounds
        return b[1] - b[0]

    @property
    def footprint_radius(self) -> float:
        """Radius of the smallest origin-centred circle in xy that contains the object."""
        return float(max(np.max(np.linalg.norm(p.mesh.vertices[:, :2], axis=1)) for p in self.parts))


@dataclass(frozen=True)
class CategoryInfo:
    """What a category is and the realistic bounds its generated objects stay within.

    The bounds are part of the library's contract (tests check them; placement and dataset
    code may rely on them), so they live here rather than only in tests.
    """

    name: str
    description: str
    num_variants: int
    variant_names: tuple[str, ...]
    held_out_variants: tuple[int, ...]
    extent_min: tuple[float, float, float]
    extent_max: tuple[float, float, float]
    mass_range: tuple[float, float]
    friction: float


@dataclass
class BuildContext:
    """Randomness handed to a generator: colours and small size jitter come from ``rng``."""

    rng: np.random.Generator
    size_jitter: float = 0.03

    def size(self, value: float) -> float:
        """``value`` scaled by a random factor in [1 - jitter, 1 + jitter]."""
        return float(value) * (1.0 + self.rng.uniform(-self.size_jitter, self.size_jitter))


Builder = Callable[[Mapping[str, Any], BuildContext], list[ObjectPart]]


@dataclass(frozen=True)
class CategoryDef:
    """Internal registry record: a category's bounds, its variant parameters and its builder.

    Every variant mapping holds at least ``name`` and ``mass`` (kg); the last variant is the
    held-out one.
    """

    name: str
    description: str
    variants: tuple[Mapping[str, Any], ...]
    build: Builder
    extent_min: tuple[float, float, float]
    extent_max: tuple[float, float, float]
    mass_range: tuple[float, float]
    friction: float

    def info(self) -> CategoryInfo:
        n = len(self.variants)
        return CategoryInfo(
            name=self.name,
            description=self.description,
            num_variants=n,
            variant_names=tuple(str(v["name"]) for v in self.variants),
            held_out_variants=(n - 1,),
            extent_min=self.extent_min,
            extent_max=self.extent_max,
            mass_range=self.mass_range,
            friction=self.friction,
        )
