"""Procedural object library (perception.objects) and its SDFormat export (systems.object_assets)."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
import xml.etree.ElementTree as ET
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from perception.objects import (
    CATEGORIES,
    GENERATOR_VERSION,
    ObjectSpec,
    UnknownCategoryError,
    category_info,
    generate_object,
    num_variants,
)
from systems.object_assets import MAX_INERTIA_RATIO, conditioned_inertia, object_sdf_path

FIRST = ("mug", "cup", "bottle", "bowl", "plate", "book", "notebook", "pen", "laptop", "lamp", "box", "sponge")
# The names the knowledge base refers to: exactly these, spelled so.
ADDED = ("glass", "pitcher", "kettle", "pan", "pot", "spoon", "fork", "knife", "spatula", "napkin", "towel", "brush",
         "pencil_cup", "scissors", "tape", "stapler", "keyboard", "mouse", "phone", "remote", "basket", "backpack",
         "vase", "cushion", "hammer", "screwdriver", "toothbrush", "umbrella", "shoulder_bag", "plastic_bag",
         "paper_cup", "tray", "cutting_board", "ruler", "candle")
EXPECTED = set(FIRST) | set(ADDED)
ALL = [(c, v) for c in CATEGORIES for v in range(num_variants(c))]
MAX_TRIANGLES = 3000  # the renderer is software: the added categories stay under this
# The centre of mass must lie this far inside the support polygon (collision vertices on the table).
SUPPORT_TOL = 0.001
SUPPORT_MARGIN = 0.001


def _rgba(spec: ObjectSpec) -> list[tuple[float, ...]]:
    return [p.rgba for p in spec.parts]


@lru_cache(maxsize=None)
def _gen(category: str, variant: int, seed: int) -> ObjectSpec:
    """Generation is deterministic, so tests that only read an object share one copy."""
    return generate_object(category, variant, seed)


def _support_margin(spec: ObjectSpec) -> float:
    """How far (m) the centre of mass (uniform density, as the SDF export assumes) lies inside
    the convex hull of the colliding vertices that touch the table; negative when outside."""
    verts = np.vstack([p.mesh.vertices for p in spec.parts if p.collision])
    xy = verts[verts[:, 2] <= SUPPORT_TOL, :2]
    com = spec.combined_mesh().center_mass
    hull = ConvexHull(xy)
    return float(-np.max(hull.equations[:, :2] @ com[:2] + hull.equations[:, 2]))


def test_categories_and_variant_counts():
    assert set(CATEGORIES) == EXPECTED and len(CATEGORIES) == 47
    assert CATEGORIES[: len(FIRST)] == FIRST  # appended: indices of the first twelve are kept
    for c in CATEGORIES:
        info = category_info(c)
        assert info.num_variants == num_variants(c) >= (6 if c in ADDED else 5)
        assert len(info.variant_names) == info.num_variants
        assert info.held_out_variants == (info.num_variants - 1,)
        assert all(lo <= hi for lo, hi in zip(info.extent_min, info.extent_max))
        assert 0 < info.mass_range[0] < info.mass_range[1]


@pytest.mark.parametrize("category,variant", ALL, ids=[f"{c}-{v}" for c, v in ALL])
def test_every_variant_is_closed_resting_and_realistic(category, variant):
    info = category_info(category)
    spec = generate_object(category, variant, seed=7)
    assert spec.category == category and spec.variant == variant and spec.seed == 7
    assert spec.generator_version == GENERATOR_VERSION
    assert spec.held_out == (variant == info.num_variants - 1)
    assert spec.parts and len({p.name for p in spec.parts}) == len(spec.parts)
    for part in spec.parts:
        m = part.mesh
        assert m.is_watertight, part.name
        assert m.is_winding_consistent, part.name
        assert m.volume > 0, part.name
        assert len(part.rgba) == 4 and all(0.0 <= c <= 1.0 for c in part.rgba)
    assert any(p.collision for p in spec.parts)
    b = spec.bounds
    assert b[0, 2] == pytest.approx(0.0, abs=1e-9)  # rests on z = 0
    assert (b[0, 0] + b[1, 0]) / 2 == pytest.approx(0.0, abs=1e-9)  # footprint centred
    assert (b[0, 1] + b[1, 1]) / 2 == pytest.approx(0.0, abs=1e-9)
    ext = spec.extents
    assert np.all(ext >= np.array(info.extent_min)), (ext, info.extent_min)
    assert np.all(ext <= np.array(info.extent_max)), (ext, info.extent_max)
    assert info.mass_range[0] <= spec.mass_kg <= info.mass_range[1]
    assert 0.1 <= spec.friction <= 1.2
    # The footprint circle holds the xy box's corners and not much more.
    half = ext[:2] / 2
    assert np.hypot(*half) + 1e-9 >= spec.footprint_radius >= half.max() - 1e-9
    assert spec.combined_mesh().is_volume
    # It rests stably as built: the centre of mass is over what touches the table.
    assert _support_margin(spec) >= SUPPORT_MARGIN
    if category in ADDED:
        assert sum(len(p.mesh.faces) for p in spec.parts) <= MAX_TRIANGLES


def test_ranges_hold_across_seeds():
    for c in CATEGORIES:
        info = category_info(c)
        for v in range(num_variants(c)):
            for seed in (0, 123456):  # seed 7 is checked per variant above
                spec = _gen(c, v, seed)
                assert np.all(spec.extents >= info.extent_min) and np.all(spec.extents <= info.extent_max)
                assert info.mass_range[0] <= spec.mass_kg <= info.mass_range[1]


def test_realistic_reference_sizes():
    mug = generate_object("mug", 0, 0)
    body = next(p for p in mug.parts if p.name == "body").mesh
    assert 0.075 <= body.extents[0] <= 0.085 and 0.09 <= mug.extents[2] <= 0.10
    assert 0.25 <= mug.mass_kg <= 0.35
    assert {"body", "handle"} <= {p.name for p in mug.parts}
    laptop = generate_object("laptop", 0, 0)
    assert {"base", "lid"} <= {p.name for p in laptop.parts}
    assert 0.29 <= laptop.extents[0] <= 0.35 and 1.0 <= laptop.mass_kg <= 2.0
    lamp = generate_object("lamp", 0, 0)
    assert {"base", "stem", "shade"} <= {p.name for p in lamp.parts}
    book = generate_object("book", 0, 0)
    cover, pages = (next(p for p in book.parts if p.name == n) for n in ("cover", "pages"))
    assert cover.rgba != pages.rgba


def _by_name(category: str, variant_name: str) -> ObjectSpec:
    return _gen(category, category_info(category).variant_names.index(variant_name), 0)


def _part(spec: ObjectSpec, name: str):
    return next(p for p in spec.parts if p.name == name).mesh


def test_added_categories_have_real_world_sizes():
    knife = _by_name("knife", "table")
    assert 0.20 <= knife.extents[0] <= 0.24 and 0.05 <= knife.mass_kg <= 0.07 and knife.extents[2] <= 0.012
    assert 0.18 <= _by_name("spoon", "tablespoon").extents[0] <= 0.21
    assert 0.18 <= _by_name("fork", "dinner").extents[0] <= 0.22
    kettle = _by_name("kettle", "electric_jug")
    assert 0.9 <= kettle.mass_kg <= 1.5 and 0.20 <= kettle.extents[2] <= 0.30
    assert np.allclose(_by_name("towel", "hand_towel_folded").extents, (0.25, 0.15, 0.025), rtol=0.1)
    assert np.allclose(_by_name("towel", "bath_towel_folded").extents, (0.35, 0.25, 0.06), rtol=0.1)
    assert np.allclose(_by_name("cushion", "square_40").extents, (0.40, 0.40, 0.13), rtol=0.1)
    stick, compact = _by_name("umbrella", "stick_classic"), _by_name("umbrella", "compact_folding")
    assert 0.6 <= stick.extents[0] <= 0.95 and compact.extents[0] <= 0.35
    assert stick.extents[1] <= 0.15 and stick.extents[2] <= 0.08  # lying on its side
    standing, lying = _by_name("backpack", "daypack_standing"), _by_name("backpack", "daypack_lying")
    assert 0.40 <= standing.extents[2] <= 0.50 and 0.7 <= standing.mass_kg <= 0.9
    assert lying.extents[2] <= 0.20 and 0.40 <= lying.extents[1] <= 0.50
    assert _by_name("plastic_bag", "crumpled_flat").extents[2] <= 0.06
    assert _by_name("plastic_bag", "filled_carrier").extents[2] >= 0.25
    pan = _by_name("pan", "frying_24")
    assert 0.23 <= _part(pan, "body").extents[0] <= 0.25 and _part(pan, "handle").extents[1] <= 0.04
    assert 0.29 <= _by_name("ruler", "plastic_30cm").extents[0] <= 0.33


GRASP_PARTS = {"handle", "handles", "strap", "rim", "tab", "knot"}


def _narrowest_waist(spec: ObjectSpec) -> float:
    """Smallest horizontal width of the object between 20 % and 90 % of its height (a vase's neck)."""
    verts = np.vstack([p.mesh.vertices for p in spec.parts if p.collision])
    widths = []
    for z in np.linspace(0.2, 0.9, 15) * spec.extents[2]:
        band = verts[np.abs(verts[:, 2] - z) < 0.004]
        if len(band):
            widths.append(np.ptp(band[:, :2], axis=0).max())
    return min(widths)


def test_added_objects_fit_the_gripper_somewhere():
    """The gripper opens 0.11 m: each added object has a dimension under 0.10 m to take it by
    (its width or height, a handle, strap, rim or knot, a vase's neck). Cushions are soft and
    are the exception."""
    for c in ADDED:
        for v in range(num_variants(c)):
            spec = _gen(c, v, 0)
            handles = [p.mesh.extents.min() for p in spec.parts if p.name in GRASP_PARTS]
            ok = spec.extents.min() <= 0.10 or (handles and min(handles) <= 0.10) or _narrowest_waist(spec) <= 0.10
            assert ok or c == "cushion", (c, v)


@pytest.mark.skipif(
    not (Path(__file__).resolve().parents[1] / "perception" / "knowledge" / "categories.py").is_file(),
    reason="the knowledge base's category list is not in this tree",
)
def test_categories_are_the_knowledge_base_list():
    from perception.knowledge.categories import EXPECTED_CATEGORIES

    assert set(CATEGORIES) == set(EXPECTED_CATEGORIES)


def test_generation_is_fast_and_light():
    """The renderer is software and scenes hold many objects: on average at most 20 ms of CPU
    per added object."""
    for c in ADDED:  # warm imports and caches outside the timing
        generate_object(c, 0, 99)
    t0 = time.process_time()
    n = 0
    for c in ADDED:
        for v in range(num_variants(c)):
            generate_object(c, v, 5)
            n += 1
    assert (time.process_time() - t0) / n < 0.020


def test_seed_changes_colours_and_is_deterministic():
    for c in CATEGORIES:
        a, b, a2 = generate_object(c, 0, 1), generate_object(c, 0, 2), generate_object(c, 0, 1)
        assert _rgba(a) != _rgba(b), c
        assert _rgba(a) == _rgba(a2), c
        assert a.mass_kg == a2.mass_kg
        for pa, pa2 in zip(a.parts, a2.parts):
            assert np.array_equal(pa.mesh.vertices, pa2.mesh.vertices)
            assert np.array_equal(pa.mesh.faces, pa2.mesh.faces)
        # size jitter is small: same variant, different seed, similar size
        assert np.allclose(a.extents, b.extents, rtol=0.08)


def test_held_out_is_last_variant_only():
    for c in CATEGORIES:
        n = num_variants(c)
        flags = [_gen(c, v, 0).held_out for v in range(n)]
        assert flags == [False] * (n - 1) + [True]


def test_unknown_category_and_bad_arguments():
    with pytest.raises(UnknownCategoryError) as err:
        generate_object("spaceship", 0, 0)
    assert isinstance(err.value, ValueError)
    for c in CATEGORIES:
        assert c in str(err.value)
    with pytest.raises(UnknownCategoryError):
        category_info("spaceship")
    with pytest.raises(UnknownCategoryError):
        num_variants("spaceship")
    with pytest.raises(ValueError):
        generate_object("mug", num_variants("mug"), 0)
    with pytest.raises(ValueError):
        generate_object("mug", 0, -1)


def test_perception_objects_does_not_import_drake():
    code = "import sys, perception.objects; assert 'pydrake' not in sys.modules and 'systems' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=Path(__file__).resolve().parents[1])


def test_sdf_per_category_parses_with_mass_and_geometry(tmp_path):
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    # All categories go into one plant (one Finalize): far cheaper than a plant each.
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    added = []
    for c in CATEGORIES:
        spec = generate_object(c, 0, 12)
        path = object_sdf_path(spec, tmp_path)
        assert path.is_file() and tmp_path in path.parents
        root = ET.parse(path).getroot()
        assert root.get("version") == "1.9"
        assert root.find("model").get("name") == f"{c}_v0_s12"
        link = root.find("model/link")
        assert link.get("name") == "body"
        assert len(link.findall("visual")) == len(spec.parts)
        for uri in link.iter("uri"):
            obj = path.parent / uri.text
            assert obj.is_file() and "\nvn " in obj.read_text()
        assert len(link.findall("collision")) >= sum(p.collision for p in spec.parts)
        assert link.find("collision/{http://drake.mit.edu}proximity_properties") is not None

        (model,) = Parser(plant).AddModels(str(path))
        added.append((c, spec, model))
    plant.Finalize()
    for c, spec, model in added:
        assert plant.GetModelInstanceName(model) == f"{c}_v0_s12"
        body = plant.GetBodyByName("body", model)
        assert body.default_mass() == pytest.approx(spec.mass_kg, rel=1e-6)
        assert len(plant.GetCollisionGeometriesForBody(body)) >= 1
        M = body.default_spatial_inertia()  # about the body origin (bottom centre)
        moments = M.Shift(M.get_com()).CalcRotationalInertia().CalcPrincipalMomentsOfInertia()
        assert moments.max() <= MAX_INERTIA_RATIO * moments.min() * (1 + 1e-6), c


def test_long_thin_inertias_are_conditioned_and_keep_their_axes():
    """An umbrella's 140 : 1 moments (explicit gyroscopic terms blow up when it spins) are
    raised to at most 8 : 1 about the same principal axes; a round bowl's stay as they are."""
    R = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))[0]
    thin = R @ np.diag([3.6e-4, 0.05, 0.05]) @ R.T
    moments, axes = np.linalg.eigh(conditioned_inertia(thin))
    assert moments == pytest.approx([0.05 / MAX_INERTIA_RATIO, 0.05, 0.05])
    assert abs(axes[:, 0] @ R[:, 0]) == pytest.approx(1.0)  # the long axis is still the long one
    round_ = np.diag([0.002, 0.002, 0.003])
    assert conditioned_inertia(round_) == pytest.approx(round_)


