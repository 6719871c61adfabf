"""The same sweep on Ray: a local one-CPU Ray bound to 127.0.0.1 runs the trials and records them."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from evaluation.executors import run_sweep
from evaluation.sweep import RESULTS, load_sweep

ray = pytest.importorskip("ray", reason="the optional `ray` extra (make test installs it)")

from tests.conftest import REPO  # noqa: E402

SMOKE = REPO / "scenarios" / "smoke.yaml"


def test_ray_executor_runs_and_resumes(tmp_path: Path) -> None:
    path = tmp_path / "sweep.yaml"
    path.write_text(f"""base: {SMOKE}
scenario_text: "{{simulation_duration: 0.2, cameras: {{}}}}"
axes:
  - name: layout
    values:
      - {{name: "1", scenario_text: "{{random_seed: 1}}"}}
      - {{name: bad, scenario_text: "{{objects: [{{category: boxx, surface: table}}]}}"}}
""")
    out = tmp_path / "out"
    sweep = load_sweep(path, out)
    seen: list[str] = []
    summary = run_sweep(sweep, out, executor="ray", workers=1,
                        on_done=lambda spec, record: seen.append(record["status"]))
    assert summary.ran == 2 and summary.failed == 1 and sorted(seen) == ["failed", "ok"]
    assert not ray.is_initialized()  # the local Ray it started is shut down again
    records = [json.loads(line) for line in (out / RESULTS).read_text().splitlines()]
    by_label = {r["labels"]["layout"]: r for r in records}
    assert by_label["1"]["status"] == "ok" and by_label["1"]["sim_time_s"] == pytest.approx(0.2)
    assert "unknown category 'boxx'" in by_label["bad"]["error"]
    assert (Path(sweep.trials[0].out_dir) / "metrics.json").is_file()
    again = run_sweep(load_sweep(path, out), out, executor="ray", workers=1)
    assert again.ran == 0 and again.skipped == 2
