"""Datasets of task-oriented detection: readers of public formats and our own records.

``coco_tasks`` reads COCO-Tasks / TOIST annotation files into ``AffordanceSample`` records.
"""

from perception.datasets.coco_tasks import (
    COCO_TASKS,
    AffordanceAnnotation,
    AffordanceSample,
    CocoTasksError,
    load_coco_tasks,
    load_coco_tasks_file,
)

__all__ = [
    "COCO_TASKS",
    "AffordanceAnnotation",
    "AffordanceSample",
    "CocoTasksError",
    "load_coco_tasks",
    "load_coco_tasks_file",
]
