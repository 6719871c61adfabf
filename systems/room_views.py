"""`afx dataset room-views`: SimAff-format images seen by the robot's own head camera.

SimAff's images are close-ups of one furniture top; the executor's frames are not. They come
from the head camera 1-3 m from the furniture, show the room, its other pieces and the
robot's own arm, and the objects in them are small. A model trained on SimAff alone calls
the arm an object and misses small objects (docs/affordx.md, "Room views"). This module
renders the missing domain through the very station the runs use: the scenario's room and
furniture, new objects drawn onto its surfaces, and the robot set down at random viewing
poses (base position and heading, head tilt, an arm near its stow posture) before the head
camera is rendered, with exact instance masks from the label image.

Every scene is one scene group of the record store (a layout drawn from
``first_layout_seed + scene``), so generation resumes group by group and splits never share
a layout. Train and val scenes draw only seen, non-held-out categories and variants; test
scenes draw every category and variant. The layout seeds must stay clear of the seeds the
evaluation sweeps use (build_workspace 0-19, grasp trials 1-5), which the default config does.
"""

# No `from __future__ import annotations`: Drake's YAML loader reads field types at run time.

import dataclasses as dc
import hashlib
import math
import typing
from pathlib import Path

import numpy as np
from PIL import Image

from perception.datasets.simaff import (
    FORMAT_VERSION,
    ImageRecord,
    ObjectAnnotation,
    RecordStore,
    assemble_coco,
    bbox_xywh,
    mask_to_rle,
    write_record,
)
from perception.objects import CATEGORIES, GENERATOR_VERSION, category_info
from systems.dataset_generation import catalogue, load_config_file, write_dataset_json
from systems.errors import ScenarioError
from systems.furniture import FurniturePiece
from systems.layout import resolve_layout
from systems.robot import ARM_JOINTS, BASE_JOINTS, HEAD_HEIGHT, HEAD_TILT_RANGE
from systems.scenario import STOW_ARM_POSTURE, ObjectSample, Scenario, load_scenario
from systems.station import build_station

ROOM_VIEWS_VERSION = 1
REPO = Path(__file__).resolve().parent.parent
BASE_CLEARANCE = 0.4  # m from the base's centre to any furniture box or wall
POSE_TRIES = 200  # base poses drawn per view before the view gives up on its surface
SCENE_TRIES = 8  # category draws per scene before a scene gives up


@dc.dataclass
class RoomViewConfig:
    """Which rooms, how many scenes and views, and how the robot stands to look."""

    seed: int = 0
    # Scenario files whose room, furniture, robot and head camera the views use, in turn
    # (relative paths are from the repository's root).
    rooms: typing.List[str] = dc.field(default_factory=lambda: [
        "scenarios/build_workspace.yaml", "scenarios/grasp_trial_room.yaml"])
    scenes: int = 80
    views_per_scene: int = 25
    # Scene k's split: k mod 10 in val_scenes -> val, in test_scenes -> test, else train.
    val_scenes: typing.List[int] = dc.field(default_factory=lambda: [8])
    test_scenes: typing.List[int] = dc.field(default_factory=lambda: [9])
    # Scene k's layout is drawn with random_seed first_layout_seed + k.
    first_layout_seed: int = 1000
    objects: typing.List[int] = dc.field(default_factory=lambda: [6, 12])  # per scene, min and max
    view_distance: typing.List[float] = dc.field(default_factory=lambda: [0.8, 3.0])  # m to the surface centre
    heading_jitter_deg: float = 20.0  # base heading off the line to the surface centre
    tilt_jitter_deg: float = 6.0  # head tilt off the one that centres the surface
    arm_jitter: float = 0.1  # rad, uniform noise on every arm joint around the stow posture
    min_visible_pixels: int = 40
    knowledge_base: str = ""  # empty: the shipped assets/knowledge/tasks.yaml


