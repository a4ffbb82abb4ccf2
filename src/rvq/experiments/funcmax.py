"""Function maximisation (Section III): the SRRV unit against SRV and random search.

A lone unit proposes x in [low, high], receives y(x) = x sin(1 / (eta x)) and must end
with its mean at the global maximiser. The function has many local maxima, the trap the
SRRV unit's record of the best trial is meant to escape.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from rvq.config import check_budget, check_finite, check_run_steps, check_positive, check_seed, check_unit_interval, task_config, to_dict
from rvq.errors import ConfigError
from rvq.files import write_json_atomic
from rvq.runs.seeding import run_generator
from rvq.units import SRRVState, map_reward, srrv_sigma, srrv_update, srv_sigma


MAX_HIGH = 1000.0
"""The largest right end of the domain: the global maximiser is refined to 1e-12 (golden-section search),
and float64's spacing exceeds that a little above 4096, where the search would never end."""
MAX_FREQUENCY = 1e6
"""The largest 1 / (eta low), the function's angular frequency at the domain's left end: beyond it the peaks
near low are finer than the grid that brackets the maximiser, and 1 / (eta x) overflows as eta nears 0."""


@task_config("funcmax")
@dataclass(frozen=True)
class FuncMaxConfig:
    """One function-maximisation run: an agent, a function, a budget of evaluations, seeds."""

    agent: Literal["srrv", "srv", "random"] = "srrv"
    """The searcher: the SRRV unit, Gullapalli's SRV unit, or uniform random search."""
    eta: float = 0.2
    """eta of y(x) = x sin(1 / (eta x)); the paper uses the function without fixing eta."""
    low: float = 0.1
    """Left end of the domain (the function oscillates without bound near 0)."""
    high: float = 1.0
    """Right end of the domain, at most MAX_HIGH."""
    evals: int = 500
    """Function evaluations per seed."""
    seeds: int = 100
    """Independent runs."""
    base_seed: int = 0
    """Run i draws from SeedSequence(base_seed, spawn_key=(i,))."""
    tolerance: float = 1e-3
    """Success: the final mean lies within this distance of the global maximiser."""
    srrv_alpha: float = 0.05
    """SRRV convergence rate (Phase 1 and 2: v grows by alpha |r - r_max|); chosen on base seed 1000, see docs/reproduction.md."""
    srrv_beta: float = 1.0
    """SRRV divergence rate (Phase 1: v shrinks by beta |x - mu| / half-width)."""
    srrv_v_init: float = 0.0
    """Initial v; sigma = 1 / (1 + exp(v)) times the half-width of the domain."""
    srv_alpha: float = 0.1
    """SRV mean learning rate, eq. (6)."""
    srv_beta: float = 0.1
    """SRV predicted-reinforcement learning rate, eq. (8)."""
    srv_sigma_min: float = 0.01
    """SRV floor on sigma = 1 - r_hat, which eq. (7) divides by: above 0."""

    def __post_init__(self) -> None:
        check_positive("eta", self.eta)
        if not (math.isfinite(self.low) and math.isfinite(self.high) and 0 < self.low < self.high):
            raise ConfigError(f"domain must satisfy 0 < low < high, got low={self.low}, high={self.high}")
        if self.high > MAX_HIGH:
            raise ConfigError(f"high = {self.high:g} is more than {MAX_HIGH:g} (MAX_HIGH): set high to {MAX_HIGH:g} or less")
        if not self.eta * self.low >= 1.0 / MAX_FREQUENCY:
            raise ConfigError(f"eta x low = {self.eta * self.low:g} is below {1.0 / MAX_FREQUENCY:g} (1 / MAX_FREQUENCY): "
                              f"y(x) = x sin(1 / (eta x)) oscillates too fast to maximise; set eta or low larger")
        if self.evals < 1:
            raise ConfigError(f"evals must be at least 1, got {self.evals}")
        if self.seeds < 1:
            raise ConfigError(f"seeds must be at least 1, got {self.seeds}")
        check_positive("tolerance", self.tolerance)
        check_positive("srrv_alpha", self.srrv_alpha)
        check_positive("srrv_beta", self.srrv_beta)
        check_positive("srv_alpha", self.srv_alpha)
        check_positive("srv_beta", self.srv_beta)
        check_unit_interval("srv_sigma_min", self.srv_sigma_min, open_left=True)  # eq. (7) divides by sigma
        check_finite("srrv_v_init", self.srrv_v_init)
        check_seed("base_seed", self.base_seed)
        # every seed keeps its mean after each evaluation: seeds x evals float64s
        check_budget(self.seeds, self.evals, bytes_per_episode=16, bytes_per_seed=1_000)
        check_run_steps(self.seeds, self.evals, 1)


