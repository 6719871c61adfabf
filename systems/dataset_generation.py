"""`afx dataset generate`: SimAff images and annotations, deterministic and resumable.

Images come in scene groups of ``group_size``; each group has its own object pool and
belongs to one split. Everything in a group is a function of (seed, group), so a killed
run redoes only the unfinished group and produces the same files it would have produced.

Splits follow the paper's analyses: train and val use seen tasks, non-held-out categories
and non-held-out shape variants only; test uses every task (seen and unseen), every
category and every variant, so it measures both task- and category-scale generalisation.
"""

# No `from __future__ import annotations`: Drake's YAML loader reads field types at run time.

import dataclasses as dc
import hashlib
import json
import typing
from pathlib import Path

import numpy as np
from PIL import Image
from pydrake.common.yaml import yaml_load_typed

from perception.datasets.composition import (
    COMPOSITIONS,
    CompositionConfig,
    TaskTargets,
    draw_composition,
    plan_scene,
    realised_composition,
)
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
from perception.objects import CATEGORIES, GENERATOR_VERSION
from systems.dataset_render import DatasetRenderConfig, DatasetSceneRenderer, ObjectRequest
from systems.errors import ScenarioError
from systems.scenario import ObjectPlacement, UserAssetFields
from systems.schema_check import SchemaMismatch, check, load_raw
from systems.user_assets import object_from_placement

SPLITS = ("train", "val", "test")
PLANS_PER_IMAGE = 10  # fresh plans of the same composition type before giving up


@dc.dataclass
class DatasetUserObject(UserAssetFields):
    """A user's mesh (docs/user_assets.md) drawn into the object pools of its category,
    which must be a library category (the knowledge base ranks it and COCO numbers it)."""

    category: str = ""
    # RGBA in [0, 1]; empty means the file's own colour.
    color: typing.List[float] = dc.field(default_factory=list)
    rest: str = "auto"


@dc.dataclass
class DatasetConfig:
    """A SimAff dataset: how many images, how they are split, composed and rendered."""

    seed: int = 0
    num_images: int = 20000
    group_size: int = 1000
    split_ratios: typing.Dict[str, float] = dc.field(
        default_factory=lambda: {"train": 0.8, "val": 0.1, "test": 0.1})
    width: int = 320
    height: int = 240
    fov_y_deg: float = 55.0
    lighting_variants: int = 3
    composition_ratios: typing.Dict[str, float] = dc.field(default_factory=lambda: dict(COMPOSITIONS))
    max_instances: int = 3
    distractors: typing.List[int] = dc.field(default_factory=lambda: [1, 4])
    min_visible_pixels: int = 30
    # Renders of one plan (new placement and camera) before drawing a new task and objects
    # of the same composition type, when a planned target ends up hidden.
    max_attempts: int = 8
    # Distractors must be visible too (not only targets): three-candidate scenes need all
    # three objects in view.
    require_visible_distractors: bool = False
    # Also write each image's label ids as 16-bit PNG under labels/ (for checking masks).
    save_label_images: bool = False
    # Knowledge base file; empty means the shipped assets/knowledge/tasks.yaml.
    knowledge_base: str = ""
    # Restrict the dataset to these library categories (e.g. a kitchen-only set); empty
    # means every category. Tasks none of them serve are left out.
    categories: typing.List[str] = dc.field(default_factory=list)
    # User meshes mixed with the library: each pool instance of a category that has some
    # is one of them with probability user_object_share (else a library variant).
    user_objects: typing.List[DatasetUserObject] = dc.field(default_factory=list)
    user_object_share: float = 0.5


def load_config_file(schema, path: Path, overrides: str, what: str):
    """A ``schema`` dataclass from a YAML file with ``--set`` overrides merged over it;
    errors (ScenarioError) name the file, or --set, and the field."""
    source = str(path)
    if not Path(path).is_file():
        raise ScenarioError(source, "", f"no such {what} file")
    text = Path(path).read_text(encoding="utf-8")
    for label, data in ((source, text), ("--set", overrides)):
        try:
            check(schema, load_raw(data) or {})
        except SchemaMismatch as mismatch:
            raise ScenarioError(label, mismatch.path, mismatch.reason) from None
    config = yaml_load_typed(schema=schema, data=text, defaults=schema())
    if overrides.strip() not in ("", "{}"):
        config = yaml_load_typed(schema=schema, data=overrides, defaults=config)
    return config


