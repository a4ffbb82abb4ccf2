"""How often the report's verdict rule decides a claim between two identical agents.

Two identical configurations on different seeds differ by chance alone, so a sound rule
should call "A does better than B" reproduced, or not reproduced, no more often than its
interval errs. :func:`simulate` draws ``seeds`` outcomes for A and as many for B from one
distribution, ``repetitions`` times, and judges each pair with the report's own functions
(:func:`rvq.report.verdicts.fewer` for steps, :func:`~rvq.report.verdicts.higher` for 0/1
successes, on their bootstrap seed, as the report calls them); :func:`judge_pairs` does
the same for pairs of real runs. Each rate comes with its 95% Wilson interval over the
repetitions.

    python -m rvq.report.false_positives [--repetitions 2000] [--seeds 6 20] [--runs DIR]

prints the table of docs/reproduction.md ("How a claim is judged"). ``--runs DIR`` adds
rows from ``rvq train navigation`` folders under DIR that differ only in their base seed:
sorted by name and taken two at a time, each pair's final plain greedy steps judged by
``fewer`` on its first ``seeds`` seeds (the first k seeds of a run are a k-seed run's).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rvq.config import load_toml
from rvq.errors import ConfigError, RvqError
from rvq.report.verdicts import NOT_REPRODUCED, REPRODUCED, Verdict, fewer, higher
from rvq.stats import wilson_interval

Draw = Callable[[np.random.Generator, int], list]
"""``draw(rng, seeds)``: one agent's per-seed outcomes."""


def _normal_steps(rng: np.random.Generator, n: int) -> list:
    return list(rng.normal(50.0, 5.0, n))


def _steps_some_failed(rng: np.random.Generator, n: int) -> list:
    steps, failed = rng.normal(50.0, 5.0, n), rng.random(n) < 0.2
    return [None if f else float(s) for s, f in zip(steps, failed)]


def _successes(p: float) -> Draw:
    def draw(rng: np.random.Generator, n: int) -> list:
        return [float(u < p) for u in rng.random(n)]
    return draw


CASES: dict[str, tuple[Draw, Callable[..., Verdict]]] = {
    "steps, normal (mean 50, sd 5), fewer": (_normal_steps, fewer),
    "steps, 20% of seeds failed (None), fewer": (_steps_some_failed, fewer),
    "0/1 success, p = 0.8 for both, higher": (_successes(0.8), higher),
    "0/1 success, p = 0.5 for both, higher": (_successes(0.5), higher),
}
"""The outcomes of two identical agents, and the verdict function the report judges them with."""


@dataclass(frozen=True)
class Rates:
    reproduced: int
    not_reproduced: int
    repetitions: int

    def rate(self, verdict: str) -> float:
        return (self.reproduced if verdict == REPRODUCED else self.not_reproduced) / self.repetitions

    def interval(self, verdict: str) -> tuple[float, float]:
        """The 95% Wilson interval of the rate of ``verdict``."""
        count = self.reproduced if verdict == REPRODUCED else self.not_reproduced
        return wilson_interval(count, self.repetitions)

    def text(self, verdict: str) -> str:
        low, high = self.interval(verdict)
        return f"{100 * self.rate(verdict):.1f}% [{100 * low:.1f}, {100 * high:.1f}]"


def judge_pairs(pairs: Iterable[tuple[Sequence, Sequence]], verdict: Callable[..., Verdict]) -> Rates:
    """How many of the ``(a, b)`` pairs ``verdict(a, b)`` calls reproduced, and not reproduced."""
    said = [verdict(a, b).verdict for a, b in pairs]
    if not said:
        raise ConfigError("false positives: no pair of runs to judge")
    return Rates(said.count(REPRODUCED), said.count(NOT_REPRODUCED), len(said))


def simulate(draw: Draw, verdict: Callable[..., Verdict], seeds: int, repetitions: int, *, seed: int = 0) -> Rates:
    """``repetitions`` pairs of identical agents of ``seeds`` seeds each, judged by ``verdict``.

    The draws come from ``numpy.random.default_rng(seed)``, A's then B's, pair after pair, so
    fewer repetitions judge the first pairs of more.
    """
    rng = np.random.default_rng(seed)
    return judge_pairs(((draw(rng, seeds), draw(rng, seeds)) for _ in range(repetitions)), verdict)


def run_pairs(root: Path, seeds: int) -> list[tuple[list, list]]:
    """Pairs of the first ``seeds`` seeds' final plain greedy steps, from the run folders under ``root``."""
    folders = sorted(p.parent for p in root.glob("*/summary.json"))
    if len(folders) < 2:
        raise ConfigError(f"--runs {root}: needs at least two 'rvq train navigation' folders, found {len(folders)}")
    configs = []
    for folder in folders:
        config = load_toml(folder / "config.toml")
        config.pop("base_seed", None)
        configs.append(config)
        if config != configs[0]:
            raise ConfigError(f"--runs {root}: {folder.name} differs from {folders[0].name} in more than its base seed")
    steps = []
    for folder in folders:
        per_seed = json.loads((folder / "summary.json").read_text())["final_per_seed"]["greedy_steps"]
        if len(per_seed) < seeds:
            raise ConfigError(f"--runs {root}: {folder.name} has {len(per_seed)} seeds, fewer than {seeds}")
        steps.append(per_seed[:seeds])
    return list(zip(steps[0:-1:2], steps[1::2]))


HEADER = ["outcomes of two identical agents", "seeds each", "repetitions", '"reproduced" [95% CI]',
          '"not reproduced" [95% CI]']


def row(name: str, seeds: int, rates: Rates) -> list[str]:
    return [name, str(seeds), str(rates.repetitions), rates.text(REPRODUCED), rates.text(NOT_REPRODUCED)]


def table(rows: Sequence[Sequence[str]]) -> str:
    """The rows as a Markdown table."""
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m rvq.report.false_positives",
                                     description="How often the report's verdict rule decides between identical agents.")
    parser.add_argument("--repetitions", type=int, default=2000, help="pairs judged per row (default 2000)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[6, 20], help="seeds per agent (default 6 20)")
    parser.add_argument("--runs", type=Path, help="a folder of 'rvq train navigation' runs that differ in base seed")
    args = parser.parse_args(argv)
    try:
        if args.repetitions < 1 or min(args.seeds) < 1:
            raise ConfigError("--repetitions and --seeds must be positive")
        runs = {n: run_pairs(args.runs, n) for n in args.seeds} if args.runs is not None else {}
        rows = [row(name, n, simulate(draw, verdict, n, args.repetitions, seed=k))
                for k, (name, (draw, verdict)) in enumerate(CASES.items()) for n in args.seeds]
        rows += [row("`rvq train navigation` runs, plain greedy steps, fewer", n, judge_pairs(pairs, fewer))
                 for n, pairs in runs.items()]
    except RvqError as exc:
        print(f"rvq: error: {exc}", file=sys.stderr)
        return 2
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
