"""Objects seen in a rendered label image: the perfect detector the oracle and baselines share.

The renderer labels every pixel with the body it shows (32766 where nothing is), and the
station knows which label is which object category. Reading detections straight from that
image gives exact masks and boxes, so a backend built on it differs from another only in how
it *scores* objects for a task: which is what the oracle (knowledge base) and the
noun-matching baseline (sentence similarity) are meant to compare.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from perception.datasets.simaff import bbox_xywh

# Drake's label for "no geometry here" (RenderLabel::kDontCare / kEmpty both land here).
LABEL_NOTHING = 32766
DEFAULT_MIN_PIXELS = 30


class MissingLabelsError(RuntimeError):
    """A label-reading backend was asked to predict before it was given the label image."""


@dataclass
class VisibleObject:
    """One labelled object in view: its render label, category, mask and tight box."""

    label_id: int
    category: str
    mask: np.ndarray
    box: tuple[float, float, float, float]

    @property
    def pixels(self) -> int:
        return int(self.mask.sum())


def as_label_image(label_image: np.ndarray) -> np.ndarray:
    """H x W integer labels from either a plain array or Drake's H x W x 1 image data."""
    labels = np.asarray(label_image)
    if labels.ndim == 3 and labels.shape[2] == 1:
        labels = labels[..., 0]
    if labels.ndim != 2 or not np.issubdtype(labels.dtype, np.integer):
        raise ValueError(f"label image must be H x W integers, got {labels.dtype} {labels.shape}")
    return labels


def box_from_mask(mask: np.ndarray) -> tuple[float, float, float, float]:
    """Tight (x0, y0, x1, y1) pixel box, the far edges exclusive (as the dataset's COCO boxes)."""
    x, y, w, h = bbox_xywh(mask)
    return (x, y, x + w, y + h)


def visible_objects(label_image: np.ndarray, label_categories: dict[int, str],
                    min_pixels: int = DEFAULT_MIN_PIXELS) -> list[VisibleObject]:
    """Every object (a label in ``label_categories``) with at least ``min_pixels`` in view.

    Labels not in the map (furniture, the robot, the room, nothing) are ignored: only objects
    can be detected and picked. Ordered by label id.
    """
    labels = as_label_image(label_image)
    ids, counts = np.unique(labels, return_counts=True)
    found = []
    for label_id, count in zip(ids.tolist(), counts.tolist()):
        category = label_categories.get(int(label_id))
        if label_id == LABEL_NOTHING or not category or count < min_pixels:
            continue
        mask = labels == label_id
        found.append(VisibleObject(int(label_id), category, mask, box_from_mask(mask)))
    return found


@dataclass
class LabelReader:
    """State shared by backends that read the renderer's labels beside the colour image.

    ``set_labels`` is called before each ``predict`` with the label image rendered with the
    colour image; the label -> category map rarely changes, so it may be given once (at
    construction or in the first call) and omitted afterwards.
    """

    label_categories: dict[int, str] = field(default_factory=dict)
    min_pixels: int = DEFAULT_MIN_PIXELS
    _label_image: np.ndarray | None = field(default=None, init=False, repr=False)

    def set_labels(self, label_image: np.ndarray,
                   label_categories: dict[int, str] | None = None) -> None:
        self._label_image = as_label_image(label_image)
        if label_categories is not None:
            self.label_categories = {int(k): str(v) for k, v in label_categories.items()}

    def _visible(self, rgb: np.ndarray, backend: str) -> list[VisibleObject]:
        if self._label_image is None:
            raise MissingLabelsError(f"the {backend} backend needs the label image: call "
                                     "set_labels(label_image, label_categories) before predict")
        if tuple(np.shape(rgb)[:2]) != self._label_image.shape:
            raise ValueError(f"colour image {np.shape(rgb)[:2]} and label image "
                             f"{self._label_image.shape} differ in size")
        return visible_objects(self._label_image, self.label_categories, self.min_pixels)
