"""Growing a learned mask over the rest of its object (perception/mask_completion.py), on
synthetic organised clouds: a box standing in front of a far wall, seen head on."""

from __future__ import annotations

import numpy as np

from perception.mask_completion import MaskCompletionConfig, complete_mask

PIXEL = 0.002  # m between neighbouring pixels' points


def _scene(rows: int = 60, cols: int = 80) -> tuple[np.ndarray, np.ndarray]:
    """(points H x W x 3, the object's pixels): a wall at 1.5 m, an object face at 1.0 m
    over rows 10-49 and columns 20-59 (8 x 8 cm)."""
    r, c = np.mgrid[0:rows, 0:cols]
    points = np.stack([c * PIXEL, r * PIXEL, np.full((rows, cols), 1.5)], axis=-1)
    face = (r >= 10) & (r < 50) & (c >= 20) & (c < 60)
    points[face, 2] = 1.0
    return points, face


def test_a_partial_mask_grows_over_its_object_and_stops_at_the_depth_edge():
    points, face = _scene()
    mask = face.copy()
    mask[:, 40:] = False  # the left half of the face
    grown = complete_mask(mask, points, np.ones_like(face),
                          MaskCompletionConfig(max_distance=0.1, max_rings=60))
    assert np.array_equal(grown, face)


def test_growth_stays_within_max_distance_of_the_masked_points():
    points, face = _scene()
    mask = face.copy()
    mask[:, 30:] = False  # columns 20-29
    grown = complete_mask(mask, points, np.ones_like(face),
                          MaskCompletionConfig(max_distance=0.02, max_rings=60))
    columns = np.flatnonzero(grown.any(axis=0))
    # 2 cm is 10 pixels beyond the mask's last column (29)
    assert columns.min() == 20 and columns.max() == 39
    assert not (grown & ~face).any()


def test_ineligible_pixels_and_pixels_without_depth_do_not_join():
    points, face = _scene()
    mask = face & (np.arange(80)[None, :] < 30)
    eligible = np.ones_like(face)
    eligible[:, 50:] = False  # furniture, say
    points[10:50, 45] = np.nan  # a column without a depth return cuts the face
    grown = complete_mask(mask, points, eligible,
                          MaskCompletionConfig(max_distance=0.1, max_rings=60))
    assert grown[:, :45].sum() == face[:, :45].sum() and not grown[:, 45:].any()


def test_a_stray_onto_another_surface_stays_but_does_not_grow():
    points, face = _scene()
    mask = face & (np.arange(80)[None, :] < 40)
    mask[52:55, 30:33] = True  # nine pixels on the wall below the object
    grown = complete_mask(mask, points, np.ones_like(face),
                          MaskCompletionConfig(max_distance=0.1, max_rings=60))
    assert np.array_equal(grown & face, face)
    assert np.array_equal(grown & ~face, mask & ~face)


def test_a_mask_without_depth_comes_back_unchanged():
    points, face = _scene()
    points[...] = np.nan
    grown = complete_mask(face, points, np.ones_like(face))
    assert np.array_equal(grown, face) and grown is not face
