"""Where every object of a scenario stands: explicit placements checked, samples drawn.

This is the semantic half of scenario validation: it needs the object library (sizes) and
the furniture (surfaces), and raises :class:`ScenarioError` with the field path when a
category is unknown, an object does not fit its surface, or a sample cannot be placed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from functools import lru_cache

import numpy as np

from perception.objects import (
    CATEGORIES,
    ObjectSpec,
    UnknownCategoryError,
    category_info,
    generate_object,
    num_variants,
)
from systems.errors import ScenarioError
from systems.furniture import (
    FURNITURE_KINDS,
    FurniturePiece,
    Surface,
    build_piece,
    build_user_piece,
    floor_surface,
    rotated_half_extents,
)
from systems.scenario import Scenario
from systems.user_assets import (
    category_warning,
    furniture_geometry,
    is_user_entry,
    object_from_placement,
)

EDGE_MARGIN = 0.01  # metres kept free between an object and a surface edge
GAP = 0.015  # metres kept free between two objects' footprint circles
SAMPLE_TRIES = 300


@dataclass(frozen=True)
class PlacedObject:
    """One object instance with its world pose (resting on its surface)."""

    name: str
    category: str
    variant: int
    seed: int
    held_out: bool
    surface: str  # furniture name or "floor"
    level: int
    xyz: tuple[float, float, float]  # world position of the object's bottom centre
    yaw: float  # world heading, radians
    footprint_radius: float
    height: float
    # A user object's spec (systems.user_assets); None for library objects, whose spec
    # object_spec(category, variant, seed) regenerates.
    user_spec: ObjectSpec | None = field(default=None, compare=False, repr=False)


def placed_spec(placed: PlacedObject) -> ObjectSpec:
    """The spec of a placed object, library or user."""
    if placed.user_spec is not None:
        return placed.user_spec
    return object_spec(placed.category, placed.variant, placed.seed)


@dataclass(frozen=True)
class Layout:
    """The resolved world: furniture pieces and placed objects."""

    furniture: tuple[FurniturePiece, ...]
    objects: tuple[PlacedObject, ...]
    # Problems worth a user's attention that do not stop the run (one line each).
    warnings: tuple[str, ...] = ()

    def piece(self, name: str) -> FurniturePiece:
        for piece in self.furniture:
            if piece.name == name:
                return piece
        raise KeyError(name)


@lru_cache(maxsize=512)
def object_spec(category: str, variant: int, seed: int) -> ObjectSpec:
    """Generated objects are deterministic in their arguments, so generate each once."""
    return generate_object(category, variant, seed)


class _SurfaceOccupancy:
    """Footprint circles already placed on each surface, to keep objects apart."""

    def __init__(self) -> None:
        self._circles: dict[tuple[str, int], list[tuple[float, float, float]]] = {}

    def free(self, surface: Surface, xy: tuple[float, float], radius: float) -> bool:
        for cx, cy, r in self._circles.get((surface.furniture, surface.level), []):
            if math.hypot(xy[0] - cx, xy[1] - cy) < radius + r + GAP:
                return False
        return True

    def add(self, surface: Surface, xy: tuple[float, float], radius: float) -> None:
        self._circles.setdefault((surface.furniture, surface.level), []).append(
            (xy[0], xy[1], radius)
        )


def _fits(surface: Surface, spec: ObjectSpec, local_xy: tuple[float, float],
          local_yaw: float) -> bool:
    hx, hy = rotated_half_extents(np.asarray(spec.extents), local_yaw)
    return (
        abs(local_xy[0]) + hx <= surface.half_size[0] - EDGE_MARGIN
        and abs(local_xy[1]) + hy <= surface.half_size[1] - EDGE_MARGIN
        and float(spec.extents[2]) < surface.clearance
    )


def _fits_somewhere(surface: Surface, spec: ObjectSpec) -> bool:
    return any(_fits(surface, spec, (0.0, 0.0), yaw) for yaw in (0.0, math.pi / 2))


def _place(name: str, spec: ObjectSpec, surface: Surface, local_xy: tuple[float, float],
           local_yaw: float, user: bool = False) -> PlacedObject:
    x, y = surface.to_world(local_xy)
    return PlacedObject(
        name=name, category=spec.category, variant=spec.variant, seed=spec.seed,
        held_out=spec.held_out, surface=surface.furniture, level=surface.level,
        xyz=(x, y, surface.center[2]), yaw=surface.yaw + local_yaw,
        footprint_radius=float(spec.footprint_radius), height=float(spec.extents[2]),
        user_spec=spec if user else None,
    )


def _knowledge_base():
    from perception.knowledge import load_knowledge_base

    return load_knowledge_base()


def _check_category(category: str, source: str, path: str) -> None:
    try:
        category_info(category)
    except UnknownCategoryError:
        known = ", ".join(CATEGORIES)
        raise ScenarioError(source, path, f"unknown category {category!r} (known: {known})") from None


def resolve_layout(scenario: Scenario, source: str, cache_dir: Path | None = None) -> Layout:
    """Resolve furniture and objects, or raise ScenarioError naming the offending field.

    ``cache_dir`` is where user furniture meshes are decomposed (default: the object cache).
    """
    pieces: list[FurniturePiece] = []
    warnings: list[str] = []
    for i, config in enumerate(scenario.room.furniture):
        if is_user_entry(config):
            path = f"room.furniture[{i}]"
            pieces.append(build_user_piece(config, furniture_geometry(config, source, path,
                                                                      cache_dir)))
            continue
        if config.kind not in FURNITURE_KINDS:
            known = ", ".join(FURNITURE_KINDS)
            raise ScenarioError(source, f"room.furniture[{i}].kind",
                                f"unknown furniture kind {config.kind!r} (known: {known})")
        pieces.append(build_piece(config))
    by_name = {piece.name: piece for piece in pieces}
    floor = floor_surface(scenario.room.size)
    occupancy = _SurfaceOccupancy()
    placed: list[PlacedObject] = []
    used_names: set[str] = set()
    rng = np.random.default_rng(scenario.random_seed)

    def unique_name(category: str) -> str:
        n = 1
        while f"{category}_{n}" in used_names:
            n += 1
        return f"{category}_{n}"

    def surface_of(on: str, level: int, path: str) -> Surface:
        if on == "floor":
            return floor
        if on not in by_name:
            raise ScenarioError(source, path, f"no furniture named {on!r}")
        if not by_name[on].surfaces:
            raise ScenarioError(source, path, f"{on!r} has no surface (a user piece needs "
                                "surface_height to carry objects)")
        try:
            return by_name[on].surface(level)
        except IndexError:
            count = len(by_name[on].surfaces)
            raise ScenarioError(source, path, f"{on!r} has levels 0..{count - 1} (or -1 for the top)") from None

    for i, placement in enumerate(scenario.objects):
        path = f"objects[{i}]"
        user = is_user_entry(placement)
        if user:
            spec = object_from_placement(placement, source, path)
            warning = category_warning(placement.category, _knowledge_base())
            if warning:
                warnings.append(f"{source}: {path}.category: {warning}")
        else:
            _check_category(placement.category, source, f"{path}.category")
            count = num_variants(placement.category)
            if not 0 <= placement.variant < count:
                raise ScenarioError(source, f"{path}.variant",
                                    f"{placement.category} has variants 0..{count - 1}")
        if len(placement.xy) != 2:
            raise ScenarioError(source, f"{path}.xy", "must be [x, y]")
        name = placement.name or unique_name(placement.category)
        if name in used_names:
            raise ScenarioError(source, f"{path}.name", f"duplicate object name {name!r}")
        surface = surface_of(placement.surface, placement.level, f"{path}.surface")
        seed = placement.seed if placement.seed is not None else int(rng.integers(0, 2**31 - 1))
        if not user:
            spec = object_spec(placement.category, placement.variant, seed)
        local_xy = (float(placement.xy[0]), float(placement.xy[1]))
        local_yaw = math.radians(placement.yaw_deg)
        if surface is floor:  # floor coordinates are world coordinates
            local_yaw -= floor.yaw
        if not _fits(surface, spec, local_xy, local_yaw):
            raise ScenarioError(
                source, f"{path}.xy",
                f"{placement.category} ({spec.extents[0]:.2f} x {spec.extents[1]:.2f} x "
                f"{spec.extents[2]:.2f} m) does not fit on {placement.surface!r} at {list(local_xy)}",
            )
        if not occupancy.free(surface, local_xy, spec.footprint_radius):
            raise ScenarioError(source, f"{path}.xy",
                                f"{name} overlaps an object placed before it on {placement.surface!r}")
        occupancy.add(surface, local_xy, spec.footprint_radius)
        placed.append(_place(name, spec, surface, local_xy, local_yaw, user))
        used_names.add(name)

    for i, sample in enumerate(scenario.sample_objects):
        path = f"sample_objects[{i}]"
        if sample.count < 0:
            raise ScenarioError(source, f"{path}.count", "must be >= 0")
        categories = list(sample.categories) or list(CATEGORIES)
        for j, category in enumerate(categories):
            _check_category(category, source, f"{path}.categories[{j}]")
        if not sample.surfaces:
            raise ScenarioError(source, f"{path}.surfaces", "name at least one furniture piece or floor")
        surfaces: list[Surface] = []
        for j, on in enumerate(sample.surfaces):
            piece_surfaces = (floor,) if on == "floor" else None
            if piece_surfaces is None:
                if on not in by_name:
                    raise ScenarioError(source, f"{path}.surfaces[{j}]", f"no furniture named {on!r}")
                piece_surfaces = by_name[on].surfaces
            surfaces.extend(piece_surfaces)
        for k in range(sample.count):
            category = categories[int(rng.integers(len(categories)))]
            variants = [
                v for v in range(num_variants(category))
                if sample.include_held_out or not object_spec(category, v, 0).held_out
            ]
            variant = variants[int(rng.integers(len(variants)))]
            spec = object_spec(category, variant, int(rng.integers(0, 2**31 - 1)))
            candidates = [s for s in surfaces if _fits_somewhere(s, spec)]
            if not candidates:
                raise ScenarioError(
                    source, f"{path}.surfaces",
                    f"a {category} ({spec.extents[0]:.2f} x {spec.extents[1]:.2f} x "
                    f"{spec.extents[2]:.2f} m) fits on none of {list(sample.surfaces)}",
                )
            for _ in range(SAMPLE_TRIES):
                surface = candidates[int(rng.integers(len(candidates)))]
                local_yaw = float(rng.uniform(-math.pi, math.pi))
                hx, hy = surface.half_size
                local_xy = (float(rng.uniform(-hx, hx)), float(rng.uniform(-hy, hy)))
                if _fits(surface, spec, local_xy, local_yaw) and occupancy.free(
                    surface, local_xy, spec.footprint_radius
                ):
                    break
            else:
                raise ScenarioError(
                    source, f"{path}.count",
                    f"could not place object {k + 1} of {sample.count} (a {category}) on "
                    f"{list(sample.surfaces)}: the surfaces are full",
                )
            name = unique_name(category)
            occupancy.add(surface, local_xy, spec.footprint_radius)
            placed.append(_place(name, spec, surface, local_xy, local_yaw))
            used_names.add(name)
    return Layout(furniture=tuple(pieces), objects=tuple(placed), warnings=tuple(warnings))
