"""Sweeps: configurations x seeds as resumable jobs on serial / process / ray backends.

A :class:`SweepSpec` (usually read from TOML) lists configurations and a seed count;
:func:`run_sweep` runs each (configuration, seed) job once, writing one JSON record per job,
and picks up where it stopped when called again. :func:`load_results`, :func:`summarise` and
:func:`plot_summary` read the records back. How job seeds are derived: :mod:`rvq.sweep.jobs`.
"""

from rvq.sweep.jobs import Job, job_id, job_seed
from rvq.sweep.runner import BACKENDS, SweepOutcome, run_sweep
from rvq.sweep.spec import SweepSpec, Validator
from rvq.sweep.summary import load_results, plot_summary, summarise, swept_parameters

__all__ = [
    "BACKENDS",
    "Job",
    "SweepOutcome",
    "SweepSpec",
    "Validator",
    "job_id",
    "job_seed",
    "load_results",
    "plot_summary",
    "run_sweep",
    "summarise",
    "swept_parameters",
]
