"""Oracle and noun-matching baseline: their reasoning over the knowledge base, and their cost.

    .venv/bin/python benchmarks/perception_backends.py [--json OUT]

Reasoning, with all 47 library categories in view (the detector is the renderer's labels, so
only the scoring is measured): for the tasks whose text names exactly one category, how often
the noun baseline scores that category highest and above the 0.7 threshold (the failure mode
it stands for), and over every task how often its top category serves the task (the oracle's
is right by construction). Cost: ``predict`` on a 640 x 480 label image with 8 objects.
The figures are in docs/perception.md.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from perception.affordance import DEFAULT_SCORE_THRESHOLD  # noqa: E402
from perception.knowledge import EXPECTED_CATEGORIES, load_knowledge_base  # noqa: E402
from perception.noun_baseline import NounBaseline, names_category  # noqa: E402
from perception.oracle import Oracle  # noqa: E402
from perception.text_embedding import shared_encoder  # noqa: E402
from perception.visible_objects import LABEL_NOTHING  # noqa: E402

SCENE_CATEGORIES = ("mug", "pen", "laptop", "notebook", "bottle", "spoon", "knife", "book")


def reasoning(kb, noun: NounBaseline) -> dict:
    categories = list(EXPECTED_CATEGORIES)
    noun.encoder.encode([t.name for t in kb.tasks()])  # one batch; the loop reads the cache
    naming = named_top = serving_top = 0
    for task in kb.tasks():
        scores = noun.category_scores(task.name, categories)
        best = max(scores, key=scores.get)
        named = [c for c in categories if names_category(task.verb_phrase, c)]
        if len(named) == 1:
            naming += 1
            named_top += best == named[0] and scores[best] > DEFAULT_SCORE_THRESHOLD
        serving_top += best in task.categories
    return {"tasks": len(kb), "tasks_naming_one_category": naming,
            "named_category_top_and_above_threshold": named_top,
            "noun_top1_serves_task": serving_top,
            "noun_top1_serves_task_pct": round(100.0 * serving_top / len(kb), 1)}


def timing(kb, noun: NounBaseline, repeats: int = 50) -> dict:
    rng = np.random.default_rng(0)
    labels = np.full((480, 640), LABEL_NOTHING, np.int16)
    categories = {}
    for i, category in enumerate(SCENE_CATEGORIES):
        y, x = int(rng.integers(0, 420)), int(rng.integers(0, 580))
        labels[y:y + 60, x:x + 60] = 20 + i
        categories[20 + i] = category
    rgb = np.zeros((480, 640, 3), np.uint8)
    oracle = Oracle(knowledge_base=kb)
    result = {}
    for name, backend in (("oracle", oracle), ("noun", noun)):
        backend.set_labels(labels, categories)
        backend.predict(rgb, "write notes with something")  # warm: encoder caches the text
        start = time.perf_counter()
        for _ in range(repeats):
            backend.predict(rgb, "write notes with something")
        result[f"{name}_predict_ms"] = round(1e3 * (time.perf_counter() - start) / repeats, 2)
    start = time.perf_counter()
    noun.predict(rgb, "polish the table with something")
    result["noun_predict_new_task_ms"] = round(1e3 * (time.perf_counter() - start), 1)
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="write the figures here as JSON")
    args = parser.parse_args(argv)
    kb = load_knowledge_base()
    start = time.perf_counter()
    noun = NounBaseline(encoder=shared_encoder())
    import torch

    figures = {"encoder_load_s": round(time.perf_counter() - start, 2),
               "torch_threads": torch.get_num_threads()}
    figures |= reasoning(kb, noun) | timing(kb, noun)
    print(json.dumps(figures, indent=1))
    if args.json:
        args.json.write_text(json.dumps(figures, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
