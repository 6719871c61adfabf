"""Growing a learned object mask over the rest of its object, through depth continuity.

A learned mask rarely covers its whole object: on the 640 x 480 head frames of the main demo
the shipped Afford-X mask covered 76 % of a pen's pixels, and a bottle's unmasked rim became
obstacle voxels that the planner's copy of the held bottle started inside of, so every lift
was "in collision" (build_workspace seed 13). Pixels next to the mask whose 3D points continue
its surface (within ``step`` of a masked neighbour's point) belong to the same object unless
they are furniture; growing the mask over them, a pixel ring at a time, stops at depth edges
(the object's silhouette against what lies behind it) and, so that a touching neighbour is
not swallowed whole, at ``max_distance`` from the mask's own points. The growth starts from
the mask's largest depth-continuous surface: a mask that strays onto a second object would
otherwise grow over that one too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

# the eight pixel neighbours, as (row, column) shifts
_NEIGHBOURS = tuple((dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0))


@dataclass(frozen=True)
class MaskCompletionConfig:
    """How far a mask may grow over depth-continuous pixels."""

    step: float = 0.01  # m: largest 3D gap between neighbouring pixels of one surface
    max_distance: float = 0.10  # m: grown points stay this near the seed surface's points
    max_rings: int = 120  # pixel rings grown at most (the crop round the mask is this wide)


def _shifted(array: np.ndarray, dr: int, dc: int, fill) -> np.ndarray:
    """``array`` moved so that out[r, c] = array[r + dr, c + dc] (``fill`` off the edge)."""
    out = np.full_like(array, fill)
    rows, cols = array.shape[:2]
    out[max(-dr, 0):rows + min(-dr, 0), max(-dc, 0):cols + min(-dc, 0)] = \
        array[max(dr, 0):rows + min(dr, 0), max(dc, 0):cols + min(dc, 0)]
    return out


def surface_links(points: np.ndarray, valid: np.ndarray, step: float) -> list[np.ndarray]:
    """Per neighbour shift (``_NEIGHBOURS`` order), H x W bool: pixel and neighbour both have
    a point and lie within ``step`` of each other (one surface)."""
    links = []
    for dr, dc in _NEIGHBOURS:
        other = _shifted(points, dr, dc, np.nan)
        gap = np.sum((points - other) ** 2, axis=-1)
        links.append(valid & _shifted(valid, dr, dc, False) & (gap <= step ** 2))
    return links


def largest_surface(mask: np.ndarray, links: list[np.ndarray]) -> np.ndarray:
    """The mask's largest set of pixels joined through surface links (a mask that strays onto
    a second object usually meets it across a depth edge)."""
    index = -np.ones(mask.shape, dtype=np.int64)
    rows, cols = np.nonzero(mask)
    index[rows, cols] = np.arange(len(rows))
    edges_a, edges_b = [], []
    for (dr, dc), link in zip(_NEIGHBOURS, links):
        other = _shifted(index, dr, dc, -1)
        joined = mask & link & (other >= 0)
        edges_a.append(index[joined])
        edges_b.append(other[joined])
    a, b = np.concatenate(edges_a), np.concatenate(edges_b)
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(len(rows), len(rows)))
    _, component = connected_components(graph, directed=False)
    keep = component == np.bincount(component).argmax()
    out = np.zeros_like(mask)
    out[rows[keep], cols[keep]] = True
    return out


def growth_window(mask: np.ndarray, config: MaskCompletionConfig = MaskCompletionConfig()
                  ) -> tuple[tuple[int, int], tuple[int, int]]:
    """((row start, stop), (column start, stop)): the pixels a growth from ``mask`` can reach
    (its bounding box and ``max_rings`` round it), so callers need points only there."""
    rows, cols = np.nonzero(mask)
    if not len(rows):
        return (0, 0), (0, 0)
    margin = config.max_rings + 1
    return ((max(int(rows.min()) - margin, 0), min(int(rows.max()) + margin + 1, mask.shape[0])),
            (max(int(cols.min()) - margin, 0), min(int(cols.max()) + margin + 1, mask.shape[1])))


def complete_mask(mask: np.ndarray, points: np.ndarray, eligible: np.ndarray,
                  config: MaskCompletionConfig = MaskCompletionConfig()) -> np.ndarray:
    """The mask, and its largest surface grown over ``eligible`` pixels that continue it.

    ``mask`` and ``eligible`` are H x W bool; ``points`` is H x W x 3 (any frame, metres; NaN
    where there is no depth). The growth starts from the masked pixels with a point that form
    the largest surface (``largest_surface``; the mask's pixels on other surfaces, a bowl's
    inside beyond its rim or a stray onto a neighbour, stay in the mask but do not grow) and
    takes only eligible pixels with a point (the caller leaves out furniture and the
    robot), at most ``max_distance`` from the seed's points.
    """
    mask = np.asarray(mask, dtype=bool)
    valid_all = np.all(np.isfinite(points), axis=-1)
    seed_all = mask & valid_all
    if not seed_all.any():
        return mask.copy()
    (r0, r1), (c0, c1) = growth_window(seed_all, config)
    P = points[r0:r1, c0:c1]
    valid = valid_all[r0:r1, c0:c1]
    links = surface_links(P, valid, config.step)
    grown = largest_surface(seed_all[r0:r1, c0:c1], links)
    open_ = (np.asarray(eligible, dtype=bool)[r0:r1, c0:c1] & valid & ~grown)
    tree = cKDTree(P[grown])
    for _ in range(config.max_rings):
        joins = np.zeros_like(grown)
        for (dr, dc), link in zip(_NEIGHBOURS, links):
            joins |= open_ & link & _shifted(grown, dr, dc, False)
        if not joins.any():
            break
        r, c = np.nonzero(joins)
        distance, _ = tree.query(P[r, c], distance_upper_bound=config.max_distance)
        near = np.isfinite(distance)
        grown[r[near], c[near]] = True
        open_[r, c] = False  # tried: a pixel too far now stays too far
        if not near.any():
            break
    result = mask.copy()
    result[r0:r1, c0:c1] |= grown
    return result
