"""The fuzz suite's cases beyond an exit code: reused, concurrent and killed output folders
(real processes, real ``kill -9``), file modes, agent files and numeric faults.

Each case is ``fn(ws, tmp) -> outcome``, one of tests/cli_judge.py's; a refusal among them
is judged by that module too.
"""

from __future__ import annotations

import io
import json
import contextlib
import os
import signal
import stat
import time
from pathlib import Path

import numpy as np

from cli_judge import CLEAN, SILENT, TRACEBACK, Result, cli, judge, refuse
from fuzz_harness import NAV, has_flag, proc
from fuzz_cases import SPEC, write

SLOW_NAV = ["--episodes", "12", "--set", "env.max_episode_steps=150", "--set", "eval_every=6",
            "--set", "eval_epsilon_episodes=1", "--engine", "reference", "--workers", "1", "--no-progress"]
"""Seeds that take a second or so each on the reference engine, so a process can be caught mid-run."""


def _agents(folder: Path) -> list[str]:
    return sorted(p.name for p in (folder / "agents").glob("*.npz")) if (folder / "agents").is_dir() else []


def _summary(folder: Path) -> dict | None:
    try:
        return json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return None


def _leftovers(folder: Path) -> list[str]:
    """Temporary files of a killed run that a reader could see: in the folder, or its stale siblings."""
    inside = [p.name for p in folder.rglob("*") if p.name.endswith(".tmp") or p.name.startswith(".tmp-")]
    return inside


def _consistent(folder: Path, agent: str, seeds: int) -> bool:
    """``folder`` holds one whole run of ``agent`` over ``seeds`` seeds and nothing else."""
    s = _summary(folder)
    expected = [f"seed_{i:03d}.npz" for i in range(seeds)]
    return s is not None and s.get("agent") == agent and s.get("seeds") == seeds and _agents(folder) == expected


def reused_out_is_refused(ws, tmp):
    out = tmp / "X"
    assert cli(["train", "navigation", "--agent", "rvq", *NAV, "--seeds", "2", "--out", out]).code == 0
    verdict = refuse(["train", "navigation", "--agent", "q4", *NAV, "--out", out], tmp, "--overwrite")
    if verdict.outcome == CLEAN and not _consistent(out, "rvq", 2):
        return SILENT
    return verdict.outcome


def overwrite_replaces_whole(ws, tmp):
    out = tmp / "X"
    assert cli(["train", "navigation", "--agent", "rvq", *NAV, "--seeds", "2", "--out", out]).code == 0
    flag = ["--overwrite"] if has_flag("train", "--overwrite") else []
    r = cli(["train", "navigation", "--agent", "q4", *NAV, "--out", out, *flag])
    if r.exc:
        return TRACEBACK
    ok = r.code == 0 and _consistent(out, "q4", 1) and not (out / "timing.json").read_text().count("rvq")
    return CLEAN if ok and not _leftovers(out) else SILENT


def concurrent_runs_one_refused(ws, tmp):
    out = tmp / "X"
    first = proc(["train", "navigation", "--agent", "rvq", *SLOW_NAV, "--seeds", "2", "--out", out])
    time.sleep(0.3)
    second = proc(["train", "navigation", "--agent", "q4", *SLOW_NAV, "--seeds", "1", "--out", out])
    results = [Result(p.wait(timeout=120), p.stdout.read(), p.stderr.read()) for p in (first, second)]
    if any("Traceback" in r.err for r in results):
        return TRACEBACK
    if sorted(r.code for r in results) != [0, 2]:
        return SILENT
    refused = judge(next(r for r in results if r.code == 2))
    winner = ("rvq", 2) if results[0].code == 0 else ("q4", 1)
    if refused.outcome == CLEAN and not _consistent(out, *winner):
        return SILENT
    return refused.outcome


def _kill_when_agent_saved(argv: list[str], out: Path) -> None:
    """Start ``rvq ARGV`` and kill -9 it once its first agent file exists in its staging sibling.

    Not in ``out`` itself: that may hold an older run's agents, which would kill it before it began.
    """
    p = proc(argv)
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and p.poll() is None:
        if list(out.parent.glob(f".{out.name}.tmp-*/agents/seed_000*.npz")):
            break
        time.sleep(0.02)
    p.send_signal(signal.SIGKILL)
    p.wait()


def killed_run_is_not_mixed(ws, tmp):
    """A complete q4 run, then an rvq run into the same folder killed mid-way: plot refuses or sees q4."""
    out = tmp / "X"
    assert cli(["train", "navigation", "--agent", "q4", *NAV, "--out", out]).code == 0
    flag = ["--overwrite"] if has_flag("train", "--overwrite") else []
    _kill_when_agent_saved(["train", "navigation", "--agent", "rvq", *SLOW_NAV, "--seeds", "3", "--out", out, *flag],
                           out)
    r = cli(["plot", out])
    if r.exc:
        return TRACEBACK
    if not (r.code == 2 or (r.code == 0 and _consistent(out, "q4", 1))) or _leftovers(out):
        return SILENT
    # the next run cleans what the killed one left beside the folder
    again = cli(["train", "navigation", "--agent", "q4", *NAV, "--out", out, *flag])
    stale = [p.name for p in tmp.iterdir() if p.name != "X"]
    return CLEAN if again.code == 0 and _consistent(out, "q4", 1) and not stale else SILENT