def test_sdf_cache_reuse_and_location(tmp_path, monkeypatch):
    spec = generate_object("bowl", 1, 3)
    first = object_sdf_path(spec, tmp_path)
    assert first.parent.parent == (tmp_path / "objects").resolve()
    stamp = {p.name: p.stat().st_mtime_ns for p in first.parent.iterdir()}
    again = object_sdf_path(generate_object("bowl", 1, 3), tmp_path)
    assert again == first
    assert {p.name: p.stat().st_mtime_ns for p in first.parent.iterdir()} == stamp
    other = object_sdf_path(generate_object("bowl", 1, 4), tmp_path)
    assert other.parent != first.parent
    # default root comes from AFX_CACHE_DIR
    monkeypatch.setenv("AFX_CACHE_DIR", str(tmp_path / "env_cache"))
    from_env = object_sdf_path(spec)
    assert (tmp_path / "env_cache" / "objects").resolve() in from_env.parents


def test_sdf_concurrent_writers_agree(tmp_path):
    spec = generate_object("laptop", 2, 5)
    results, errors = [], []

    def work():
        try:
            results.append(object_sdf_path(spec, tmp_path))
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(set(results)) == 1
    leftovers = [p for p in (tmp_path / "objects").iterdir() if p.name.startswith(".")]
    assert leftovers == []


