"""Trial sweeps: a grid of scenario overrides, stable trial ids, a results log that resumes.

A sweep file (loaded typed, like scenarios) names a base scenario and axes; each axis value is
YAML merged over the base exactly as ``afx run --scenario-text`` merges it, and a trial is one
combination of values (the product of the axes, in file order). A trial's id is a hash of the
base scenario's text and the overrides it resolves from, so the same trial keeps its id
across runs of the sweep and editing one axis value re-runs only the trials it changes.

The output directory::

    DIR/sweep.json        the sweep file as loaded and the list of trials (id, labels)
    DIR/results.jsonl     one record per finished trial, appended as trials finish
    DIR/trials/ID/        each trial's run directory (with its trial.json record)

A trial is finished when its record is in results.jsonl, or its trial.json exists (the worker
writes it last, so a sweep killed between the two still counts it). Crashes, timeouts and bad
input are finished too: recorded as failed with the error, never stopping the sweep.
"""

# No `from __future__ import annotations`: Drake reads dataclass field types at run time.

import dataclasses as dc
import hashlib
import itertools
import json
import os
import shutil
import time
import traceback
import typing
from pathlib import Path

from pydrake.common.yaml import yaml_load_typed

from perception.files import write_text_atomic
from systems.errors import ScenarioError
from systems.schema_check import SchemaMismatch, check, load_raw
from systems.scenario import Scenario, load_scenario

RESULTS = "results.jsonl"
SWEEP_JSON = "sweep.json"
TRIAL_JSON = "trial.json"
TRIALS_DIR = "trials"


@dc.dataclass
class AxisValue:
    """One value of an axis: a label for tables and the YAML it merges over the base."""

    name: str = ""
    # --scenario-text style YAML, e.g. "{random_seed: 3}" or a block mapping.
    scenario_text: str = "{}"


@dc.dataclass
class SweepAxis:
    """One dimension of the grid, e.g. ``task``, ``scene``, ``layout``, ``seed``, ``method``."""

    name: str = ""
    values: typing.List[AxisValue] = dc.field(default_factory=list)


@dc.dataclass
class SweepConfig:
    """A grid of trials over one base scenario (see scenarios/grasp_trials.yaml)."""

    # Scenario file, relative to the sweep file.
    base: str = ""
    # YAML merged over the base for every trial, before the axes.
    scenario_text: str = "{}"
    axes: typing.List[SweepAxis] = dc.field(default_factory=list)
    # Wall-clock seconds a trial may take before its worker is stopped; 0 means no limit.
    trial_timeout_s: float = 0.0


@dc.dataclass(frozen=True)
class TrialSpec:
    """Everything a worker needs to run one trial (plain values: it crosses processes)."""

    trial_id: str
    index: int
    labels: typing.Dict[str, str]
    base: str
    overrides: typing.Tuple[typing.Tuple[str, str], ...]  # (source, YAML text), in order
    out_dir: str

    def to_json(self) -> dict:
        return {"id": self.trial_id, "index": self.index, "labels": dict(self.labels),
                "dir": str(Path(TRIALS_DIR) / self.trial_id)}


@dc.dataclass
class Sweep:
    """A loaded sweep file and its expanded trials."""

    source: str
    config: SweepConfig
    trials: typing.List[TrialSpec]


def load_sweep(path: typing.Union[str, Path], out_dir: typing.Union[str, Path]) -> Sweep:
    """Load, check and expand a sweep file; ScenarioError names the file and the field."""
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise ScenarioError(source, "", "no such sweep file")
    text = path.read_text(encoding="utf-8")
    try:
        raw = load_raw(text)
    except Exception as error:  # yaml.YAMLError and friends
        raise ScenarioError(source, "", f"not valid YAML: {error}") from None
    try:
        check(SweepConfig, raw if raw is not None else {})
    except SchemaMismatch as mismatch:
        raise ScenarioError(source, mismatch.path, mismatch.reason) from None
    try:
        config = yaml_load_typed(schema=SweepConfig, data=text)
    except (RuntimeError, ValueError, TypeError) as error:
        raise ScenarioError(source, "", f"cannot load: {error}") from None
    _validate(config, source)
    base = (path.parent / config.base).resolve()
    if not base.is_file():
        raise ScenarioError(source, "base", f"no such scenario file {config.base!r}")
    return Sweep(source, config, expand(config, source, base, Path(out_dir)))


