"""The section of ``rvq reproduce``'s report that puts rvq beside SAC, TD3 and PPO.

It reads output folders of ``rvq baseline`` that already exist (``rvq reproduce --baselines
DIR``) and never trains one, so it needs neither torch nor Stable-Baselines3; without such
folders it says plainly that no baseline was run and how to run them. Each row's figures come
from the folder's own files (:mod:`rvq.report.env_steps`), the same way for rvq's runs
and the baselines', so the columns compare on one yardstick: training environment steps.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rvq.config import load_toml
from rvq.errors import ConfigError
from rvq.report.env_steps import SUCCESS_FRACTION, from_output_folder
from rvq.report.plots import learning_curves, ratio_key, read_summary, run_kind, run_label
from rvq.runs.outputs import read_timing

HOW_TO = """\
pip install torch --index-url https://download.pytorch.org/whl/cpu   # a CPU torch first (docs/baselines.md)
pip install -e '.[baselines]'   # from a checkout of rvq, which is not on the package index
for algo in sac td3 ppo; do
  rvq baseline navigation --algo $algo --seeds 3 --steps 30000 --eval-every 1000 --out baselines/navigation-$algo
  rvq baseline bar --algo $algo --seeds 3 --steps 10000 --eval-every 1000 --out baselines/bar-$algo
done
rvq reproduce --baselines baselines   # or --run-baselines: small budgets, trained by this command"""

TASKS = ("navigation", "bar")

HEADER = ["run", "folder", "seeds", "training env steps (median)",
          f"env steps to greedy success of {SUCCESS_FRACTION:.0%} of seeds: first / held",
          "first greedy success, env steps (median)", "final greedy success", "final path (or steps) / optimum",
          "wall clock (s)"]


def find_baselines(root: Path) -> dict[str, list[Path]]:
    """The output folders of ``rvq baseline`` under ``root``, by task; ``rvq train``'s are skipped."""
    if not root.is_dir():
        raise ConfigError(f"--baselines {root}: no such folder")
    found: dict[str, list[Path]] = {}
    for summary_file in sorted(root.rglob("summary.json")):
        folder = summary_file.parent
        summary = read_summary(folder)
        if run_kind(folder, summary) == "baseline":
            found.setdefault(summary["experiment"], []).append(folder)
    if not found:
        raise ConfigError(f"--baselines {root}: no output folder of 'rvq baseline' in it (a summary.json with \"algo\")")
    return found


def section(out: Path, rvq_runs: dict[str, dict[str, dict]], baselines: Path | None, command: str) -> list:
    """Report blocks: per task, this report's rvq runs and the baseline folders, side by side.

    ``rvq_runs`` maps a task to ``{name: summary}`` of this report's runs (each with its
    ``folder``); ``command`` is the ``rvq reproduce`` command line that made them.
    """
    blocks: list = [("h2", "rvq against deep RL baselines (Stable-Baselines3 SAC, TD3, PPO)")]
    if baselines is None:
        return blocks + [
            ("p", "**Not run**: this report measured no deep RL baseline (`rvq reproduce` never needs torch), so "
                  "there is no baseline number here. To put SAC, TD3 and PPO beside this report's rvq runs on "
                  "the same tasks and metrics, install the extra, train them, and point the report at their "
                  "folders:"),
            ("pre", HOW_TO),
        ]
    found = find_baselines(baselines)
    blocks.append(("p", f"The baselines are the `rvq baseline` folders under `{baselines}`, read as they are: "
                        "their numbers were measured when and where those folders were made (versions in each "
                        "row's folder), not by this run. Environment steps count training steps only (never "
                        "evaluation); rvq's are the cumulative steps of its training episodes up to each "
                        "checkpoint, the median over seeds. Wall clock: rvq's is the whole run on the worker "
                        "processes shown (the first run on the fast engine includes compiling or loading its "
                        "kernels), a baseline's the sum of its seeds' seconds (training and evaluations). "
                        "Greedy success is one deterministic episode per seed and checkpoint; 'held' is the first "
                        "checkpoint from which it stays at or above the fraction."))
    for task in TASKS:
        mine = rvq_runs.get(task, {})
        theirs = found.get(task, [])
        if not theirs:
            blocks.append(("p", f"No `rvq baseline {task}` folder under `{baselines}`: {task} has no baseline row."))
            continue
        blocks += _task_block(out, task, mine, theirs)
    commands = [f"{command}   # this report and its rvq runs"]
    commands += [f"rvq baseline {read_summary(f)['experiment']} --config {f / 'config.toml'} --out {f.name}"
                 f"   # {run_label(read_summary(f))}: {f}" for task in TASKS for f in found.get(task, [])]
    blocks += [("p", "The commands behind these rows (a baseline folder's config.toml records its whole "
                     "configuration, so it repeats the run):"),
               ("pre", "\n".join(commands))]
    skipped = sorted(set(found) - set(TASKS))
    if skipped:
        blocks.append(("p", f"Baseline folders of other tasks ({', '.join(skipped)}) are not in this report."))
    return blocks