def load_room_view_config(path: Path, overrides: str = "{}") -> RoomViewConfig:
    """Load a room-view config file; errors name the file and the field."""
    config = load_config_file(RoomViewConfig, path, overrides, "room-view config")
    _validate(config, str(path))
    return config


def _validate(config: RoomViewConfig, source: str) -> None:
    def require(ok: bool, field: str, reason: str) -> None:
        if not ok:
            raise ScenarioError(source, field, reason)

    require(bool(config.rooms), "rooms", "name at least one scenario file")
    for i, room in enumerate(config.rooms):
        require(room_path(room).is_file(), f"rooms[{i}]", f"no such scenario file {room!r}")
    require(config.scenes > 0, "scenes", "must be > 0")
    require(config.views_per_scene > 0, "views_per_scene", "must be > 0")
    require(len(config.objects) == 2 and 1 <= config.objects[0] <= config.objects[1],
            "objects", "must be [min, max] with 1 <= min <= max")
    near, far = (config.view_distance + [0.0, 0.0])[:2]
    require(len(config.view_distance) == 2 and 0.3 <= near <= far, "view_distance",
            "must be [near, far] metres with 0.3 <= near <= far")
    require(config.min_visible_pixels >= 1, "min_visible_pixels", "must be >= 1")
    for field in ("val_scenes", "test_scenes"):
        require(all(0 <= k <= 9 for k in getattr(config, field)), field, "takes digits 0-9")


def room_path(room: str) -> Path:
    path = Path(room).expanduser()
    return path if path.is_absolute() else REPO / path


def scene_split(config: RoomViewConfig, scene: int) -> str:
    if scene % 10 in config.test_scenes:
        return "test"
    if scene % 10 in config.val_scenes:
        return "val"
    return "train"


def _scene_seed(seed: int, scene: int) -> int:
    return int.from_bytes(hashlib.sha256(f"room-views:{seed}:{scene}".encode()).digest()[:4], "little")


def _rectangle_distance(xy: np.ndarray, piece: FurniturePiece) -> float:
    """Distance in the floor plane from a point to a piece's footprint rectangle."""
    c, s = math.cos(piece.yaw), math.sin(piece.yaw)
    d = xy - np.asarray(piece.xy)
    local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
    outside = np.maximum(np.abs(local) - np.asarray(piece.size[:2]) / 2, 0.0)
    return float(np.linalg.norm(outside))


def scene_scenario(base: Scenario, categories: list[str], layout_seed: int,
                   include_held_out: bool) -> Scenario:
    """The base room with ``categories`` drawn onto any of its furniture surfaces."""
    surfaces = [f.name for f in base.room.furniture]
    samples = [ObjectSample(count=1, categories=[c], surfaces=surfaces,
                            include_held_out=include_held_out) for c in categories]
    cameras = {name: camera for name, camera in base.cameras.items() if name == "head"}
    return dc.replace(base, random_seed=layout_seed, objects=[], sample_objects=samples,
                      cameras=cameras)


def viewing_pose(rng: np.random.Generator, config: RoomViewConfig, surface, pieces,
                 room_size) -> tuple[float, float, float, float] | None:
    """(x, y, heading, head tilt) of a base that looks at ``surface`` from a free spot."""
    centre = np.asarray(surface.center)
    half_room = np.asarray(room_size) / 2 - BASE_CLEARANCE
    for _ in range(POSE_TRIES):
        distance = rng.uniform(*config.view_distance)
        bearing = rng.uniform(-math.pi, math.pi)
        xy = centre[:2] + distance * np.array([math.cos(bearing), math.sin(bearing)])
        if np.any(np.abs(xy) > half_room):
            continue
        if any(_rectangle_distance(xy, p) < BASE_CLEARANCE for p in pieces):
            continue
        to_centre = centre[:2] - xy
        heading = math.atan2(to_centre[1], to_centre[0]) + math.radians(
            rng.uniform(-config.heading_jitter_deg, config.heading_jitter_deg))
        tilt = math.atan2(HEAD_HEIGHT - centre[2], float(np.linalg.norm(to_centre)))
        tilt += math.radians(rng.uniform(-config.tilt_jitter_deg, config.tilt_jitter_deg))
        return float(xy[0]), float(xy[1]), heading, float(np.clip(tilt, *HEAD_TILT_RANGE))
    return None


