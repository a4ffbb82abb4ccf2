"""The fuzz suite's cases of sizes, shapes and flags: every size a user sets has a bound checked before any
work, run folders are read against the shape rvq writes, and a flag a task does not take is refused.

``BOUNDS_CLI_CASES`` are refusals judged by tests/cli_judge.py, as fuzz_cases.CLI_CASES;
``BOUNDS_FUNCTION_CASES`` are library calls that must raise the named rvq error, as
fuzz_folders.FUNCTION_CASES.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

import numpy as np

from cli_judge import CLEAN, SILENT, TRACEBACK
from fuzz_cases import SPEC, copy_with, nav, bar, funcmax, write
from fuzz_harness import NAV

START_GOAL = 'start = [60, 250]\ngoal = [800, 200, 870, 300]\n'
UNREACHABLE_BAR = ('field = [0, 0, 900, 500]\ngate = [420, 180, 480, 320]\ngoal = [780, 180, 880, 320]\n'
                   'master_start = [300, 250]\nslave_start = [60, 250]\n'
                   'obstacles = [[420, 0, 480, 180], [420, 320, 480, 500], [700, 0, 720, 500]]\n')
"""A wall from floor to ceiling between the gate and the goal: the team can never arrive."""
PENDULUM = ["train", "gym:Pendulum-v1", "--episodes", "1", "--seeds", "1", "--engine", "reference", "--workers", "1",
            "--no-progress"]


def obstacles(n: int) -> str:
    """A layout of ``n`` small obstacles in a lattice, none touching another."""
    rows = [f"[{150 + 6 * (i % 100)}, {20 + 9 * (i // 100)}, {153 + 6 * (i % 100)}, {24 + 9 * (i // 100)}]"
            for i in range(n)]
    return START_GOAL + f"obstacles = [{', '.join(rows)}]\n"


def nested(depth: int) -> str:
    return "a = " + "[" * depth + "]" * depth + "\n"


def with_layout(command, name: str, content: str):
    def argv(ws, tmp):
        return command("--layout", write(tmp, name, content))(ws, tmp)
    return argv


def with_config(name: str, content: str):
    def argv(ws, tmp):
        return nav("--config", write(tmp, name, content))(ws, tmp)
    return argv


def linked_to_dev_zero(ws, tmp):
    link = tmp / "l.toml"
    os.symlink("/dev/zero", link)
    return ["train", "navigation", *NAV, "--out", tmp / "o", "--layout", link]


def sweep_with(spec: str):
    return lambda ws, tmp: ["sweep", write(tmp, "s.toml", spec), "--out", tmp / "s", "--backend", "serial",
                            "--no-progress"]


def sweep_summary_of(content: str):
    def argv(ws, tmp):
        folder = tmp / "sw"
        (folder / "jobs").mkdir(parents=True)
        write(folder, "sweep.json", content)
        return ["sweep", "--summary", folder]
    return argv


def summary_edit(**changes):
    def edit(folder: Path) -> None:
        path = folder / "summary.json"
        data = json.loads(path.read_text())
        data.update(changes)
        path.write_text(json.dumps(data))
    return edit


def summary_text(text: str):
    def edit(folder: Path) -> None:
        (folder / "summary.json").write_text(text)
    return edit


def extra_seed(folder: Path) -> None:
    path = folder / "episodes.csv"
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines + ["7" + lines[1][lines[1].index(","):]]) + "\n")


def plot_of(edit):
    return lambda ws, tmp: ["plot", copy_with("nav_rvq", edit)(ws, tmp), "--out", tmp / "figs"]


def transfer_of(edit):
    return lambda ws, tmp: ["transfer", copy_with("bar_rvq", edit)(ws, tmp), "--trials", "0", "--engine", "reference",
                            "--workers", "1", "--no-progress", "--out", tmp / "t"]


BOUNDS_CLI_CASES = [
    # sizes: each refused before any work, naming the field
    ("size-tilings", nav("--set", "rvq.tilings=3000"), "tilings"),
    ("size-commands", nav("--set", "rvq.commands=1000000000"), "commands"),
    ("size-memory", nav("--set", "rvq.memory=1000000000000"), "memory"),
    ("size-grid", nav("--set", "rvq.grid=[100000000, 5]"), "grid"),
    ("size-table-entries", nav("--set", "rvq.grid=[1000, 1000]", "--set", "rvq.memory=16777216",
                               "--set", "rvq.commands=1024"), "MAX_TABLE_ENTRIES"),
    ("size-max-episode-steps", nav("--set", "env.max_episode_steps=100000000000000000000"), "max_episode_steps"),
    ("size-max-cycles", bar("--set", "env.max_cycles=100000000000000000000"), "max_cycles"),
    ("size-run-steps", nav("--seeds", "1000", "--episodes", "100000", "--set", "env.max_episode_steps=100000"),
     "MAX_RUN_STEPS"),
    ("size-eval-episodes", nav("--set", "eval_epsilon_episodes=1000000000000"), "MAX_RUN_STEPS"),
    ("size-bar-eval-episodes", bar("--set", "eval_epsilon_episodes=1000000000000"), "MAX_RUN_STEPS"),
    ("size-gym-eval-episodes", lambda ws, tmp: [*PENDULUM, "--set", "eval_episodes=1000000000000", "--out", tmp / "o"],
     "MAX_RUN_STEPS"),
    ("size-funcmax-evals", funcmax("--evals", "100000000000"), "100000000000"),
    ("size-transfer-trials", lambda ws, tmp: ["transfer", ws.folder("bar_rvq"), "--trials", "100000000000", "--engine",
                                              "reference", "--workers", "1", "--no-progress", "--out", tmp / "t"],
     "MAX_RUN_STEPS"),
    ("size-obstacles-nav", with_layout(nav, "l.toml", obstacles(2000)), "obstacles"),
    ("size-obstacles-bar", with_layout(bar, "b.toml", UNREACHABLE_BAR.replace(
        "obstacles = [", "obstacles = [" + ", ".join(["[430, 5, 431, 6]"] * 200) + ", ")), "obstacles"),
    ("size-layout-dev-zero", nav("--layout", "/dev/zero"), "/dev/zero"),
    ("size-bar-layout-dev-zero", bar("--layout", "/dev/zero"), "/dev/zero"),
    ("size-config-dev-zero", nav("--config", "/dev/zero"), "/dev/zero"),
    ("size-layout-link-to-dev-zero", linked_to_dev_zero, "l.toml"),
    ("size-layout-file-too-large", with_layout(nav, "l.toml", START_GOAL + "#" * (2 << 20) + "\n"), "MAX_TOML_BYTES"),
    ("size-config-nested", with_config("c.toml", nested(5000)), "c.toml"),
    ("size-funcmax-high", funcmax("--set", "high=1e308"), "high"),
    ("size-funcmax-eta-tiny", funcmax("--eta", "1e-320"), "eta"),
    ("size-sweep-seeds", sweep_with(SPEC.replace("seeds = 1", "seeds = 1000000000")), "MAX_SWEEP_JOBS"),
    ("size-sweep-seeds-float", sweep_with(SPEC.replace("seeds = 1", "seeds = 1e9")), "seeds"),
    ("size-sweep-grid", sweep_with(SPEC.replace("eta = [0.2]", "eta = [" + ", ".join(["0.2"] * 400) + "]\n"
                                                "low = [" + ", ".join(["0.1"] * 400) + "]")), "jobs"),
    # scales no run can use
    ("scale-step-length-tiny", nav("--set", "env.step_length=1e-300"), "step_length"),
    ("scale-step-longer-than-field", nav("--set", "env.step_length=5000"), "step_length"),
    ("scale-field-huge", with_layout(nav, "l.toml", "field = [0, 0, 1e308, 1e308]\n" + START_GOAL), "field"),
    ("scale-heading-noise-huge", nav("--set", "env.heading_noise=1e308"), "heading_noise"),
    ("scale-distance-noise-huge", nav("--set", "env.distance_noise=1e308"), "distance_noise"),
    ("scale-bar-heading-noise-huge", bar("--set", "env.heading_noise=1e308"), "heading_noise"),
    ("scale-bar-master-step-tiny", bar("--set", "env.master_step=1e-300"), "master_step"),
    ("scale-bar-start-noise-huge", bar("--set", "env.start_noise=1e308"), "start_noise"),
    ("scale-goal-speed-huge", nav("--set", "env.goal_motion='path'", "--set", "env.observation='polar'",
                                  "--set", "env.goal_speed=1e308"), "goal_speed"),
    ("scale-bar-goal-unreachable", with_layout(bar, "b.toml", UNREACHABLE_BAR), "goal"),
    # flags a task does not take
    ("flag-nav-grid", nav("--grid", "3,3"), "--grid"),
    ("flag-nav-commands", nav("--commands", "3"), "--commands"),
    ("flag-nav-env-kwargs", nav("--env-kwargs", "g=1"), "--env-kwargs"),
    ("flag-nav-no-warmup", nav("--no-warmup"), "--no-warmup"),
    ("flag-bar-grid", bar("--grid", "3"), "--grid"),
    ("flag-bar-env-kwargs", bar("--env-kwargs", "g=1"), "--env-kwargs"),
    ("flag-bar-no-warmup", bar("--no-warmup"), "--no-warmup"),
    # gym tasks: kwargs that break reset or step, modules that do not exist
    ("gymenv-kwarg-wrong-type", lambda ws, tmp: [*PENDULUM, "--env-kwargs", 'g="abc"', "--out", tmp / "o"], "g='abc'"),
    ("gymenv-kwarg-nan", lambda ws, tmp: [*PENDULUM, "--env-kwargs", "g=nan", "--out", tmp / "o"], "not finite"),
    ("gymenv-render-mode", lambda ws, tmp: [*PENDULUM, "--env-kwargs", 'render_mode="human"', "--out", tmp / "o"],
     "render_mode"),
    ("gymenv-obs-low-equal-high", lambda ws, tmp: [*PENDULUM, "--set", "rvq.obs_low=[0, 0, 0]",
                                                   "--set", "rvq.obs_high=[0, 0, 0]", "--out", tmp / "o"], "obs_low"),
    ("gymenv-obs-low-short", lambda ws, tmp: [*PENDULUM, "--set", "rvq.obs_low=[0]", "--set", "rvq.obs_high=[1]",
                                              "--out", tmp / "o"], "obs_low"),
    ("gymenv-warmup-huge", lambda ws, tmp: [*PENDULUM, "--set", "warmup_episodes=1000000000000", "--out", tmp / "o"],
     "warmup_episodes"),
    ("gymenv-no-module", lambda ws, tmp: ["train", "gym:nomod:Env-v0", "--out", tmp / "o", "--no-progress"], "nomod"),
    # text that would break a table or a terminal, lists with holes
    ("label-newline", nav("--label", "a\nb"), "--label"),
    ("label-pipe", nav("--label", "a|b"), "--label"),
    ("label-escape", nav("--label", "a\x1b[31mred"), "--label"),
    ("list-agents-empty-item", lambda ws, tmp: ["suite", "--quick", "--agents", "rvq,,q", "--out", tmp / "s",
                                                "--no-progress"], "--agents"),
    ("list-compile-workers-minus-one", lambda ws, tmp: ["compile", "--workers", "-1"], "workers"),
    ("size-watch-fps-tiny", lambda ws, tmp: ["watch", ws.folder("nav_rvq"), "--fps", "1e-300", "--gif", tmp / "w.gif"],
     "--fps"),
    ("size-watch-fps-huge", lambda ws, tmp: ["watch", ws.folder("nav_rvq"), "--fps", "1e300", "--gif", tmp / "w.gif"],
     "--fps"),
    ("size-workers-huge", nav("--seeds", "3", "--workers", "100000000"), "MAX_WORKERS"),
    ("size-sweep-workers-huge", lambda ws, tmp: [*sweep_with(SPEC)(ws, tmp), "--workers", "100000000"], "MAX_WORKERS"),
    ("size-set-nested-value", nav("--set", "x=" + "[" * 5000 + "]" * 5000), "nested"),
    ("size-set-deep-key", nav("--set", ".".join(["env"] * 20000) + "=1"), "env"),
    # run folders of the wrong shape
    ("shape-summary-final-null", plot_of(summary_edit(final=None)), "summary.json"),
    ("shape-summary-seeds-inf", plot_of(summary_text('{"experiment": "navigation", "agent": "rvq", "seeds": 1e999, '
                                                     '"checkpoints": [], "final": {}}')), "summary.json"),
    ("shape-summary-list", plot_of(summary_text("[1, 2]")), "summary.json"),
    ("shape-summary-label-escape", plot_of(summary_edit(label="\x1b]0;owned\x07")), "summary.json"),
    ("shape-episodes-extra-seed", plot_of(extra_seed), "episodes.csv"),
    ("shape-summary-nested", plot_of(summary_text("[" * 100_000 + "]" * 100_000)), "summary.json"),
    ("shape-summary-wall-clock-text", plot_of(summary_edit(wall_clock_s="soon")), "summary.json"),
    ("shape-timing-text", plot_of(lambda folder: (folder / "timing.json").write_text('{"wall_clock_s": "soon"}')),
     "timing.json"),
    ("shape-timing-nested", plot_of(lambda folder: (folder / "timing.json").write_text("[" * 100_000 + "]" * 100_000)),
     "timing.json"),
    ("shape-transfer-summary-garbage", transfer_of(summary_text("{oops")), "summary.json"),
    ("shape-transfer-summary-wrong", transfer_of(summary_edit(final=[1, 2])), "summary.json"),
    ("shape-sweep-seeds-inf", sweep_summary_of('{"format": 1, "experiment": "funcmax", "seeds": 1e999, '
                                               '"base_seed": 0, "configurations": []}'), "sweep.json"),
    ("shape-sweep-list", sweep_summary_of("[1, 2, 3]"), "sweep.json"),
    ("shape-sweep-nested", sweep_summary_of("[" * 100_000 + "]" * 100_000), "sweep.json"),
    ("shape-sweep-configurations", sweep_summary_of('{"format": 1, "experiment": "funcmax", "seeds": 1, '
                                                    '"base_seed": 0, "configurations": 7}'), "sweep.json"),
]


def _expect(error: str, fn, needle: str | None = None):
    def case(ws, tmp):
        import rvq.errors

        try:
            fn(tmp)
        except getattr(rvq.errors, error) as exc:
            return CLEAN if needle is None or needle in str(exc) else SILENT
        except Exception:  # noqa: BLE001
            return TRACEBACK
        return SILENT
    return case


def _agent(kind: str = "q", config: dict | None = None, seed: int = 0, dims: int = 2):
    from gymnasium import spaces

    from rvq.agents import make_agent

    box = spaces.Box(-1.0, 1.0, (dims,), np.float32)
    return make_agent(kind, box, spaces.Box(-1.0, 1.0, (1,), np.float32), {"grid": 3, **(config or {})},
                      seed=seed, engine="reference")


def _rebind(name: str, kind: str):
    def fn(tmp):
        agent = _agent(kind)
        setattr(agent, name, np.zeros_like(getattr(agent, name)))
    return fn


def _rewritten(tmp: Path, replace: dict[str, bytes]) -> Path:
    """A saved agent file with the members ``replace`` names swapped for the given bytes."""
    source, path = tmp / "a.npz", tmp / "b.npz"
    _agent().save(source)
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(path, "w") as new:
        for info in old.infolist():
            new.writestr(info.filename, replace.get(info.filename, old.read(info.filename)))
    return path


def _npy_header(shape: tuple[int, ...], dtype: str = "<f8") -> bytes:
    import io

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": dtype, "fortran_order": False, "shape": shape})
    return buf.getvalue()


def _npy(array: np.ndarray) -> bytes:
    import io

    buf = io.BytesIO()
    np.save(buf, array)
    return buf.getvalue()


def _load(path: Path):
    from rvq.agents import QAgent

    return QAgent.load(path, seed=0, engine="reference")


def _huge_header(tmp):
    _load(_rewritten(tmp, {"array_q.npy": _npy_header((10**6, 10**6))}))


def _nested_meta(tmp):
    _load(_rewritten(tmp, {"meta.npy": _npy(np.array("[" * 100_000 + "]" * 100_000))}))


def _meta_claims(**config):
    """An agent file whose description's config claims ``config``: the agent it describes must not be built."""
    def fn(tmp):
        _agent().save(tmp / "a.npz")
        with np.load(tmp / "a.npz") as data:
            meta = json.loads(str(data["meta"]))
        meta["config"].update(config)
        _load(_rewritten(tmp, {"meta.npy": _npy(np.array(json.dumps(meta)))}))
    return fn