def _settle(spec: ObjectSpec, cache: Path, z: float, tilt_deg: float = 0.0, seconds: float = 1.0):
    """Drop ``spec`` (tilted about x and y by ``tilt_deg``) from height ``z`` onto a floor with
    point contact; returns its final tilt (deg), position and speeds."""
    from pydrake.geometry import Box
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    config = MultibodyPlantConfig(time_step=0.002, contact_model="point", discrete_contact_approximation="sap")
    plant, _ = AddMultibodyPlant(config, builder)
    plant.RegisterCollisionGeometry(
        plant.world_body(), RigidTransform([0, 0, -0.05]), Box(2.0, 2.0, 0.1), "floor", CoulombFriction(0.8, 0.8)
    )
    (model,) = Parser(plant).AddModels(str(object_sdf_path(spec, cache)))
    plant.Finalize()
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    body = plant.GetBodyByName("body", model)
    a = np.radians(tilt_deg)
    tilted = RotationMatrix.MakeXRotation(a) @ RotationMatrix.MakeYRotation(a)
    plant.SetFreeBodyPose(context, body, RigidTransform(tilted, [0.0, 0.0, z]))
    simulator.AdvanceTo(seconds)
    pose = plant.EvalBodyPoseInWorld(context, body)
    velocity = plant.EvalBodySpatialVelocityInWorld(context, body)
    tilt = np.degrees(np.arccos(np.clip(pose.rotation().matrix()[2, 2], -1.0, 1.0)))
    return tilt, pose.translation(), np.linalg.norm(velocity.translational()), np.linalg.norm(velocity.rotational())