def objective(x: float, eta: float) -> float:
    """y(x) = x sin(1 / (eta x))."""
    return x * math.sin(1.0 / (eta * x))


def global_maximiser(eta: float, low: float, high: float, grid: int = 200_001) -> tuple[float, float]:
    """The global maximiser of y on [low, high] and its value, found numerically.

    A dense grid brackets the best peak; golden-section search then refines it to ~1e-12.
    """
    xs = np.linspace(low, high, grid)
    ys = xs * np.sin(1.0 / (eta * xs))
    i = int(np.argmax(ys))
    a, b = xs[max(i - 1, 0)], xs[min(i + 1, grid - 1)]
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    while b - a > 1e-12:
        c, d = b - ratio * (b - a), a + ratio * (b - a)
        if objective(c, eta) >= objective(d, eta):
            b = d
        else:
            a = c
    x = 0.5 * (a + b)
    return x, objective(x, eta)


def _reward_range(eta: float, low: float, high: float) -> tuple[float, float]:
    xs = np.linspace(low, high, 20_001)
    ys = xs * np.sin(1.0 / (eta * xs))
    return float(ys.min()), float(ys.max())


def search_srrv(cfg: FuncMaxConfig, rng: np.random.Generator) -> np.ndarray:
    """One SRRV run; returns the mean after each evaluation (the recorded best x)."""
    half = 0.5 * (cfg.high - cfg.low)
    state = SRRVState(mu=0.5 * (cfg.low + cfg.high), r_max=-math.inf, v=cfg.srrv_v_init)
    means = np.empty(cfg.evals)
    for t in range(cfg.evals):
        sigma = srrv_sigma(state.v) * half
        x = min(cfg.high, max(cfg.low, state.mu + sigma * float(rng.standard_normal())))
        # distances enter eq. (16)'s divergence term in units of the half-width, like sigma
        scaled = SRRVState(state.mu / half, state.r_max, state.v)
        new = srrv_update(scaled, x / half, objective(x, cfg.eta), cfg.srrv_alpha, cfg.srrv_beta)
        state = SRRVState(new.mu * half, new.r_max, new.v)
        means[t] = state.mu
    return means


def search_srv(cfg: FuncMaxConfig, rng: np.random.Generator) -> np.ndarray:
    """One SRV run (eqs. 3-8 with the constant input x = [1]); returns the mean after each evaluation."""
    half = 0.5 * (cfg.high - cfg.low)
    r_low, r_high = _reward_range(cfg.eta, cfg.low, cfg.high)
    mu, r_hat = 0.5 * (cfg.low + cfg.high), 0.0
    means = np.empty(cfg.evals)
    for t in range(cfg.evals):
        sigma = srv_sigma(r_hat, cfg.srv_sigma_min)
        a = min(cfg.high, max(cfg.low, mu + sigma * half * float(rng.standard_normal())))
        r = map_reward(objective(a, cfg.eta), r_low, r_high)
        mu += cfg.srv_alpha * (r - r_hat) * (a - mu) / sigma  # eqs. (6)-(7), in units of the half-width
        mu = min(cfg.high, max(cfg.low, mu))
        r_hat = min(1.0, max(0.0, r_hat + cfg.srv_beta * (r - r_hat)))  # eq. (8)
        means[t] = mu
    return means