def _all_neg_inf(tmp):
    agent = _agent()
    agent.save(tmp / "a.npz")
    q = np.full_like(agent.q, -np.inf)
    _load(_rewritten(tmp, {"array_q.npy": _npy(q)}))


def _bool_reward(tmp):
    agent = _agent()
    agent.update(np.array([0.1, 0.1]), np.array([0.1]), True, np.array([0.2, 0.2]), False, False)


def _bar_step(actions, reset: bool = True):
    def fn(tmp):
        from rvq.envs.bar_carry_v0 import parallel_env

        env = parallel_env()
        if reset:
            env.reset(seed=0)
        env.step(actions)
    return fn


class _InfiniteRewards:
    """An env whose every reward is a huge finite number: an episode's return overflows to -inf."""

    def __init__(self) -> None:
        from gymnasium import spaces

        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, seed=None):
        return np.zeros(2), {}

    def step(self, action):
        return np.zeros(2), -1.7e308, False, False, {}


def _overflowing_return(tmp):
    from rvq.runs.episodes import run_episode

    run_episode(_InfiniteRewards(), _agent(), mode="greedy", max_steps=5)


BOUNDS_FUNCTION_CASES = {
    "agent-rebind-q": _expect("ConfigError", _rebind("q", "q"), "in place"),
    "agent-rebind-srrv-table": _expect("ConfigError", _rebind("srrv_mu", "rvq"), "in place"),
    "agent-seed-negative": _expect("ConfigError", lambda tmp: _agent(seed=-1), "seed"),
    "agent-obs-low-wrong-length": _expect("ConfigError", lambda tmp: _agent(config={"obs_low": [0.0], "obs_high": [1.0]}),
                                          "obs_low"),
    "agent-obs-low-above-high": _expect("ConfigError", lambda tmp: _agent(config={"obs_low": [0.0, 1.0],
                                                                                  "obs_high": [1.0, 0.5]}), "obs_low"),
    "agent-tilings-active-cells": _expect("ConfigError", lambda tmp: _agent(config={"tilings": 256}, dims=6),
                                          "MAX_ACTIVE_CELLS"),
    "agent-bool-reward": _expect("ConfigError", _bool_reward, "reward"),
    "agentfile-huge-header": _expect("CheckpointError", _huge_header, "MAX_TABLE_ENTRIES"),
    "agentfile-nested-meta": _expect("CheckpointError", _nested_meta, "b.npz"),
    "agentfile-claims-commands": _expect("RvqError", _meta_claims(commands=10**9), "commands"),
    "agentfile-claims-table": _expect("RvqError", _meta_claims(grid=[4096, 4096], memory=1 << 24, commands=1024),
                                      "MAX_TABLE_ENTRIES"),
    "agentfile-all-neg-inf": _expect("CheckpointError", _all_neg_inf, "'q'"),
    "barenv-step-none": _expect("ActionError", _bar_step(None), "dict"),
    "barenv-step-before-reset": _expect("RvqError", _bar_step({}, reset=False), "before reset"),
    "episode-return-overflow": _expect("NumericError", _overflowing_return, "return"),
}