def _validate(config: SweepConfig, source: str) -> None:
    if not config.base:
        raise ScenarioError(source, "base", "name the scenario file every trial starts from")
    if not (config.trial_timeout_s >= 0):
        raise ScenarioError(source, "trial_timeout_s", "must be >= 0 (0: no limit)")
    names: set = set()
    for i, axis in enumerate(config.axes):
        if not axis.name or axis.name in names:
            raise ScenarioError(source, f"axes[{i}].name", "every axis needs a unique name")
        names.add(axis.name)
        if not axis.values:
            raise ScenarioError(source, f"axes[{i}].values", "an axis needs at least one value")
        labels: set = set()
        for j, value in enumerate(axis.values):
            if not value.name or value.name in labels:
                raise ScenarioError(source, f"axes[{i}].values[{j}].name",
                                    f"every value of axis {axis.name!r} needs a unique name")
            labels.add(value.name)


def trial_id(base_text: str, overrides: typing.Sequence[str]) -> str:
    """12 hex digits of SHA-256 over the base scenario's text and the override texts in order:
    stable while the trial is the same, new when the base or any value it uses changes."""
    digest = hashlib.sha256(base_text.encode("utf-8"))
    for text in overrides:
        digest.update(b"\0" + text.strip().encode("utf-8"))
    return digest.hexdigest()[:12]


def resolve_trial(base: str, overrides: typing.Sequence[typing.Tuple[str, str]]) -> Scenario:
    """The base scenario with each override merged in order (as --scenario-text merges)."""
    return load_scenario(base, extra_texts=overrides)


def expand(config: SweepConfig, source: str, base: Path, out_dir: Path) -> typing.List[TrialSpec]:
    """Every combination of axis values, in file order, with its id and overrides.

    Each axis value is checked once, merged alone over the base (bad YAML or fields fail
    here, naming the value); a conflict only some combinations hit fails those trials.
    """
    common = ((f"{source}: scenario_text", config.scenario_text),)
    resolve_trial(str(base), common)
    for a, axis in enumerate(config.axes):
        texts: typing.Dict[str, str] = {}
        for j, value in enumerate(axis.values):
            where = f"{source}: axes[{a}].values[{j}]"
            resolve_trial(str(base), common + ((where, value.scenario_text),))
            key = value.scenario_text.strip()
            if key in texts:
                raise ScenarioError(source, f"axes[{a}].values[{j}].scenario_text",
                                    f"the same as value {texts[key]!r}: the trials would repeat")
            texts[key] = value.name
    base_text = base.read_text(encoding="utf-8")
    trials: typing.List[TrialSpec] = []
    combos = itertools.product(*[list(enumerate(axis.values)) for axis in config.axes])
    for index, combo in enumerate(combos):
        labels = {axis.name: value.name for axis, (_, value) in zip(config.axes, combo)}
        overrides = common + tuple(
            (f"{source}: axes[{a}].values[{j}] ({axis.name}={value.name})", value.scenario_text)
            for a, (axis, (j, value)) in enumerate(zip(config.axes, combo)))
        tid = trial_id(base_text, [text for _, text in overrides])
        trials.append(TrialSpec(tid, index, labels, str(base), overrides,
                                str(out_dir / TRIALS_DIR / tid)))
    return trials


# --------------------------------------------------------------------------- the results log
def read_results(out_dir: Path) -> typing.Dict[str, dict]:
    """Records of results.jsonl by trial id, the latest winning (a --retry-failed rerun); a
    torn last line (a kill mid-write) is skipped."""
    records: typing.Dict[str, dict] = {}
    path = Path(out_dir) / RESULTS
    if not path.is_file():
        return records
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(record, dict) and "id" in record:
            records[record["id"]] = record
    return records


