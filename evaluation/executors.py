"""Where trials run: local worker processes (default) or a Ray cluster.

Local workers are spawned, not forked (Drake and torch hold threads and GL state that a fork
does not carry safely), each with its own pipe, so the driver always knows which trial a
worker is on: a worker that dies (segfault, out of memory) or overruns the trial timeout is
recorded as a failed trial and replaced, and the sweep goes on. Workers exit on their own when
the driver dies, so a killed sweep leaves no orphans burning the cores.
"""

from __future__ import annotations

import fcntl
import json
import multiprocessing as mp
import os
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from evaluation.sweep import (
    ResultsLog, Sweep, TrialSpec, failed_record, pending_trials, run_trial, write_sweep_json,
)

OnStart = Callable[[TrialSpec], None]
OnDone = Callable[[TrialSpec, dict], None]
EXECUTORS = ("local", "ray")
READY = "ready"


def _exit_with_parent(parent_pid: int) -> None:
    while True:
        time.sleep(1.0)
        if os.getppid() != parent_pid:
            os._exit(3)


def _worker_main(conn: Connection, parent_pid: int, log_dir: str | None) -> None:
    """Run trials sent over ``conn`` until told to stop or the driver goes away.

    Its output (Drake's and the trials' logs, a crash's last words) goes to
    ``log_dir/worker-PID.log`` so the driver's console keeps only the progress. The heavy
    imports happen before the worker says it is ready, so a trial's timeout measures the
    trial, not Python starting up.
    """
    threading.Thread(target=_exit_with_parent, args=(parent_pid,), daemon=True).start()
    if log_dir:
        Path(log_dir).mkdir(parents=True, exist_ok=True)
        log = os.open(Path(log_dir) / f"worker-{os.getpid()}.log",
                      os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        os.dup2(log, 1)
        os.dup2(log, 2)
        os.close(log)
    import evaluation.run_report  # noqa: F401
    import systems.episode  # noqa: F401

    conn.send(READY)
    while True:
        try:
            spec = conn.recv()
        except (EOFError, OSError):
            return
        if spec is None:
            return
        record = run_trial(spec)
        try:
            conn.send(record)
        except (BrokenPipeError, OSError):
            return


class _Worker:
    def __init__(self, context: Any, log_dir: str | None = None):
        self.conn, child = context.Pipe()
        self.process = context.Process(target=_worker_main,
                                       args=(child, os.getpid(), log_dir), daemon=True)
        self.process.start()
        child.close()
        self.ready = False
        self.spec: TrialSpec | None = None
        self.started = 0.0

    def assign(self, spec: TrialSpec) -> None:
        self.spec, self.started = spec, time.monotonic()
        self.conn.send(spec)

    def stop(self, kill: bool = False) -> None:
        if kill:
            self.process.kill()
        else:
            try:
                self.conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        self.process.join(timeout=10)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()
        self.conn.close()


def run_local(specs: Sequence[TrialSpec], workers: int, on_start: OnStart, on_done: OnDone,
              timeout_s: float = 0.0, log_dir: Path | None = None) -> None:
    """Run ``specs`` on ``workers`` spawned processes, calling back as trials start and end;
    the workers' output goes to files in ``log_dir`` (None: the driver's stderr)."""
    logs = str(log_dir) if log_dir is not None else None
    context = mp.get_context("spawn")
    queue = list(specs)[::-1]
    if not queue:
        return
    pool = [_Worker(context, logs) for _ in range(max(1, min(workers, len(queue))))]
    try:
        while queue or any(w.spec is not None for w in pool):
            for worker in pool:
                if worker.ready and worker.spec is None and queue:
                    spec = queue.pop()
                    on_start(spec)
                    worker.assign(spec)
            ready = wait([w.conn for w in pool] + [w.process.sentinel for w in pool], timeout=1.0)
            for k, worker in enumerate(pool):
                if worker.spec is None and worker.ready and not worker.process.is_alive():
                    worker.stop(kill=True)  # died idle: replace it, nothing to record
                    pool[k] = _Worker(context, logs)
                    continue
                if not worker.ready:
                    if worker.conn in ready:
                        try:
                            worker.ready = worker.conn.recv() == READY
                        except (EOFError, OSError):
                            pass
                    if not worker.ready and not worker.process.is_alive():
                        raise RuntimeError(f"a sweep worker died while starting (exit code "
                                           f"{worker.process.exitcode})")
                    continue
                spec = worker.spec
                if spec is None:
                    continue
                elapsed = time.monotonic() - worker.started
                if worker.conn in ready:
                    try:
                        record = worker.conn.recv()
                    except (EOFError, OSError):
                        record = None
                    if record is not None:
                        worker.spec = None
                        on_done(spec, record)
                        continue
                if worker.process.sentinel in ready or not worker.process.is_alive():
                    worker.process.join(timeout=5)  # reap it, so that exitcode is known
                    code = worker.process.exitcode
                    reason = f"worker process died (exit code {code})"
                    if logs is not None:
                        reason += f"; its output: logs/worker-{worker.process.pid}.log"
                elif timeout_s > 0 and elapsed > timeout_s:
                    reason = f"timed out after {timeout_s:g} s (worker stopped)"
                else:
                    continue
                worker.stop(kill=True)
                on_done(spec, failed_record(spec, reason, elapsed))
                pool[k] = _Worker(context, logs)
    finally:
        for worker in pool:
            worker.stop(kill=worker.spec is not None)


def run_ray(specs: Sequence[TrialSpec], on_start: OnStart, on_done: OnDone, *,
            address: str | None = None, workers: int = 1, timeout_s: float = 0.0) -> None:
    """Run ``specs`` as Ray tasks: on the cluster at ``address``, or a local one (127.0.0.1).

    The trial directories are written by the Ray workers, so on a cluster the output
    directory must be on a file system every node shares.
    """
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=max(1, workers), include_dashboard=False, log_to_driver=False,
                     _node_ip_address="127.0.0.1")
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(run_trial)
        # Submit no more than the cluster can run at once, so a task starts when submitted
        # (the timeout and the start events then mean what they say).
        capacity = max(1, int(ray.cluster_resources().get("CPU", 1)))
        queue = list(specs)[::-1]
        running: dict[Any, tuple[TrialSpec, float]] = {}
        while queue or running:
            while queue and len(running) < capacity:
                spec = queue.pop()
                on_start(spec)
                running[remote.remote(spec)] = (spec, time.monotonic())
            done, _ = ray.wait(list(running), num_returns=1, timeout=1.0)
            for ref in done:
                spec, t0 = running.pop(ref)
                try:
                    record = ray.get(ref)
                except Exception as error:  # the worker died or the task raised
                    first = (str(error).splitlines() or [""])[0]
                    record = failed_record(spec, f"ray task failed: {type(error).__name__}: "
                                           f"{first}", time.monotonic() - t0)
                on_done(spec, record)
            now = time.monotonic()
            for ref, (spec, t0) in list(running.items()):
                if timeout_s > 0 and now - t0 > timeout_s:
                    ray.cancel(ref, force=True)
                    running.pop(ref)
                    on_done(spec, failed_record(spec, f"timed out after {timeout_s:g} s",
                                                now - t0))
    finally:
        if started_here:
            ray.shutdown()


