"""Trial sweeps, metrics aggregation and reports, computed from run directories."""

from evaluation.report import write_report, write_sweep_report
from evaluation.run_report import write_run_report

__all__ = ["write_report", "write_run_report", "write_sweep_report"]