class ResultsLog:
    """Appends one JSON line per finished trial; only the sweep's driver process writes."""

    def __init__(self, out_dir: Path):
        self.path = Path(out_dir) / RESULTS
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._repair_torn_tail()

    def _repair_torn_tail(self) -> None:
        if self.path.is_file() and self.path.stat().st_size:
            data = self.path.read_bytes()
            if not data.endswith(b"\n"):
                self.path.write_bytes(data[: data.rfind(b"\n") + 1])

    def append(self, record: dict) -> None:
        with self.path.open("a", encoding="utf-8") as handle:
            handle.write(json.dumps(record, sort_keys=True) + "\n")
            handle.flush()
            os.fsync(handle.fileno())


def pending_trials(sweep: Sweep, out_dir: Path, log: ResultsLog,
                   retry_failed: bool = False) -> typing.List[TrialSpec]:
    """Trials still to run; finished ones found only as trial.json are logged now."""
    done = read_results(out_dir)
    todo = []
    for spec in sweep.trials:
        record = done.get(spec.trial_id)
        if record is None:
            recovered = Path(spec.out_dir) / TRIAL_JSON
            if recovered.is_file():
                try:
                    record = json.loads(recovered.read_text(encoding="utf-8"))
                    log.append(record)
                except json.JSONDecodeError:
                    record = None
        if record is not None and not (retry_failed and record.get("status") != "ok"):
            continue
        todo.append(spec)
    return todo


def write_sweep_json(sweep: Sweep, out_dir: Path) -> Path:
    data = {"source": sweep.source, "config": dc.asdict(sweep.config),
            "axes": [axis.name for axis in sweep.config.axes],
            "trials": [spec.to_json() for spec in sweep.trials]}
    return write_text_atomic(Path(out_dir) / SWEEP_JSON, json.dumps(data, indent=2) + "\n")


# --------------------------------------------------------------------------- one trial
def failed_record(spec: TrialSpec, error: str, wall_time_s: float = 0.0) -> dict:
    """The record of a trial that produced no episode result (crash, timeout, bad input)."""
    return {"id": spec.trial_id, "index": spec.index, "labels": dict(spec.labels),
            "status": "failed", "error": error, "wall_time_s": round(wall_time_s, 3),
            "finished_at": time.time()}


def run_trial(spec: TrialSpec) -> dict:
    """Run one trial's episode and report in its directory; never raises."""
    from evaluation.run_report import write_run_report  # evaluation imports systems, not back
    from systems.episode import run_episode
    from systems.layout import resolve_layout

    started = time.perf_counter()
    out = Path(spec.out_dir)
    if out.exists():  # a trial cut off by a kill: start it afresh
        shutil.rmtree(out)
    try:
        scenario = resolve_trial(spec.base, spec.overrides)
        layout = resolve_layout(scenario, spec.base)
        result = run_episode(scenario, out, source=spec.base, layout=layout)
        record = {"id": spec.trial_id, "index": spec.index, "labels": dict(spec.labels),
                  "status": result.status, "error": result.error,
                  "sim_time_s": round(result.sim_time_s, 3),
                  "episode_wall_time_s": round(result.wall_time_s, 3),
                  "build_time_s": round(result.build_time_s, 3)}
        metrics = json.loads((out / "metrics.json").read_text(encoding="utf-8"))
        if isinstance(metrics.get("goal"), dict):
            record["goal"] = metrics["goal"]
        try:
            write_run_report(out)
        except Exception as error:  # the trial's numbers stand without its page
            record["report_error"] = f"{type(error).__name__}: {error}"
    except Exception as error:
        record = failed_record(spec, f"{type(error).__name__}: {error}")
        record["traceback"] = traceback.format_exc(limit=6)
    record["wall_time_s"] = round(time.perf_counter() - started, 3)
    record["finished_at"] = time.time()
    record["pid"] = os.getpid()
    write_text_atomic(out / TRIAL_JSON, json.dumps(record, sort_keys=True) + "\n")
    return record
