"""Sliced inference: tile windows, inner-edge cuts, the merge, and a tiled predict."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from perception.affordance import Detection
from perception.affordx import AffordX
from perception.affordx.tiling import Tile, cut_by_inner_edge, merge, tile_windows, to_frame
from tests.affordx_support import one_thread  # noqa: F401 (autouse fixture)
from tests.test_affordx_checkpoint import TASK, tiny_checkpoint  # noqa: F401 (fixture)


def _detection(box, score, shape=(480, 640)) -> Detection:
    mask = np.zeros(shape, bool)
    x0, y0, x1, y1 = (int(v) for v in box)
    mask[y0:y1, x0:x1] = True
    return Detection(box, mask, score)


def test_tiles_cover_the_frame_and_neighbours_overlap() -> None:
    tiles = tile_windows(480, 640, 2, overlap=0.25)
    assert len(tiles) == 4
    covered = np.zeros((480, 640), int)
    for tile in tiles:
        covered[tile.y0:tile.y1, tile.x0:tile.x1] += 1
    assert covered.min() >= 1
    left, right = tiles[0], tiles[1]
    side = left.x1 - left.x0
    assert right.x0 < left.x1 and (left.x1 - right.x0) == pytest.approx(0.25 * side, abs=1)
    assert left.inner == (False, False, True, True) and tiles[3].inner == (True, True, False, False)
    assert tile_windows(480, 640, 1) == [Tile(0, 0, 640, 480, (False, False, False, False))]
    with pytest.raises(ValueError, match="tiles must be at least 1"):
        tile_windows(480, 640, 0)


def test_only_detections_touching_an_inner_edge_are_cut() -> None:
    tile = tile_windows(480, 640, 2)[0]  # top left: inner sides right and bottom
    shape = (tile.y1 - tile.y0, tile.x1 - tile.x0)
    w, h = shape[1], shape[0]
    assert cut_by_inner_edge(_detection((w - 40, 10, w, 50), 0.9, shape), tile)
    assert cut_by_inner_edge(_detection((10, h - 30, 60, h), 0.9, shape), tile)
    assert not cut_by_inner_edge(_detection((0, 0, 40, 40), 0.9, shape), tile)  # the frame's own edge
    assert not cut_by_inner_edge(_detection((100, 100, 150, 160), 0.9, shape), tile)


def test_to_frame_moves_box_and_mask_and_merge_keeps_the_best_of_each_object() -> None:
    tile = tile_windows(480, 640, 2)[3]  # bottom right
    local = _detection((10, 20, 40, 60), 0.8, (tile.y1 - tile.y0, tile.x1 - tile.x0))
    moved = to_frame(local, tile, 480, 640)
    assert moved.box == (tile.x0 + 10, tile.y0 + 20, tile.x0 + 40, tile.y0 + 60)
    ys, xs = np.nonzero(moved.mask)
    assert (xs.min(), ys.min()) == (tile.x0 + 10, tile.y0 + 20)
    same = _detection(moved.box, 0.6)
    other = _detection((0, 0, 30, 30), 0.7)
    merged = merge([same, moved, other])
    assert [d.score for d in merged] == [0.8, 0.7]


def test_a_tiled_predict_returns_frame_sized_ranked_detections(tiny_checkpoint: Path) -> None:  # noqa: F811
    model = AffordX.from_checkpoint(tiny_checkpoint)
    rgb = np.random.default_rng(1).integers(0, 255, (240, 320, 3), dtype=np.uint8)
    whole = model.predict(rgb, TASK)
    model.tiles = 2
    tiled = model.predict(rgb, TASK)
    assert tiled and all(d.mask.shape == (240, 320) for d in tiled)
    scores = [d.score for d in tiled]
    assert scores == sorted(scores, reverse=True)
    assert max(scores) >= max(d.score for d in whole) - 1e-6  # the whole frame is still seen
    assert any("tile" in d.extras for d in tiled)
