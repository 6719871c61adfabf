"""User meshes and model files as scenario objects and furniture, with a real mesh: the mug
that ships in pybullet_data (an open handle tube on a closed cup, 0.08 x 0.12 x 0.10 m)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import trimesh
from scipy.spatial import cKDTree
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from typer.testing import CliRunner

from afx.main import app
from perception.objects.user_mesh import (
    DecompositionConfig,
    MeshImport,
    UserMeshError,
    load_user_mesh,
    mass_properties,
)
from perception.pointcloud import depth_to_cloud
from planning.grasp import GraspPlan, plan_grasps
from planning.obstacles import ObstacleBox
from systems import ScenarioError, load_scenario
from systems.cameras import camera_intrinsics
from systems.layout import placed_spec, resolve_layout
from systems.station import build_station
from systems.user_assets import decompose, resolve_asset_path

pybullet_data = pytest.importorskip("pybullet_data")
DATA = Path(pybullet_data.getDataPath())
MUG = DATA / "objects" / "mug.obj"
MUG_URI = "package://pybullet_data/objects/mug.obj"
TABLE_TOP = 0.75
CAMERA = ("{name: head, width: 640, height: 480, fps: 10.0, focal: !FovDegrees {y: 58.0}, "
          "z_far: 8.0, X_PB: {base_frame: 'afx_base::head_camera_link', "
          "rotation: !Rpy {deg: [-90.0, 0.0, -90.0]}}}")


def _scenario_text(objects: str, furniture: str = "", duration: float = 1.5) -> str:
    table = "{name: table, kind: table, xy: [0.9, 0.0], yaw_deg: 90}"
    pieces = ", ".join(p for p in (table, furniture) if p)
    return (f"{{random_seed: 3, simulation_duration: {duration}, "
            f"room: {{size: [4.0, 4.0], furniture: [{pieces}]}}, objects: [{objects}], "
            f"robot: {{base_xy: [0.1, 0.0], head_tilt_deg: 40}}, cameras: {{head: {CAMERA}}}}}")


MUG_ENTRY = (f"{{name: user_mug, category: mug, mesh: '{MUG_URI}', mass: 0.3, "
             "color: [0.85, 0.2, 0.2, 1.0], surface: table, xy: [0.05, 0.0], yaw_deg: 30}")
BOX_ENTRY = "{category: box, variant: 3, surface: table, xy: [-0.2, 0.15]}"


# --------------------------------------------------------------------------- the mesh
def test_mug_is_repaired_and_rests_as_authored() -> None:
    loaded = load_user_mesh(MUG)
    assert loaded.mesh.is_watertight and loaded.mesh.is_winding_consistent
    assert any("closed holes" in r for r in loaded.repairs)  # the handle tube's two ends
    assert loaded.rest.startswith("authored")  # z-up and stable on its bottom
    np.testing.assert_allclose(loaded.mesh.extents, [0.082, 0.1216, 0.1], atol=1e-3)
    assert abs(loaded.mesh.bounds[0][2]) < 1e-9  # rests on z = 0
    mass, com, inertia = mass_properties(loaded.mesh, 0.3)
    assert mass == 0.3 and 0.03 < com[2] < 0.06  # below mid-height: the bottom is solid
    eigenvalues = np.linalg.eigvalsh(inertia)
    assert np.all(eigenvalues > 0) and eigenvalues.max() < 2 * eigenvalues.min()


def test_units_and_up_axis_give_the_same_object(tmp_path: Path) -> None:
    original = load_user_mesh(MUG).mesh
    raw = trimesh.load(str(MUG), force="mesh")
    y_up_mm = raw.copy()
    y_up_mm.apply_transform(trimesh.transformations.rotation_matrix(-math.pi / 2, [1, 0, 0]))
    y_up_mm.apply_scale(1000.0)
    for suffix in (".stl", ".glb"):
        path = tmp_path / f"mug_mm_yup{suffix}"
        y_up_mm.export(str(path))
        converted = load_user_mesh(path, MeshImport(units="mm", up_axis="y")).mesh
        np.testing.assert_allclose(converted.bounds, original.bounds, atol=1e-5)
        np.testing.assert_allclose(converted.volume, original.volume, rtol=1e-5)


def test_a_tipped_mesh_is_turned_onto_a_stable_face(tmp_path: Path) -> None:
    box = trimesh.creation.box([0.2, 0.1, 0.05])
    box.apply_transform(trimesh.transformations.rotation_matrix(0.6, [1, 0.3, 0]))
    path = tmp_path / "tipped.ply"
    box.export(str(path))
    loaded = load_user_mesh(path)
    assert loaded.rest.startswith("stable pose")
    np.testing.assert_allclose(sorted(loaded.mesh.extents), [0.05, 0.1, 0.2], atol=1e-6)
    assert loaded.mesh.extents[2] == pytest.approx(0.05, abs=1e-6)  # lying on its big face
    authored = load_user_mesh(path, MeshImport(rest="authored"))
    assert authored.mesh.extents[2] > 0.1


def test_bad_meshes_fail_with_one_line_reasons(tmp_path: Path) -> None:
    empty = tmp_path / "empty.obj"
    empty.write_text("# nothing here\n")
    with pytest.raises(UserMeshError, match="no triangles"):
        load_user_mesh(empty)
    fan = trimesh.Trimesh([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, -0.1, 0], [0, 0, 0.1]],
                          [[0, 1, 2], [0, 1, 3], [0, 1, 4]], process=False)
    nonmanifold = tmp_path / "fan.stl"
    fan.export(str(nonmanifold))
    with pytest.raises(UserMeshError, match="not a closed surface after repair"):
        load_user_mesh(nonmanifold)
    with pytest.raises(UserMeshError, match=r"across after scaling.*units: mm"):
        load_user_mesh(MUG, MeshImport(scale=100.0, max_size=2.0))
    with pytest.raises(UserMeshError, match="no such mesh file"):
        load_user_mesh(tmp_path / "missing.obj")


def test_package_uris_find_python_packages() -> None:
    assert resolve_asset_path(MUG_URI) == MUG
    with pytest.raises(UserMeshError, match="no Drake package or installed Python package"):
        resolve_asset_path("package://no_such_package_here/mug.obj")


# --------------------------------------------------------------------------- scenario errors
@pytest.mark.parametrize("entry, field, message", [
    ("{category: mug, mesh: missing.obj, surface: table}", "objects[0].mesh", "no such file"),
    (f"{{category: mug, mesh: '{MUG_URI}', scale: 100, surface: floor}}", "objects[0].mesh",
     "across after scaling"),
    (f"{{category: mug, mesh: '{MUG_URI}', units: inch, surface: table}}", "objects[0].units",
     "units must be one of"),
    (f"{{category: mug, mesh: '{MUG_URI}', mass: 0.3, density: 900, surface: table}}",
     "objects[0].density", "not both"),
    (f"{{mesh: '{MUG_URI}', surface: table}}", "objects[0].category", "name the object's category"),
])
def test_bad_user_entries_name_the_field_and_file(entry: str, field: str, message: str) -> None:
    scenario = load_scenario(None, scenario_text=_scenario_text(entry))
    with pytest.raises(ScenarioError) as caught:
        resolve_layout(scenario, "s.yaml")
    text = str(caught.value)
    assert f"s.yaml: {field}:" in text and message in text and "\n" not in text


def test_empty_and_non_manifold_files_name_the_field_and_file(tmp_path: Path) -> None:
    empty = tmp_path / "empty.ply"
    empty.write_text("ply\nformat ascii 1.0\nelement vertex 0\nelement face 0\nend_header\n")
    fan = tmp_path / "fan.stl"
    trimesh.Trimesh([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, -0.1, 0], [0, 0, 0.1]],
                    [[0, 1, 2], [0, 1, 3], [0, 1, 4]], process=False).export(str(fan))
    for file, message in ((empty, "cannot read the mesh|the mesh file holds no triangles"),
                          (fan, "not a closed surface after repair")):
        entry = f"{{category: mug, mesh: '{file}', surface: table}}"
        scenario = load_scenario(None, scenario_text=_scenario_text(entry))
        with pytest.raises(ScenarioError, match=rf"s.yaml: objects\[0\].mesh: {file}: ({message})"):
            resolve_layout(scenario, "s.yaml")


def test_cli_exits_2_for_an_unreadable_mesh(tmp_path: Path) -> None:
    garbage = tmp_path / "garbage.glb"
    garbage.write_bytes(b"\x00\x01 not a gltf at all" * 10)
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        "room: {furniture: [{name: table, kind: table}]}\n"
        "objects: [{category: mug, mesh: garbage.glb, surface: table}]\n")
    result = CliRunner().invoke(app, ["run", str(scenario), "--out", str(tmp_path / "run")])
    assert result.exit_code == 2
    output = " ".join(result.output.split())
    assert f"{scenario}: objects[0].mesh: {garbage}: cannot read the mesh" in output


def test_unknown_category_warns_with_the_tasks_it_will_not_serve() -> None:
    entry = f"{{category: cups, mesh: '{MUG_URI}', mass: 0.3, surface: table}}"
    layout = resolve_layout(load_scenario(None, scenario_text=_scenario_text(entry)), "s.yaml")
    (warning,) = layout.warnings
    assert warning.startswith("s.yaml: objects[0].category: category 'cups' is not in the knowledge")
    assert "'cup' serves: drink" in warning


# --------------------------------------------------------------------------- in the station
@pytest.fixture(scope="module")
def mug_station(object_cache: Path):
    frames: list = []
    scenario = load_scenario(None, scenario_text=_scenario_text(f"{MUG_ENTRY}, {BOX_ENTRY}"))
    layout = resolve_layout(scenario, "test")
    station = build_station(scenario, layout, frame_sink=frames.append)
    return scenario, layout, station, frames


def test_decomposition_is_cached_by_file_hash(mug_station, object_cache: Path) -> None:
    _, layout, _, _ = mug_station
    spec = placed_spec(next(o for o in layout.objects if o.name == "user_mug"))
    again = decompose(spec, DecompositionConfig())
    assert again.cached and again.method == "coacd" and len(again.hull_files) >= 3
    assert str(again.folder).startswith(str(object_cache))
    hulls = [trimesh.load(str(again.folder / h), force="mesh") for h in again.hull_files]
    assert all(h.is_convex for h in hulls)
    # The pieces cover the mug: its volume lies within their union's bounds.
    lo = np.min([h.bounds[0] for h in hulls], axis=0)
    hi = np.max([h.bounds[1] for h in hulls], axis=0)
    np.testing.assert_allclose(lo, spec.bounds[0], atol=0.004)
    np.testing.assert_allclose(hi, spec.bounds[1], atol=0.004)


def test_mug_renders_with_its_label_and_settles_on_the_table(mug_station) -> None:
    scenario, layout, station, frames = mug_station
    simulator = Simulator(station.diagram)
    plant = station.plant
    context = plant.GetMyMutableContextFromRoot(simulator.get_context())
    body = station.object_body("user_mug")
    X0 = plant.EvalBodyPoseInWorld(context, body)
    # Drop it from 2 cm above its resting pose.
    plant.SetFreeBodyPose(context, body, RigidTransform(X0.rotation(), X0.translation() + [0, 0, 0.02]))
    simulator.AdvanceTo(scenario.simulation_duration)
    X1 = plant.EvalBodyPoseInWorld(context, body)
    shift = X1.translation() - X0.translation()
    assert np.linalg.norm(shift[:2]) < 0.005, shift
    assert abs(shift[2]) < 0.003, shift  # back on the table top
    tilt = math.degrees(math.acos(np.clip(X1.rotation().matrix()[2, 2], -1, 1)))
    assert tilt < 2.0
    assert np.linalg.norm(plant.EvalBodySpatialVelocityInWorld(context, body).translational()) < 0.01

    label = int(body.index())
    info = station.labels[label]
    assert (info.kind, info.name, info.category) == ("object", "user_mug", "mug")
    pixels = int((frames[0].label == label).sum())
    assert pixels > 300, pixels
    red = frames[0].color[..., :3][frames[0].label == label].mean(axis=0)
    assert red[0] > 1.5 * red[1]  # the colour the scenario gave


def _table_boxes(layout) -> list[ObstacleBox]:
    piece = layout.piece("table")
    c, s = math.cos(piece.yaw), math.sin(piece.yaw)
    return [ObstacleBox((piece.xy[0] + c * b.center[0] - s * b.center[1],
                         piece.xy[1] + s * b.center[0] + c * b.center[1], b.center[2]),
                        b.size, piece.yaw, b.name) for b in piece.boxes]


def test_planner_grasps_the_mug_from_its_perceived_cloud(mug_station) -> None:
    scenario, layout, station, _ = mug_station
    context = station.diagram.CreateDefaultContext()  # the mug where the layout put it
    sensor = station.diagram.GetSubsystemByName("camera_head")
    sensor_context = sensor.GetMyContextFromRoot(context)
    depth = np.array(sensor.depth_image_32F_output_port().Eval(sensor_context).data)[..., 0]
    labels = np.array(sensor.label_image_output_port().Eval(sensor_context).data)[..., 0]
    X_WC = station.camera_pose("head", station.plant.GetMyContextFromRoot(context)).GetAsMatrix4()
    intrinsics = camera_intrinsics(station.camera_configs["head"])
    label = int(station.object_body("user_mug").index())
    robot = [k for k, v in station.labels.items() if v.kind == "robot"]
    mug = depth_to_cloud(np.where(labels == label, depth, np.inf), intrinsics, stride=2)
    scene = depth_to_cloud(np.where((labels == label) | np.isin(labels, robot),
                                    np.inf, depth), intrinsics, stride=4)
    mug_points = mug.transformed(X_WC).points
    scene_points = scene.transformed(X_WC).points
    assert len(mug_points) > 150
    viewpoint = X_WC[:3, 3]
    plan = plan_grasps(mug_points, scene_points, viewpoint=viewpoint,
                       furniture=_table_boxes(layout), support_z=TABLE_TOP,
                       rng=np.random.default_rng(0))
    assert isinstance(plan, GraspPlan), plan
    grasp = plan.grasps[0]
    assert 0.0 < grasp.width < grasp.opening <= 0.11
    # The contacts lie on the true mug (its mesh at its placed pose).
    placed = next(o for o in layout.objects if o.name == "user_mug")
    true = placed_spec(placed).parts[0].mesh.copy()
    X = np.eye(4)
    X[:2, :2] = [[math.cos(placed.yaw), -math.sin(placed.yaw)],
                 [math.sin(placed.yaw), math.cos(placed.yaw)]]
    X[:3, 3] = [placed.xyz[0], placed.xyz[1], placed.xyz[2] + 1e-3]
    true.apply_transform(X)
    surface, _ = trimesh.sample.sample_surface(true, 40000, seed=1)
    distance, _ = cKDTree(surface).query(grasp.contacts)
    assert np.all(distance < 0.006), distance


def _free_table_urdf(tmp_path: Path) -> Path:
    """pybullet_data's square table without its weld to the world (the scenario places
    furniture), its top drawn with the package's cube mesh, which has normals."""
    text = (DATA / "table_square" / "table_square.urdf").read_text()
    text = text.replace('<link name="world"/>', "")
    start = text.index('<joint name="fixed"')
    text = text[:start] + text[text.index("</joint>", start) + len("</joint>"):]
    text = text.replace('filename="table.obj"', f'filename="{DATA / "cube.obj"}"')
    path = tmp_path / "table_free.urdf"
    path.write_text(text)
    return path