def load_dataset_config(path: Path, overrides: str = "{}") -> DatasetConfig:
    """Load a dataset config file; errors name the file and the field."""
    source = str(path)
    config = load_config_file(DatasetConfig, path, overrides, "dataset config")
    for entry in config.user_objects:  # relative to the config file, like a scenario's
        if entry.mesh and "://" not in entry.mesh:
            entry.mesh = str((Path(path).parent / Path(entry.mesh).expanduser()).resolve())
    _validate(config, source)
    user_object_specs(config, source)  # bad files fail now, not in the middle of a group
    return config


def user_object_specs(config: DatasetConfig, source: str = "<dataset>") -> dict:
    """Category -> the specs of its user objects; ScenarioError naming the field and file."""
    specs: dict = {}
    for i, entry in enumerate(config.user_objects):
        path = f"user_objects[{i}]"
        if entry.model_file:
            raise ScenarioError(source, f"{path}.model_file",
                                "datasets take mesh files only (the renderer draws visuals)")
        if entry.category not in CATEGORIES:
            raise ScenarioError(source, f"{path}.category",
                                f"unknown category {entry.category!r} (datasets take library "
                                f"categories: {', '.join(CATEGORIES)})")
        placement = ObjectPlacement(
            mesh=entry.mesh, scale=entry.scale, units=entry.units, up_axis=entry.up_axis,
            collision=entry.collision, category=entry.category, color=list(entry.color),
            rest=entry.rest)
        specs.setdefault(entry.category, []).append(object_from_placement(placement, source, path))
    return specs


def _validate(config: DatasetConfig, source: str) -> None:
    def require(ok: bool, field: str, reason: str) -> None:
        if not ok:
            raise ScenarioError(source, field, reason)

    require(config.num_images > 0, "num_images", "must be > 0")
    require(config.group_size > 0, "group_size", "must be > 0")
    require(set(config.split_ratios) <= set(SPLITS) and sum(config.split_ratios.values()) > 0
            and all(v >= 0 for v in config.split_ratios.values()), "split_ratios",
            f"must map some of {list(SPLITS)} to non-negative weights")
    require(config.width >= 32 and config.height >= 32, "width", "images must be at least 32x32")
    require(len(config.distractors) == 2, "distractors", "must be [min, max]")
    require(0.0 <= config.user_object_share <= 1.0, "user_object_share", "must be in [0, 1]")
    for i, category in enumerate(config.categories):
        require(category in CATEGORIES, f"categories[{i}]",
                f"unknown category {category!r} (known: {', '.join(CATEGORIES)})")
    try:
        _composition(config).validate("composition")
    except ValueError as error:
        raise ScenarioError(source, "composition_ratios", str(error)) from None


def _composition(config: DatasetConfig) -> CompositionConfig:
    return CompositionConfig(ratios=dict(config.composition_ratios),
                             max_instances=config.max_instances,
                             distractors=(config.distractors[0], config.distractors[1]))


