"""``afx dataset room-views``: the robot's head-camera views of the scenario rooms."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from pycocotools.coco import COCO
from typer.testing import CliRunner

from afx.main import app
from perception.datasets.simaff import RecordStore, rle_to_mask
from perception.knowledge import load_knowledge_base
from systems import ScenarioError
from systems.room_views import (
    RoomViewConfig,
    RoomViewRenderer,
    generate_room_views,
    load_room_view_config,
    room_path,
    scene_scenario,
    scene_split,
    viewing_pose,
)
from systems.scenario import STOW_ARM_POSTURE, load_scenario
from tests.conftest import REPO

CONFIG = REPO / "assets" / "datasets" / "room_views.yaml"
# Two scenes (the demo room, then the grasp-trial room as a test scene), three views each.
SMALL = "{scenes: 2, views_per_scene: 3, test_scenes: [1], val_scenes: []}"


@pytest.fixture(scope="module")
def views(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("room_views")
    generate_room_views(root, load_room_view_config(CONFIG, SMALL), load_knowledge_base())
    return root


def test_views_come_from_the_head_camera_at_its_resolution_with_exact_object_masks(views: Path) -> None:
    records = list(RecordStore(views).records())
    assert [r.split for r in records] == ["train"] * 3 + ["test"] * 3
    annotated = [a for r in records for a in r.annotations]
    assert annotated, "no object in six views of furnished rooms"
    for record in records:
        rgb = np.asarray(Image.open(views / "images" / record.file_name))
        assert rgb.shape == (480, 640, 3) and (record.width, record.height) == (640, 480)
        for annotation in record.annotations:
            mask = rle_to_mask(annotation.segmentation)
            assert mask.sum() == annotation.area >= 40
            x, y, w, h = annotation.bbox
            assert mask[:, int(x):int(x + w)].any() and not mask[:, :int(x)].any()
            assert (annotation.task_rank > 0) == (annotation.role == "target")


def test_train_scenes_hold_only_seen_categories_and_variants(views: Path) -> None:
    held_out = set(load_knowledge_base().held_out_categories)
    for record in RecordStore(views).records():
        if record.split != "train":
            continue
        assert record.task in {t.name for t in load_knowledge_base().tasks(split="seen")}
        for annotation in record.annotations:
            assert annotation.category not in held_out and not annotation.held_out_variant


def test_coco_files_load_and_a_rerun_resumes_without_rendering(views: Path) -> None:
    files = sorted((views / "annotations").rglob("*.json"))
    assert files and all(COCO(str(f)).getImgIds() for f in files)
    before = {p: p.stat().st_mtime_ns for p in (views / "images").rglob("*.png")}
    generate_room_views(views, load_room_view_config(CONFIG, SMALL), load_knowledge_base())
    assert {p: p.stat().st_mtime_ns for p in (views / "images").rglob("*.png")} == before
    with pytest.raises(ScenarioError, match="seed: differs"):
        generate_room_views(views, load_room_view_config(CONFIG, SMALL[:-1] + ", seed: 4}"),
                            load_knowledge_base())


def test_a_viewing_pose_keeps_the_base_clear_of_furniture_and_looks_at_the_surface() -> None:
    config = RoomViewConfig()
    base = load_scenario(room_path(config.rooms[0]))
    renderer = RoomViewRenderer(scene_scenario(base, ["mug", "pen"], 1000, False), "<test>")
    pieces = renderer.layout.furniture
    table = next(p for p in pieces if p.name == "table").surfaces[-1]
    rng = np.random.default_rng(0)
    for _ in range(20):
        x, y, heading, tilt = viewing_pose(rng, config, table, pieces, renderer.room_size)
        to_table = np.asarray(table.center[:2]) - (x, y)
        assert 0.8 - 1e-9 <= np.linalg.norm(to_table) <= 3.0 + 1e-9
        off = np.angle(np.exp(1j * (heading - np.arctan2(to_table[1], to_table[0]))))
        assert abs(np.degrees(off)) <= config.heading_jitter_deg + 1e-6
        assert 0.0 < tilt < np.radians(74.0)
    rgb, label = renderer.render(viewing_pose(rng, config, table, pieces, renderer.room_size),
                                 np.asarray(STOW_ARM_POSTURE))
    kinds = {renderer.station.labels[int(i)].kind for i in np.unique(label)
             if int(i) in renderer.station.labels}
    assert "furniture" in kinds and rgb.shape == (480, 640, 3)


def test_bad_configs_name_the_file_and_field(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="view_distance"):
        load_room_view_config(CONFIG, "{view_distance: [2.0, 1.0]}")
    with pytest.raises(ScenarioError, match=r"rooms\[0\]"):
        load_room_view_config(CONFIG, "{rooms: [scenarios/nowhere.yaml]}")
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenes: many\n")
    result = CliRunner().invoke(app, ["dataset", "room-views", "--config", str(bad), "--out",
                                      str(tmp_path / "out")])
    assert result.exit_code == 2 and "bad.yaml" in result.output and "scenes" in result.output
    assert scene_split(RoomViewConfig(), 19) == "test" and scene_split(RoomViewConfig(), 18) == "val"