def test_model_files_and_mesh_furniture_carry_objects(tmp_path: Path) -> None:
    table = _free_table_urdf(tmp_path)
    furniture = (f"{{name: urdf_table, model_file: '{table}', xy: [1.2, 0.0], "
                 "surface_height: 0.64}, {name: cube_stand, mesh: 'package://pybullet_data/cube.obj', "
                 "scale: 0.4, collision: hull, xy: [0.0, 1.2], surface_height: 0.4}")
    objects = ("{name: urdf_mug, category: mug, model_file: 'package://pybullet_data/objects/mug.urdf', "
               "surface: urdf_table, xy: [0.0, 0.1]}, "
               "{name: b, category: box, variant: 3, surface: cube_stand, xy: [0.0, 0.0]}")
    text = _scenario_text(objects).replace(
        "furniture: [{name: table, kind: table, xy: [0.9, 0.0], yaw_deg: 90}]",
        f"furniture: [{furniture}]")
    scenario = load_scenario(None, scenario_text=text)
    layout = resolve_layout(scenario, "s.yaml")
    stand = layout.piece("cube_stand")
    assert stand.surfaces[0].center[2] == pytest.approx(0.4)
    assert stand.surfaces[0].half_size == pytest.approx((0.2, 0.2))
    frames: list = []
    station = build_station(scenario, layout, frame_sink=frames.append)
    simulator = Simulator(station.diagram)
    context = station.plant.GetMyContextFromRoot(simulator.get_context())
    start = {n: station.plant.EvalBodyPoseInWorld(context, station.object_body(n)).translation()
             for n in ("urdf_mug", "b")}
    simulator.AdvanceTo(1.0)
    for name, surface in (("urdf_mug", 0.64), ("b", 0.4)):
        X = station.plant.EvalBodyPoseInWorld(context, station.object_body(name))
        assert np.linalg.norm(X.translation() - start[name]) < 0.004, name
    mug = next(o for o in layout.objects if o.name == "urdf_mug")
    X = station.plant.EvalBodyPoseInWorld(context, station.object_body("urdf_mug"))
    bottom = X.translation()[2] - placed_spec(mug).body_offset[2]
    assert bottom == pytest.approx(0.64, abs=0.004)  # the mug's bottom on the table top
    label = int(station.object_body("urdf_mug").index())
    assert station.labels[label].category == "mug" and (frames[0].label == label).sum() > 100