def killed_bar_run_transfer(ws, tmp):
    """A bar run killed after its first team was saved: transfer refuses the folder or sees a whole run."""
    out = tmp / "B"
    _kill_when_agent_saved(["train", "bar", "--trials", "6", "--seeds", "3", "--set", "env.max_cycles=200",
                            "--set", "eval_every=10", "--set", "eval_epsilon_episodes=1", "--engine", "reference",
                            "--workers", "1", "--no-progress", "--out", out], out)
    verdict = refuse(["transfer", out, "--trials", "0", "--engine", "reference", "--workers", "1", "--no-progress",
                      "--out", tmp / "T"], tmp)
    if verdict.result.code == 0:  # the run may have finished before the kill: then transfer saw all of it
        s = _summary(out)
        return CLEAN if s is not None and s.get("seeds") == 3 and len(_agents(out)) == 6 else SILENT
    return verdict.outcome


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def result_files_follow_umask(ws, tmp):
    umask = os.umask(0)
    os.umask(umask)
    want = 0o666 & ~umask
    run = ws.folder("nav_rvq")
    paths = [run / "config.toml", run / "summary.json", run / "timing.json", run / "episodes.csv"]
    assert cli(["funcmax", "--seeds", "1", "--evals", "5", "--out", tmp / "f"]).code == 0
    paths.append(tmp / "f" / "summary.json")
    assert cli(["transfer", ws.folder("bar_rvq"), "--trials", "0", "--engine", "reference", "--workers", "1",
                "--no-progress", "--out", tmp / "t"]).code == 0
    paths.append(tmp / "t" / "transfer.json")
    assert cli(["sweep", write(tmp, "s.toml", SPEC), "--out", tmp / "s", "--backend", "serial",
                "--no-progress"]).code == 0
    paths.append(tmp / "s" / "sweep.json")
    return CLEAN if all(_mode(p) == want for p in paths) else SILENT


def json_never_prints_infinity(ws, tmp):
    from rvq.cli.common import print_json

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        print_json({"a": float("inf"), "b": [float("nan"), np.float64("-inf")]})
    return SILENT if "Infinity" in buf.getvalue() or "NaN" in buf.getvalue() else CLEAN


def _agent():
    from gymnasium import spaces

    from rvq.agents import make_agent

    box = spaces.Box(-1.0, 1.0, (2,), np.float32)
    return make_agent("q", box, spaces.Box(-1.0, 1.0, (1,), np.float32), {"grid": [3, 3]}, seed=0,
                      engine="reference")


def _save_refused(value: float):
    def case(ws, tmp):
        from rvq.errors import NumericError

        agent = _agent()
        agent.q[0, 0] = value
        try:
            agent.save(tmp / "a.npz")
        except NumericError as exc:
            return CLEAN if "q" in str(exc).lower() and not list(tmp.iterdir()) else SILENT
        except Exception:  # noqa: BLE001
            return TRACEBACK
        return SILENT
    return case


def _expect(error: str, fn):
    def case(ws, tmp):
        import rvq.errors

        try:
            fn()
        except getattr(rvq.errors, error):
            return CLEAN
        except Exception:  # noqa: BLE001
            return TRACEBACK
        return SILENT
    return case


def _joint_step(action):
    import gymnasium

    import rvq  # noqa: F401 - registers the environments

    env = gymnasium.make("rvq/BarCarryJoint-v0").unwrapped
    env.reset(seed=0)
    env.step(action)


def _update(reward=0.5, obs=(0.0, 0.0), times=1):
    agent = _agent()
    with np.errstate(over="ignore"):  # the overflow is the point; the warning is noise
        for _ in range(times):  # it needs a few updates to build up
            agent.update(np.array(obs), np.array([0.1]), reward, np.array([0.1, 0.1]), False, False)


FUNCTION_CASES = {
    "folder-reused-refused": reused_out_is_refused,
    "folder-overwrite-replaces-whole": overwrite_replaces_whole,
    "folder-concurrent-one-refused": concurrent_runs_one_refused,
    "folder-killed-not-mixed": killed_run_is_not_mixed,
    "folder-killed-bar-transfer": killed_bar_run_transfer,
    "files-follow-umask": result_files_follow_umask,
    "json-never-infinity": json_never_prints_infinity,
    "save-refuses-nan-table": _save_refused(float("nan")),
    "save-refuses-posinf-table": _save_refused(float("inf")),
    "joint-env-string-action": _expect("ActionError", lambda: _joint_step("left")),
    "joint-env-dict-action": _expect("ActionError", lambda: _joint_step({"robot_0": 0.1})),
    "update-reward-none": _expect("ConfigError", lambda: _update(reward=None)),
    "update-reward-nan": _expect("ConfigError", lambda: _update(reward=float("nan"))),
    "update-reward-inf": _expect("ConfigError", lambda: _update(reward=float("inf"))),
    "update-obs-inf": _expect("ConfigError", lambda: _update(obs=(float("inf"), 0.0))),
    "update-reward-overflow": _expect("NumericError", lambda: _update(reward=1.7e308, obs=(0.1, 0.1), times=5)),
}