def search_random(cfg: FuncMaxConfig, rng: np.random.Generator) -> np.ndarray:
    """Uniform random search; its "mean" is the best point seen so far."""
    xs = rng.uniform(cfg.low, cfg.high, cfg.evals)
    ys = xs * np.sin(1.0 / (cfg.eta * xs))
    best = np.maximum.accumulate(ys)
    best_index = np.zeros(cfg.evals, dtype=np.int64)
    for t in range(1, cfg.evals):
        best_index[t] = t if ys[t] > best[t - 1] else best_index[t - 1]
    return xs[best_index]


SEARCHERS = {"srrv": search_srrv, "srv": search_srv, "random": search_random}


@dataclass(frozen=True)
class FuncMaxResult:
    config: FuncMaxConfig
    maximiser: float
    maximum: float
    means: np.ndarray  # (seeds, evals): each seed's mean after each evaluation

    @property
    def success_curve(self) -> np.ndarray:
        return (np.abs(self.means - self.maximiser) <= self.config.tolerance).mean(axis=0)

    def summary(self) -> dict:
        final = self.means[:, -1]
        curve = self.success_curve
        return {
            "experiment": "funcmax",
            "agent": self.config.agent,
            "eta": self.config.eta,
            "evals": self.config.evals,
            "seeds": self.config.seeds,
            "success_rate": float(curve[-1]),
            "successes": int(round(curve[-1] * self.config.seeds)),
            "maximiser": self.maximiser,
            "maximum": self.maximum,
            "tolerance": self.config.tolerance,
            "final_mean_median": float(np.median(final)),
            "final_error_median": float(np.median(np.abs(final - self.maximiser))),
            "success_rate_at": {str(n): float(curve[n - 1]) for n in (50, 100, 200, 300, 400, 500) if n <= self.config.evals},
            "config": to_dict(self.config),
        }


def run(cfg: FuncMaxConfig) -> FuncMaxResult:
    search = SEARCHERS[cfg.agent]
    means = np.stack([search(cfg, run_generator(cfg.base_seed, i)) for i in range(cfg.seeds)])
    x_star, y_star = global_maximiser(cfg.eta, cfg.low, cfg.high)
    return FuncMaxResult(cfg, x_star, y_star, means)


def plot(results: list[FuncMaxResult], path: Path) -> None:
    """The function with where each seed's mean ended, and success rate against evaluations."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    cfg = results[0].config
    xs = np.linspace(cfg.low, cfg.high, 4000)
    left.plot(xs, xs * np.sin(1.0 / (cfg.eta * xs)), color="0.3", lw=1)
    left.axvline(results[0].maximiser, color="0.6", ls=":", lw=1)
    markers = {"srrv": "o", "srv": "s", "random": "^"}
    for k, res in enumerate(results):
        final = res.means[:, -1]
        jitter = 0.04 * (k + 1)
        left.scatter(final, [objective(x, cfg.eta) + jitter for x in final], s=12, alpha=0.6,
                     marker=markers.get(res.config.agent, "o"), label=f"{res.config.agent} final means")
        right.plot(np.arange(1, res.config.evals + 1), res.success_curve, label=res.config.agent)
    left.set(xlabel="x", ylabel="y(x)", title=f"y = x sin(1/({cfg.eta:g} x))")
    left.legend(fontsize=8)
    right.set(xlabel="evaluations", ylabel=f"success rate (|mean - x*| <= {cfg.tolerance:g})", ylim=(-0.02, 1.02),
              title=f"{cfg.seeds} seeds")
    right.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write(results: list[FuncMaxResult], out: Path) -> dict:
    """summary.json (one agent: its summary; several: a list) and funcmax.png in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    summaries = [r.summary() for r in results]
    payload = summaries[0] if len(summaries) == 1 else {"experiment": "funcmax", "runs": summaries}
    write_json_atomic(out / "summary.json", payload)
    plot(results, out / "funcmax.png")
    return payload
