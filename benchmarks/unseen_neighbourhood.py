"""How well does an unseen task's refiner text, built from seen tasks, stand in for its own?

    .venv/bin/python benchmarks/unseen_neighbourhood.py [--data data/simaff] [--split val]
        [--limit 400] [--checkpoint CKPT] [--rules own sentence verb_mix] [--json OUT]

Only SimAff's test split holds unseen tasks, so a rule for drawing an unseen task's neighbours
(``AffordX.seen_neighbourhood``) cannot be chosen there without tuning on the test. This
measures rules on seen tasks instead, leaving each task out: every image's task is read as
the softmax(cosine / 0.1)-weighted mean of the embeddings of its 5 most similar *other* bank
tasks (the model's ``unseen_temperature`` and ``unseen_neighbours``), and the split is scored
as ``afx evaluate`` scores it (box and mask mAP@0.5, the preferred category as the positive). Rules:

- ``own``: the task's own embedding (what a seen task gets; the ceiling);
- ``sentence``: neighbours by the cosine of the whole task sentences (the shipped rule);
- ``verb_mix``: by the mean of that cosine and the cosine of the tasks' first words.

Only the refiner's text input changes; the network and its memory bank see the task as usual.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch
from rich.console import Console
from rich.table import Table

from perception.affordx.evaluate import evaluate, load_eval_set
from perception.affordx.inference import DEFAULT_CHECKPOINT, AffordX, neighbourhood_mean
from perception.affordx.text import pronoun_prompt
from perception.knowledge.model import normalize_task

RULES = ("own", "sentence", "verb_mix")


def left_out_neighbourhood(model: AffordX, task: str, rule: str,
                           first_words: np.ndarray) -> np.ndarray:
    """``task``'s refiner text under ``rule``, its own bank row left out of the neighbours."""
    own = model.text.sentence_embeddings([pronoun_prompt(task).text])[0]
    if rule == "own":
        return own
    similarity = model.task_embeddings @ own
    if rule == "verb_mix":
        word = model.text.sentence_embeddings([task.split()[0]])[0]
        similarity = 0.5 * similarity + 0.5 * (first_words @ word)
    names = [normalize_task(t) for t in model.bank_tasks]
    similarity = similarity.copy()
    if normalize_task(task) in names:
        similarity[names.index(normalize_task(task))] = -np.inf
    return neighbourhood_mean(similarity, model.task_embeddings, model.unseen_neighbours,
                              model.unseen_temperature).astype(own.dtype)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", type=Path, default=Path("data/simaff"))
    parser.add_argument("--split", default="val")
    parser.add_argument("--limit", type=int, default=400, help="first N images (0: all)")
    parser.add_argument("--checkpoint", type=Path, default=DEFAULT_CHECKPOINT)
    parser.add_argument("--rules", nargs="+", choices=RULES, default=list(RULES))
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    eval_set = load_eval_set(args.data, args.split, args.limit or None)
    model = AffordX.from_checkpoint(args.checkpoint)
    if model.task_embeddings is None or model.refiner is None:
        raise SystemExit(f"{args.checkpoint}: needs a memory bank with task embeddings and a "
                         "refiner")
    first_words = model.text.sentence_embeddings([t.split()[0] for t in model.bank_tasks])
    figures = {}
    for rule in args.rules:
        cache: dict[str, torch.Tensor] = {}

        def text_input(task: str, rule: str = rule) -> torch.Tensor:
            if task not in cache:
                cache[task] = torch.from_numpy(left_out_neighbourhood(model, task, rule,
                                                                      first_words))
            return cache[task]

        model.task_embedding = text_input  # the refiner's text input, for this rule
        report, _ = evaluate(eval_set, model)
        figures[rule] = {"map50_box": report["map50_box"], "map50_mask": report["map50_mask"]}
    table = Table(title=f"{args.data} ({args.split}, {len(eval_set.images)} images), "
                        "each task left out")
    for column in ("rule", "mAP@0.5 box", "mAP@0.5 mask"):
        table.add_column(column, justify="left" if column == "rule" else "right")
    for rule, row in figures.items():
        table.add_row(rule, f"{row['map50_box']:.1f}", f"{row['map50_mask']:.1f}")
    Console().print(table)
    if args.json is not None:
        args.json.write_text(json.dumps({"images": len(eval_set.images), **figures}, indent=1))


if __name__ == "__main__":
    main()