def group_splits(config: DatasetConfig) -> list[str]:
    """The split of every scene group: a seeded shuffle cut by the split ratios."""
    groups = -(-config.num_images // config.group_size)
    names = [s for s in SPLITS if config.split_ratios.get(s, 0) > 0]
    weights = np.array([config.split_ratios[s] for s in names], dtype=float)
    counts = np.floor(weights / weights.sum() * groups).astype(int)
    if groups >= len(names):
        counts = np.maximum(counts, 1)
    while counts.sum() > groups:
        counts[int(np.argmax(counts))] -= 1
    while counts.sum() < groups:
        counts[int(np.argmax(weights / weights.sum() * groups - counts))] += 1
    labels = [name for name, n in zip(names, counts) for _ in range(n)]
    order = np.random.default_rng([config.seed, 7]).permutation(groups)
    return [labels[int(i)] for i in np.argsort(order)]


@dc.dataclass
class SplitContent:
    """Tasks and categories a split's images draw from."""

    tasks: typing.List[TaskTargets]
    categories: typing.List[str]
    held_out_variants: bool


def _targets(task, keep) -> TaskTargets:
    pairs = [(c, r) for c, r in zip(task.categories, task.ranks) if keep(c)]
    return TaskTargets(task.name, tuple(c for c, _ in pairs), tuple(r for _, r in pairs))


def split_contents(knowledge_base, categories: list[str] | None = None) -> dict:
    """Per split: which tasks and categories may appear (see the module docstring)."""
    held_out = set(knowledge_base.held_out_categories)
    library = [c for c in CATEGORIES if not categories or c in categories]
    seen = [_targets(t, lambda c: c not in held_out and c in library)
            for t in knowledge_base.tasks(split="seen")]
    seen = [t for t in seen if t.categories]
    train_categories = [c for c in library if c not in held_out]
    test_tasks = [_targets(t, lambda c: c in library) for t in knowledge_base.tasks()]
    content = SplitContent(seen, train_categories, False)
    return {"train": content, "val": content,
            "test": SplitContent([t for t in test_tasks if t.categories], library, True)}


def _group_seed(seed: int, group: int) -> int:
    digest = hashlib.sha256(f"{seed}:{group}".encode()).digest()
    return int.from_bytes(digest[:4], "little")


def catalogue(knowledge_base) -> dict:
    """dataset.json's categories (COCO ids, held-out flags) and tasks."""
    held_out = set(knowledge_base.held_out_categories)
    return {
        "categories": [{"id": i + 1, "name": c, "held_out": c in held_out}
                       for i, c in enumerate(CATEGORIES)],
        "tasks": [{"name": t.name, "categories": list(t.categories), "ranks": list(t.ranks),
                   "split": t.split} for t in knowledge_base.tasks()],
    }


def write_dataset_json(root: Path, meta: dict, identity: tuple[str, ...], defaults) -> None:
    """Write ``meta`` as dataset.json, refusing a directory whose dataset differs in one of
    the ``identity`` keys (config fields added since it was made count as ``defaults``)."""
    path = root / "dataset.json"
    if path.is_file():
        previous = json.loads(path.read_text())
        previous["config"] = {**dc.asdict(defaults), **previous.get("config", {})}
        for key in identity:
            if previous.get(key) != meta[key]:
                raise ScenarioError(str(path), key, "differs from the dataset already in this "
                                    "directory; use a new --out to generate a different dataset")
    path.write_text(json.dumps(meta, indent=1) + "\n")


def write_metadata(root: Path, config: DatasetConfig, knowledge_base, splits: list[str]) -> None:
    meta = {
        "format_version": FORMAT_VERSION,
        "generator_version": GENERATOR_VERSION,
        "seed": config.seed,
        "config": dc.asdict(config),
        **catalogue(knowledge_base),
        "groups": splits,
    }
    write_dataset_json(root, meta, ("format_version", "generator_version", "seed", "config"),
                       DatasetConfig())


def _render_until_visible(renderer: DatasetSceneRenderer, content: SplitContent,
                          rng: np.random.Generator, composition: CompositionConfig,
                          config: DatasetConfig):
    """(plan, scene, visible objects, visible target categories) with every target visible.

    A plan is re-rendered (new placement and camera) up to ``max_attempts`` times while a
    target stays hidden, and replaced by a new plan of the same composition type when its
    objects fit on no surface; None after ``PLANS_PER_IMAGE`` plans.
    """
    kind = draw_composition(rng, composition)
    for _ in range(PLANS_PER_IMAGE):
        plan = plan_scene(content.tasks, content.categories, rng, composition, kind)
        requests = [ObjectRequest(c, "target") for c in plan.targets]
        requests += [ObjectRequest(c, "distractor") for c in plan.distractors]
        misses = 0
        for _ in range(config.max_attempts):
            scene = renderer.render(requests, rng)
            if scene is None:
                misses += 1
                if misses >= 2:
                    break  # fits on no surface twice: a new plan, not more placements
                continue
            visible = [o for o in scene.objects if o.visible_pixels >= config.min_visible_pixels]
            targets = [o.category for o in visible if o.role == "target"]
            every = not config.require_visible_distractors or len(visible) == len(requests)
            if len(targets) == len(plan.targets) and every:
                return plan, scene, visible, targets
    return None


def generate_group(root: Path, config: DatasetConfig, group: int, split: str,
                   content: SplitContent, knowledge_tasks: dict, progress=None,
                   user_specs: dict | None = None) -> int:
    """Render one scene group into the record store; returns the number of images.

    ``user_specs`` (category -> user object specs) defaults to the config's user objects.
    """
    store = RecordStore(root)
    first = group * config.group_size
    count = min(config.group_size, config.num_images - first)
    render = DatasetRenderConfig(
        width=config.width, height=config.height, fov_y_deg=config.fov_y_deg,
        instances_per_category=config.max_instances, pool_refresh=10**9,  # one pool per group
        lighting_variants=config.lighting_variants, min_visible_pixels=config.min_visible_pixels,
        user_objects=user_specs if user_specs is not None else user_object_specs(config),
        user_object_share=config.user_object_share,
    )
    renderer = DatasetSceneRenderer(render, content.categories,
                                    held_out_variants=content.held_out_variants,
                                    seed=_group_seed(config.seed, group))
    image_dir = root / "images" / split
    image_dir.mkdir(parents=True, exist_ok=True)
    composition = _composition(config)
    with store.open_group(group) as handle:
        for k in range(count):
            image_id = first + k
            rng = np.random.default_rng([config.seed, group, k])
            found = _render_until_visible(renderer, content, rng, composition, config)
            record = None
            if found is not None:
                plan, scene, visible, targets = found
                task = knowledge_tasks[plan.task]
                record = ImageRecord(
                    image_id=image_id, file_name=f"{split}/{image_id:07d}.png", split=split,
                    group=group, task=plan.task,
                    composition=realised_composition(plan, targets),
                    planned_composition=plan.composition, width=config.width,
                    height=config.height, surface=scene.surface, lighting=scene.lighting,
                    annotations=[
                        ObjectAnnotation(o.category, task.rank(o.category), bbox_xywh(o.mask),
                                         int(o.mask.sum()), mask_to_rle(o.mask), o.variant,
                                         o.held_out, o.role, o.label_id)
                        for o in visible
                    ],
                )
                Image.fromarray(scene.rgb).save(image_dir / f"{image_id:07d}.png",
                                                compress_level=1)
                if config.save_label_images:
                    label_dir = root / "labels" / split
                    label_dir.mkdir(parents=True, exist_ok=True)
                    Image.fromarray(scene.label.astype(np.uint16)).save(
                        label_dir / f"{image_id:07d}.png")
            if record is None:
                raise RuntimeError(f"image {image_id}: no scene with every target visible in "
                                   f"{PLANS_PER_IMAGE} plans of {config.max_attempts} renders each")
            write_record(handle, record)
            if progress is not None:
                progress(1)
    store.finish_group(group, count)
    return count


def generate_dataset(root: Path, config: DatasetConfig, knowledge_base, *, progress=None,
                     on_group=None) -> list[Path]:
    """Generate (or resume) a dataset in ``root``; returns the COCO files it assembled."""
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    splits = group_splits(config)
    write_metadata(root, config, knowledge_base, splits)
    contents = split_contents(knowledge_base, config.categories)
    store = RecordStore(root)
    done = store.completed_groups()
    rank_of = {t.name: _targets(t, lambda c: True) for t in knowledge_base.tasks()}
    user_specs = user_object_specs(config)
    for group, split in enumerate(splits):
        if group in done:
            if progress is not None:
                progress(min(config.group_size, config.num_images - group * config.group_size))
            continue
        generate_group(root, config, group, split, contents[split], rank_of, progress,
                       user_specs)
        if on_group is not None:
            on_group(group)
    return assemble_coco(root)
