"""COCO-Tasks annotation files read into AffordanceSample records (fixture in that format)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from perception.datasets import COCO_TASKS, CocoTasksError, load_coco_tasks, load_coco_tasks_file
from tests.conftest import REPO

FIXTURES = REPO / "tests" / "fixtures" / "coco_tasks"


def test_fourteen_tasks_in_pronoun_form() -> None:
    assert sorted(COCO_TASKS) == list(range(1, 15))
    assert COCO_TASKS[1] == "step on something" and COCO_TASKS[14] == "pound carpet with something"
    assert all(t.endswith(" something") for t in COCO_TASKS.values())


def test_polygon_file_reads_boxes_preferences_and_masks() -> None:
    samples = load_coco_tasks_file(FIXTURES / "task_1_train.json")
    assert [s.image_id for s in samples] == [101, 102, 103]
    assert {s.task for s in samples} == {"step on something"}
    first = samples[0]
    assert (first.file_name, first.width, first.height) == ("COCO_train2014_000000000101.jpg", 32, 24)
    chair, couch = first.annotations
    assert (chair.category, chair.preferred, chair.rank) == ("chair", True, 1)
    assert (couch.category, couch.preferred, couch.rank) == ("couch", False, None)
    assert chair.bbox_xyxy == (4.0, 4.0, 14.0, 12.0)  # COCO [x, y, w, h] -> corners
    assert couch.bbox_xyxy == (16.0, 10.0, 30.0, 22.0)
    assert first.preferred == (chair,)

    mask = chair.mask(first.height, first.width)
    assert mask.shape == (24, 32) and mask.dtype == bool
    assert abs(int(mask.sum()) - 80) <= 8  # the 10 x 8 square
    rows, cols = np.nonzero(mask)
    assert rows.min() >= 4 and rows.max() < 12 and cols.min() >= 4 and cols.max() < 14
    assert couch.mask(first.height, first.width) is None  # "segmentation": []

    bench = samples[1].annotations[0]
    assert len(bench.polygons) == 2  # two polygons merge into one mask
    assert bench.mask(24, 32).sum() > 120
    assert samples[2].annotations == ()  # an image with no objects stays, as a negative


def test_rle_file_decodes_compressed_and_uncompressed_masks() -> None:
    (sample, empty) = load_coco_tasks_file(FIXTURES / "task_12_train.json")
    assert sample.task == "smear butter with something" and empty.annotations == ()
    knife, spoon = sample.annotations
    expected_knife = np.zeros((16, 20), bool)
    expected_knife[2:5, 3:15] = True
    expected_spoon = np.zeros((16, 20), bool)
    expected_spoon[8:12, 5:9] = True
    assert np.array_equal(knife.mask(16, 20), expected_knife)
    assert np.array_equal(spoon.mask(16, 20), expected_spoon)  # from an uncompressed RLE
    assert isinstance(spoon.rle["counts"], str)
    assert (knife.category, knife.preferred, spoon.category, spoon.preferred) == ("knife", True, "spoon", False)


def test_directory_loader_and_missing_task_file(tmp_path: Path) -> None:
    samples = load_coco_tasks(FIXTURES, "train", tasks=[12, 1])
    assert [s.task for s in samples] == ["step on something"] * 3 + ["smear butter with something"] * 2
    with pytest.raises(CocoTasksError, match=r"task_2_train.json: no such annotation file"):
        load_coco_tasks(FIXTURES, "train")
    with pytest.raises(CocoTasksError, match="tasks 1..14, not 15"):
        load_coco_tasks(FIXTURES, "train", tasks=[15])
    renamed = tmp_path / "butter.json"
    renamed.write_text((FIXTURES / "task_12_train.json").read_text())
    with pytest.raises(CocoTasksError, match="pass the task text"):
        load_coco_tasks_file(renamed)
    assert load_coco_tasks_file(renamed, task="spread butter with something")[0].task == "spread butter with something"


def _edit(tmp_path: Path, edit) -> str:
    data = json.loads((FIXTURES / "task_12_train.json").read_text())
    data = copy.deepcopy(data)
    edit(data)
    path = tmp_path / "task_12_train.json"
    path.write_text(json.dumps(data))
    with pytest.raises(CocoTasksError) as info:
        load_coco_tasks_file(path)
    return str(info.value).removeprefix(f"{path}: ")


BAD = [
    (lambda d: d["annotations"][1].__setitem__("category_id", 2),
     "annotations[1].category_id: must be 0 (not preferred) or 1 (preferred), got 2"),
    (lambda d: d["annotations"][0].__setitem__("image_id", 999), "annotations[0].image_id: no image with id 999"),
    (lambda d: d["annotations"][0].__setitem__("bbox", [1, 2, -3, 4]), "annotations[0].bbox: must be [x, y, width, height]"),
    (lambda d: d["annotations"][0]["segmentation"].__setitem__("size", [8, 8]),
     "annotations[0].segmentation.size: RLE size [8, 8] is not the image's [height, width] [16, 20]"),
    (lambda d: d["annotations"][1]["segmentation"]["counts"].append(5), "annotations[1].segmentation.counts:"),
    (lambda d: d["annotations"][0].__setitem__("segmentation", [[1, 2, 3, 4]]),
     "annotations[0].segmentation[0]: a polygon is a flat list of at least 3 x, y pairs"),
    (lambda d: d["annotations"][0].__setitem__("COCO_category_id", 12), "annotations[0].COCO_category_id: unknown COCO class id 12"),
    (lambda d: d["images"][1].__setitem__("id", 501), "images[1].id: duplicate image id 501"),
    (lambda d: d["images"][0].__setitem__("width", 0), "images[0].width: must be a positive integer, got 0"),
    (lambda d: d.pop("annotations"), "annotations: missing or not a list"),
]


@pytest.mark.parametrize("edit,expected", BAD, ids=[b[1].split(":")[0] for b in BAD])
def test_bad_annotation_files_name_the_field(tmp_path: Path, edit, expected) -> None:
    assert _edit(tmp_path, edit).startswith(expected)


def test_invalid_json_is_one_line_error(tmp_path: Path) -> None:
    path = tmp_path / "task_3_test.json"
    path.write_text("{not json")
    with pytest.raises(CocoTasksError, match=r"task_3_test.json: not valid JSON"):
        load_coco_tasks_file(path)
