"""Procedural object library (perception.objects) and its SDFormat export (systems.object_assets)."""

from __future__ import annotations

import subprocess
import sys
import threading
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from perception.objects import (
    CATEGORIES,
    GENERATOR_VERSION,
    ObjectSpec,
    UnknownCategoryError,
    category_info,
    generate_object,
    num_variants,
)
from systems.object_assets import object_sdf_path

EXPECTED = {"mug", "cup", "bottle", "bowl", "plate", "book", "notebook", "pen", "laptop", "lamp", "box", "sponge"}
ALL = [(c, v) for c in CATEGORIES for v in range(num_variants(c))]


def _rgba(spec: ObjectSpec) -> list[tuple[float, ...]]:
    return [p.rgba for p in spec.parts]


def test_categories_and_variant_counts():
    assert set(CATEGORIES) == EXPECTED
    for c in CATEGORIES:
        info = category_info(c)
        assert info.num_variants == num_variants(c) >= 5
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


def test_ranges_hold_across_seeds():
    for c in CATEGORIES:
        info = category_info(c)
        for v in range(num_variants(c)):
            for seed in (0, 1, 123456):
                spec = generate_object(c, v, seed)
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
        flags = [generate_object(c, v, 0).held_out for v in range(n)]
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

        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        (model,) = Parser(plant).AddModels(str(path))
        plant.Finalize()
        assert plant.GetModelInstanceName(model) == f"{c}_v0_s12"
        body = plant.GetBodyByName("body", model)
        assert body.default_mass() == pytest.approx(spec.mass_kg, rel=1e-6)
        assert len(plant.GetCollisionGeometriesForBody(body)) >= 1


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


def test_mug_drop_comes_to_rest_upright(tmp_path):
    from pydrake.geometry import Box
    from pydrake.math import RigidTransform
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    spec = generate_object("mug", 0, 0)
    builder = DiagramBuilder()
    config = MultibodyPlantConfig(time_step=0.002, contact_model="point", discrete_contact_approximation="sap")
    plant, _ = AddMultibodyPlant(config, builder)
    plant.RegisterCollisionGeometry(
        plant.world_body(), RigidTransform([0, 0, -0.05]), Box(1.0, 1.0, 0.1), "floor", CoulombFriction(0.8, 0.8)
    )
    (model,) = Parser(plant).AddModels(str(object_sdf_path(spec, tmp_path)))
    plant.Finalize()
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    body = plant.GetBodyByName("body", model)
    plant.SetFreeBodyPose(context, body, RigidTransform([0.0, 0.0, 0.02]))
    simulator.AdvanceTo(1.0)
    pose = plant.EvalBodyPoseInWorld(context, body)
    velocity = plant.EvalBodySpatialVelocityInWorld(context, body)
    tilt = np.degrees(np.arccos(np.clip(pose.rotation().matrix()[2, 2], -1.0, 1.0)))
    assert abs(pose.translation()[2]) < 0.003
    assert np.linalg.norm(pose.translation()[:2]) < 0.005
    assert tilt < 5.0
    assert np.linalg.norm(velocity.translational()) < 0.01
    assert np.linalg.norm(velocity.rotational()) < 0.1