def _task_block(out: Path, task: str, mine: dict[str, dict], theirs: list[Path]) -> list:
    rows = [_row(name, s["folder"], s, out) for name, s in mine.items()]
    rows += [_row(run_label(read_summary(f)), f, read_summary(f), out) for f in theirs]
    notes = _env_differences(task, mine, theirs)
    figure = Path("figures") / f"baselines_{task}.png"
    (out / figure.parent).mkdir(parents=True, exist_ok=True)
    learning_curves([s["folder"] for s in mine.values()] + theirs, out / figure, x="env_steps")
    title = "The single robot" if task == "navigation" else "Two robots and a bar (the baselines: one joint policy)"
    blocks: list = [("h3", f"{title}: rvq beside the baselines"), ("table", HEADER, rows)]
    if task == "bar" and any(s.get("pretrain_master") for s in mine.values()):
        blocks.append(("p", "rvq's 'master first' runs also trained the master alone first (`pretrain_master` "
                            "episodes), which episodes.csv does not log: those steps are not in rvq's counts."))
    blocks += notes
    blocks.append(("img", figure.as_posix(), f"{task}: steps per training episode, greedy success and greedy steps "
                                             "against training environment steps (median over seeds, IQR)"))
    return blocks


def _row(name: str, folder: Path, summary: dict, out: Path) -> list:
    figures = from_output_folder(folder)
    final = summary["final"]
    ratio = (final.get(ratio_key(final)) or {}).get("median")
    timing = read_timing(folder, summary)
    clock = timing.get("wall_clock_s")
    if clock is not None and "algo" not in summary:
        workers = timing.get("workers")
        where = [{None: "", 0: "all cores", 1: "1 worker"}.get(workers, f"{workers} workers")]
        if timing.get("engine"):
            where.append(f"{timing['engine']} engine")
        where = [w for w in where if w]
        clock_text = f"{clock:.1f}" + (f" ({', '.join(where)})" if where else "")
    else:
        clock_text = _number(clock, 1, "-")
    try:
        shown = folder.relative_to(out).as_posix()
    except ValueError:
        shown = str(folder)
    return [name, f"`{shown}`", summary["seeds"], _number(summary.get("training_steps_total_median")),
            f"{_number(figures['env_steps_to_greedy_success_095'])} / "
            f"{_number(figures['env_steps_to_greedy_success_095_held'])}",
            _number(figures["env_steps_to_first_greedy_success"]["median"]),
            f"{final['greedy_success']:.2f}", _number(ratio, 3, "-"), clock_text]


def _env_differences(task: str, mine: dict[str, dict], theirs: list[Path]) -> list:
    """A line per baseline whose environment settings differ from this report's rvq runs'."""
    if not mine:
        return []
    reference = _env_of(next(iter(mine.values()))["folder"])
    lines = []
    for folder in theirs:
        env = _env_of(folder)
        keys = sorted(k for k in set(reference) | set(env) if reference.get(k) != env.get(k))
        if keys:
            lines.append(f"`{folder.name}`: " + ", ".join(f"env.{k} = {env.get(k)!r} (rvq's runs: "
                                                         f"{reference.get(k)!r})" for k in keys))
    if not lines:
        return [("p", f"Every {task} baseline ran on the environment settings (`env.*`) of this report's rvq runs.")]
    return [("p", "**Not the same environment settings**, so those rows do not compare like for like: "
                  + "; ".join(lines) + ".")]


def _env_of(folder: Path) -> dict[str, Any]:
    path = folder / "config.toml"
    return load_toml(path).get("env", {}) if path.is_file() else {}


def _number(value: float | None, digits: int = 0, missing: str = "never") -> str:
    return missing if value is None else f"{value:.{digits}f}"