# --------------------------------------------------------------------------- the driver
@dataclass
class SweepRun:
    """What one invocation of a sweep did (the results log holds every trial ever run)."""

    trials: int
    skipped: int  # finished before this invocation
    ran: int = 0
    failed: int = 0
    wall_time_s: float = 0.0


class SweepLocked(RuntimeError):
    """Another live sweep process is writing the same output directory."""


def _lock(out_dir: Path):
    handle = (out_dir / ".sweep.lock").open("w")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.close()
        raise SweepLocked(f"{out_dir}: another sweep is writing this directory") from None
    return handle


def run_sweep(sweep: Sweep, out_dir: Path, *, executor: str = "local", workers: int = 1,
              address: str | None = None, retry_failed: bool = False, limit: int = 0,
              only: dict[str, set[str]] | None = None,
              on_start: OnStart | None = None, on_done: OnDone | None = None,
              on_skip: Callable[[int], None] | None = None) -> SweepRun:
    """Run the sweep's unfinished trials (those whose labels match ``only``, axis -> values;
    the first ``limit`` of them when > 0), appending each record to results.jsonl;
    ``on_skip`` hears how many were finished before."""
    if executor not in EXECUTORS:
        raise ValueError(f"unknown executor {executor!r} (expected {' or '.join(EXECUTORS)})")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    lock = _lock(out_dir)
    try:
        write_sweep_json(sweep, out_dir)
        log = ResultsLog(out_dir)
        todo = pending_trials(sweep, out_dir, log, retry_failed)
        summary = SweepRun(trials=len(sweep.trials), skipped=len(sweep.trials) - len(todo))
        if on_skip is not None and summary.skipped:
            on_skip(summary.skipped)
        if only:
            todo = [t for t in todo if all(t.labels.get(a) in v for a, v in only.items())]
        if limit > 0:
            todo = todo[:limit]
        events = (out_dir / "sweep_events.jsonl").open("a", encoding="utf-8")

        def event(kind: str, **fields: Any) -> None:
            events.write(json.dumps({"event": kind, "time": time.time(), **fields}) + "\n")
            events.flush()

        def started(spec: TrialSpec) -> None:
            event("trial_start", id=spec.trial_id, labels=spec.labels)
            if on_start is not None:
                on_start(spec)

        def finished(spec: TrialSpec, record: dict) -> None:
            log.append(record)
            summary.ran += 1
            summary.failed += record.get("status") != "ok"
            event("trial_end", id=spec.trial_id, status=record.get("status"))
            if on_done is not None:
                on_done(spec, record)

        t0 = time.monotonic()
        event("sweep_start", pid=os.getpid(), executor=executor, workers=workers,
              trials=summary.trials, todo=len(todo))
        try:
            timeout = sweep.config.trial_timeout_s
            if not todo:
                pass  # nothing left: start no workers (nor a Ray cluster)
            elif executor == "ray":
                run_ray(todo, started, finished, address=address, workers=workers,
                        timeout_s=timeout)
            else:
                run_local(todo, workers, started, finished, timeout_s=timeout,
                          log_dir=out_dir / "logs")
        finally:
            summary.wall_time_s = time.monotonic() - t0
            event("sweep_end", ran=summary.ran, failed=summary.failed,
                  wall_time_s=summary.wall_time_s)
            events.close()
        return summary
    finally:
        lock.close()
