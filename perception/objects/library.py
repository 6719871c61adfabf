"""The category registry and :func:`generate_object`, the library's single entry point.

``generate_object`` is a pure function of (category, variant, seed): the variant index picks
the deterministic shape parameters, the seed drives colours, small size jitter and mass
jitter. The result is normalised so it rests on z = 0 with its footprint centred on the
origin.
"""

from __future__ import annotations

import zlib

import numpy as np

from perception.objects import (
    bags,
    cookware,
    decor,
    electronics,
    household,
    kitchenware,
    office,
    stationery,
    tableware,
    textiles,
    tools,
    utensils,
)
from perception.objects.spec import GENERATOR_VERSION, BuildContext, CategoryDef, CategoryInfo, ObjectPart, ObjectSpec

_DEFS: dict[str, CategoryDef] = {
    d.name: d
    for d in (
        *kitchenware.CATEGORY_DEFS,
        *stationery.CATEGORY_DEFS,
        *household.CATEGORY_DEFS,
        *utensils.CATEGORY_DEFS,
        *cookware.CATEGORY_DEFS,
        *tableware.CATEGORY_DEFS,
        *office.CATEGORY_DEFS,
        *electronics.CATEGORY_DEFS,
        *textiles.CATEGORY_DEFS,
        *bags.CATEGORY_DEFS,
        *decor.CATEGORY_DEFS,
        *tools.CATEGORY_DEFS,
    )
}

CATEGORIES: tuple[str, ...] = tuple(_DEFS)

# Relative jitter of sizes and of the mass, driven by the seed.
SIZE_JITTER = 0.03
MASS_JITTER = 0.05


class UnknownCategoryError(ValueError):
    """Raised for a category name the library does not have; the message lists the known ones."""

    def __init__(self, name: str) -> None:
        super().__init__(f"unknown object category {name!r}; known categories: {', '.join(CATEGORIES)}")
        self.name = name


def _definition(category: str) -> CategoryDef:
    try:
        return _DEFS[category]
    except (KeyError, TypeError):
        raise UnknownCategoryError(str(category)) from None


def category_info(name: str) -> CategoryInfo:
    """Description, variant names, held-out variants and realistic size / mass bounds."""
    return _definition(name).info()


def num_variants(category: str) -> int:
    return len(_definition(category).variants)


def _rng(category: str, variant: int, seed: int) -> np.random.Generator:
    # crc32 rather than hash(): stable across processes and Python versions.
    return np.random.default_rng(np.random.SeedSequence([zlib.crc32(category.encode()), variant, seed]))


def generate_object(category: str, variant: int, seed: int) -> ObjectSpec:
    """Build one object. Deterministic: the same arguments give the same meshes and colours."""
    d = _definition(category)
    n = len(d.variants)
    if isinstance(variant, bool) or not isinstance(variant, (int, np.integer)) or not 0 <= variant < n:
        raise ValueError(f"variant of {category!r} must be an int in [0, {n - 1}], got {variant!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative int, got {seed!r}")
    variant, seed = int(variant), int(seed)
    params = d.variants[variant]
    ctx = BuildContext(rng=_rng(category, variant, seed), size_jitter=SIZE_JITTER)
    parts = d.build(params, ctx)

    lo = np.min([q.mesh.bounds[0] for q in parts], axis=0)
    hi = np.max([q.mesh.bounds[1] for q in parts], axis=0)
    offset = np.array([-(lo[0] + hi[0]) / 2.0, -(lo[1] + hi[1]) / 2.0, -lo[2]])
    placed = []
    for q in parts:
        m = q.mesh.copy()
        m.apply_translation(offset)
        placed.append(ObjectPart(q.name, m, q.rgba, q.collision))

    mass = float(params["mass"]) * (1.0 + ctx.rng.uniform(-MASS_JITTER, MASS_JITTER))
    mass = float(np.clip(mass, *d.mass_range))
    return ObjectSpec(
        category=category,
        variant=variant,
        seed=seed,
        held_out=variant == n - 1,
        parts=placed,
        mass_kg=round(mass, 6),
        friction=float(params.get("friction", d.friction)),
        generator_version=GENERATOR_VERSION,
    )
