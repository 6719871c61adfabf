"""Trial sweeps, metrics aggregation and reports, computed from run directories."""

from evaluation.run_report import write_run_report

__all__ = ["write_run_report"]