class RoomViewRenderer:
    """One scene's station, posed and rendered view by view."""

    def __init__(self, scenario: Scenario, source: str):
        self.layout = resolve_layout(scenario, source)
        self.station = build_station(scenario, self.layout, source=source)
        self.context = self.station.diagram.CreateDefaultContext()
        self.plant = self.station.plant
        self.plant_context = self.plant.GetMyMutableContextFromRoot(self.context)
        self.room_size = scenario.room.size
        robot = self.station.robot
        if robot.base is None:
            raise ScenarioError(source, "robot.model", "room views need the mobile robot")
        self._joints = {name: self.plant.GetJointByName(name, robot.base) for name in BASE_JOINTS}
        self._joints.update({name: self.plant.GetJointByName(name, robot.arm) for name in ARM_JOINTS})

    def render(self, base_pose: tuple[float, float, float, float], arm: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray]:
        """(rgb, label) of the head camera with the robot at ``base_pose`` and ``arm``."""
        q = self.plant.GetPositions(self.plant_context)
        for name, value in [*zip(BASE_JOINTS, base_pose), *zip(ARM_JOINTS, arm)]:
            q[self._joints[name].position_start()] = float(value)
        self.plant.SetPositions(self.plant_context, q)
        diagram = self.station.diagram
        rgb = np.array(diagram.GetOutputPort("head.rgb_image").Eval(self.context).data)[..., :3]
        label = np.array(diagram.GetOutputPort("head.label_image").Eval(self.context).data)[..., 0]
        return np.ascontiguousarray(rgb), label


def _scene_categories(rng: np.random.Generator, config: RoomViewConfig,
                      categories: list[str]) -> list[str]:
    count = int(rng.integers(config.objects[0], config.objects[1] + 1))
    return [str(c) for c in rng.choice(categories, size=min(count, len(categories)), replace=False)]


def _view_task(rng: np.random.Generator, visible: list[str], tasks) -> str:
    """A seen task that some visible object serves (else any seen task): the executor's
    frames are asked about what the room holds."""
    serving = [t for t in tasks if any(t.rank(c) for c in visible)]
    pool = serving if serving and rng.random() < 0.8 else tasks
    return pool[int(rng.integers(len(pool)))].name