def test_model_files_that_weld_themselves_or_lack_normals_are_refused(tmp_path: Path) -> None:
    welded = f"{{name: t, model_file: '{DATA / 'table_square' / 'table_square.urdf'}', surface_height: 0.6}}"
    text = _scenario_text("", welded)
    with pytest.raises(ScenarioError, match=r"room.furniture\[1\].model_file: .*fixes itself to the world"):
        resolve_layout(load_scenario(None, scenario_text=text), "s.yaml")
    urdf = _free_table_urdf(tmp_path).read_text().replace(
        str(DATA / "cube.obj"), str(DATA / "table_square" / "table.obj"))
    (tmp_path / "no_normals.urdf").write_text(urdf)
    text = _scenario_text("", f"{{name: t, model_file: '{tmp_path / 'no_normals.urdf'}'}}")
    with pytest.raises(ScenarioError, match="faces without vertex normals"):
        resolve_layout(load_scenario(None, scenario_text=text), "s.yaml")


# --------------------------------------------------------------------------- datasets
DATASET = """seed: 0
num_images: 6
group_size: 6
split_ratios: {train: 1.0}
width: 160
height: 120
lighting_variants: 1
categories: [mug, cup, bottle, box]
max_instances: 2
min_visible_pixels: 10
user_objects:
  - {category: CATEGORY, mesh: 'package://pybullet_data/objects/mug.obj', color: [0.85, 0.2, 0.2, 1.0]}
user_object_share: 1.0
"""


