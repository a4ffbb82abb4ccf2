"""Statistics for comparing reinforcement-learning runs, after Agarwal et al. (2021).

Pure functions over numpy arrays; every random draw comes from an explicit Generator. Bad
input raises ``ValueError`` with a one-line message naming the function.
"""

from rvq.stats.aggregate import iqm, median_iqr
from rvq.stats.bootstrap import MIN_INTERVAL_SEEDS, bootstrap_ci, resample_indices
from rvq.stats.comparison import probability_of_improvement
from rvq.stats.curves import curve_band
from rvq.stats.proportions import wilson_interval

__all__ = [
    "MIN_INTERVAL_SEEDS",
    "bootstrap_ci",
    "curve_band",
    "iqm",
    "median_iqr",
    "probability_of_improvement",
    "resample_indices",
    "wilson_interval",
]