def generate_scene(root: Path, config: RoomViewConfig, scene: int, knowledge_base,
                   progress=None) -> int:
    """Render one scene (one scene group) into the record store; returns its image count."""
    split = scene_split(config, scene)
    rng = np.random.default_rng(_scene_seed(config.seed, scene))
    source = config.rooms[scene % len(config.rooms)]
    base = load_scenario(room_path(source))
    held_out = set(knowledge_base.held_out_categories)
    allowed = [c for c in CATEGORIES if split == "test" or c not in held_out]
    tasks = knowledge_base.tasks() if split == "test" else knowledge_base.tasks(split="seen")
    renderer = None
    for _ in range(SCENE_TRIES):
        chosen = _scene_categories(rng, config, allowed)
        try:
            renderer = RoomViewRenderer(scene_scenario(base, chosen, config.first_layout_seed + scene,
                                                       split == "test"), source)
            break
        except ScenarioError:  # an object that fits nowhere, or full surfaces: draw again
            continue
    if renderer is None:
        raise RuntimeError(f"room-view scene {scene}: no layout of {source} in {SCENE_TRIES} draws")
    labels = renderer.station.labels
    tops = [s for p in renderer.layout.furniture for s in p.surfaces
            if any(o.surface == p.name for o in renderer.layout.objects)] or \
        [s for p in renderer.layout.furniture for s in p.surfaces]
    store = RecordStore(root)
    image_dir = root / "images" / split
    image_dir.mkdir(parents=True, exist_ok=True)
    by_name = {t.name: t for t in knowledge_base.tasks()}
    written = 0
    with store.open_group(scene) as handle:
        for k in range(config.views_per_scene):
            image_id = scene * config.views_per_scene + k
            surface = tops[int(rng.integers(len(tops)))]
            pose = viewing_pose(rng, config, surface, renderer.layout.furniture, renderer.room_size)
            if pose is None:
                continue
            arm = np.asarray(STOW_ARM_POSTURE) + rng.uniform(-config.arm_jitter, config.arm_jitter,
                                                             len(STOW_ARM_POSTURE))
            rgb, label = renderer.render(pose, arm)
            found = []
            for label_id, pixels in zip(*np.unique(label, return_counts=True)):
                info = labels.get(int(label_id))
                if info is not None and info.kind == "object" and pixels >= config.min_visible_pixels:
                    found.append((info, label == label_id, int(label_id)))
            task = by_name[_view_task(rng, [info.category for info, _, _ in found], tasks)]
            annotations = []
            for info, mask, label_id in found:
                rank = task.rank(info.category) or 0
                held = info.variant in _held_out_variants(info.category)
                annotations.append(ObjectAnnotation(
                    info.category, rank, bbox_xywh(mask), int(mask.sum()), mask_to_rle(mask),
                    info.variant, held, "target" if rank else "distractor", label_id))
            height, width = label.shape
            record = ImageRecord(
                image_id=image_id, file_name=f"{split}/{image_id:07d}.png", split=split,
                group=scene, task=task.name, composition=_composition(annotations),
                planned_composition="room_view", width=width, height=height,
                surface=surface.furniture, lighting=0, annotations=annotations)
            Image.fromarray(rgb).save(image_dir / f"{image_id:07d}.png", compress_level=1)
            write_record(handle, record)
            written += 1
            if progress is not None:
                progress(1)
    store.finish_group(scene, written)
    return written


def _held_out_variants(category: str) -> set[int]:
    return set(category_info(category).held_out_variants)


def _composition(annotations: list[ObjectAnnotation]) -> str:
    """SimAff's composition type of what the view happens to show."""
    serving = [a for a in annotations if a.task_rank]
    kinds = {a.category for a in serving}
    if not serving:
        return "none"
    if len(kinds) > 1:
        return "MCMO"
    return "SCMO" if len(serving) > 1 else "SCSO"


def write_room_view_metadata(root: Path, config: RoomViewConfig, knowledge_base) -> None:
    meta = {
        "format_version": FORMAT_VERSION,
        "generator_version": GENERATOR_VERSION,
        "room_views_version": ROOM_VIEWS_VERSION,
        "seed": config.seed,
        "config": dc.asdict(config),
        **catalogue(knowledge_base),
        "groups": [scene_split(config, k) for k in range(config.scenes)],
    }
    write_dataset_json(root, meta, ("format_version", "generator_version", "room_views_version",
                                    "seed", "config"), RoomViewConfig())


def generate_room_views(root: Path, config: RoomViewConfig, knowledge_base, *, progress=None
                        ) -> list[Path]:
    """Generate (or resume) a room-view dataset in ``root``; returns its COCO files."""
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    write_room_view_metadata(root, config, knowledge_base)
    done = RecordStore(root).completed_groups()
    for scene in range(config.scenes):
        if scene in done:
            if progress is not None:
                progress(config.views_per_scene)
            continue
        written = generate_scene(root, config, scene, knowledge_base, progress)
        if progress is not None and written < config.views_per_scene:
            progress(config.views_per_scene - written)
    return assemble_coco(root)