def test_a_dataset_mixes_the_user_mug_with_library_objects(tmp_path: Path) -> None:
    import json

    from perception.knowledge import load_knowledge_base
    from systems.dataset_generation import generate_dataset, load_dataset_config

    path = tmp_path / "dataset.yaml"
    path.write_text(DATASET.replace("CATEGORY", "mug"))
    generate_dataset(tmp_path / "out", load_dataset_config(path), load_knowledge_base())
    records = [json.loads(line) for f in (tmp_path / "out" / "records").glob("*.jsonl")
               for line in f.read_text().splitlines()]
    annotations = [a for r in records for a in r["annotations"]]
    mugs = [a for a in annotations if a["category"] == "mug"]
    others = [a for a in annotations if a["category"] != "mug"]
    assert mugs and all(a["variant"] == -1 for a in mugs)  # every pool mug is the user's
    assert others and all(a["variant"] >= 0 for a in others)  # the library's
    assert max(a["area"] for a in mugs) > 50


def test_dataset_user_objects_need_library_categories(tmp_path: Path) -> None:
    from systems.dataset_generation import load_dataset_config

    path = tmp_path / "dataset.yaml"
    path.write_text(DATASET.replace("CATEGORY", "teacup"))
    with pytest.raises(ScenarioError, match=r"user_objects\[0\]\.category: unknown category 'teacup'"):
        load_dataset_config(path)