def test_mug_drop_comes_to_rest_upright(tmp_path):
    tilt, position, speed, spin = _settle(generate_object("mug", 0, 0), tmp_path, z=0.02)
    assert abs(position[2]) < 0.003
    assert np.linalg.norm(position[:2]) < 0.005
    assert tilt < 5.0
    assert speed < 0.01
    assert spin < 0.1


def _assert_rights_itself(spec: ObjectSpec, cache: Path, seconds: float) -> None:
    """Dropped 1 cm with a 3 degree tilt, the object settles back into the pose it was built in:
    that pose is a stable rest (a pen with a round barrel, say, would roll away instead). Tall
    objects rock for a while under point contact, hence ``seconds``."""
    tilt, position, speed, spin = _settle(spec, cache, z=0.01, tilt_deg=3.0, seconds=seconds)
    assert tilt < 1.0, (spec.name, tilt)
    assert abs(position[2]) < 0.003 and np.linalg.norm(position[:2]) < 0.01, (spec.name, position)
    assert speed < 0.01 and spin < 0.1, (spec.name, speed, spin)


# The added objects most at risk of tipping: arched utensils, handles far out, lying on a side.
TIPPY = [("spoon", 0), ("pan", 0), ("pot", 3), ("umbrella", 0), ("hammer", 0), ("glass", 4), ("backpack", 1),
         ("toothbrush", 0)]


@pytest.mark.parametrize("category,variant", TIPPY, ids=[f"{c}-{v}" for c, v in TIPPY])
def test_added_objects_rest_stably(category, variant, tmp_path):
    _assert_rights_itself(_gen(category, variant, 0), tmp_path, seconds=1.0)


ADDED_ALL = [(c, v) for c in ADDED for v in range(num_variants(c))]


@pytest.mark.slow
@pytest.mark.parametrize("category,variant", ADDED_ALL, ids=[f"{c}-{v}" for c, v in ADDED_ALL])
def test_every_added_variant_rests_stably(category, variant, tmp_path):
    _assert_rights_itself(_gen(category, variant, 0), tmp_path, seconds=3.0)
