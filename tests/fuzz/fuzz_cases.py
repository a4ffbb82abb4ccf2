"""The fuzz suite's refusal cases: hostile or careless command lines of every subcommand.

Each entry is ``(id, argv(ws, tmp), needle)``: ``rvq ARGV`` must end in one ``rvq: error:``
line naming ``needle`` (the field, flag or file) with exit code 2. ``ws`` holds trained
folders (fuzz_harness.Workspace), ``tmp`` is the case's own empty folder. The cases that
need more than an exit code (output folders, agent files, numerics) are in fuzz_folders.py.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from fuzz_harness import BAR, NAV

NOT_UTF8 = b'agent = "\xff\xfe"\n'
OUTSIDE = 'start = [60, 250]\ngoal = [800, 200, 870, 300]\nobstacles = [[1000, 100, 1100, 200]]\n'
PARTLY = 'start = [60, 250]\ngoal = [800, 200, 870, 300]\nobstacles = [[850, 400, 950, 450]]\n'
IN_OBSTACLE = 'start = [60, 250]\ngoal = [800, 200, 870, 300]\nobstacles = [[40, 200, 100, 300]]\n'
SPEC = 'experiment = "funcmax"\nseeds = 1\n[base]\nevals = 5\n[grid]\neta = [0.2]\n'


def write(tmp: Path, name: str, content: str | bytes) -> Path:
    path = tmp / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return path


def a_file(tmp: Path) -> Path:
    return write(tmp, "a_file", "not a folder\n")


def bar_layout(outside: bool) -> str:
    obstacle = "[900, 100, 1000, 200]" if outside else "[850, 400, 950, 520]"
    return (f'field = [0, 0, 900, 500]\ngate = [420, 180, 480, 320]\ngoal = [780, 180, 880, 320]\n'
            f'master_start = [100, 250]\nslave_start = [40, 250]\nobstacles = [[420, 0, 480, 180], {obstacle}]\n')


def nav(*extra):
    return lambda ws, tmp: ["train", "navigation", *NAV, "--out", tmp / "out", *extra]


def bar(*extra):
    return lambda ws, tmp: ["train", "bar", *BAR, "--out", tmp / "out", *extra]


def funcmax(*extra):
    return lambda ws, tmp: ["funcmax", "--seeds", "1", "--evals", "5", "--out", tmp / "out", *extra]


def copy_with(name: str, edit):
    """A copy of trained folder ``name`` with ``edit(folder)`` applied, for plot and transfer."""
    def make(ws, tmp):
        folder = ws.copy(name, tmp / "run")
        edit(folder)
        return folder
    return make


def garbage_checkpoints(folder: Path) -> None:
    (folder / "checkpoints.csv").write_text("what,ever\n1,2\n")


def garbage_episodes(folder: Path) -> None:
    (folder / "episodes.csv").write_text("seed,nothing\nx,y\n")


def slave_over_master(folder: Path) -> None:
    shutil.copy(folder / "agents" / "seed_000_slave.npz", folder / "agents" / "seed_000_master.npz")


def bad_seed_name(folder: Path) -> None:
    shutil.copy(folder / "agents" / "seed_000_master.npz", folder / "agents" / "seed_x_master.npz")


def corrupt_master(folder: Path) -> None:
    (folder / "agents" / "seed_000_master.npz").write_bytes(b"PK\x03\x04 not really a zip")


def corrupt_agent(folder: Path) -> None:
    (folder / "agents" / "seed_000.npz").write_bytes(b"PK\x03\x04 not really a zip")


def no_summary(folder: Path) -> None:
    (folder / "summary.json").unlink()


def q4_into(ws):
    def edit(folder: Path) -> None:
        shutil.copy(ws.folder("nav_q4") / "agents" / "seed_000.npz", folder / "agents" / "seed_000.npz")
    return edit


CLI_CASES = [
    # train navigation: counts, seeds, workers, --out
    ("nav-seeds-0", nav("--seeds", "0"), "seeds"),
    ("nav-seeds-negative", nav("--seeds", "-1"), "seeds"),
    ("nav-episodes-0", nav("--episodes", "0"), "episodes"),
    ("nav-base-seed-negative", nav("--base-seed", "-1"), "base_seed"),
    ("nav-seeds-huge", nav("--seeds", "100000000000"), "seeds"),
    ("nav-workers-negative", nav("--workers", "-3"), "workers"),
    ("nav-out-empty", lambda ws, tmp: ["train", "navigation", *NAV, "--out", ""], "--out"),
    ("nav-out-is-file", lambda ws, tmp: ["train", "navigation", *NAV, "--out", a_file(tmp)], "a_file"),
    ("nav-out-under-file", lambda ws, tmp: ["train", "navigation", *NAV, "--out", a_file(tmp) / "x"], "a_file"),
    # config files and layouts
    ("nav-config-not-utf8", lambda ws, tmp: ["train", "navigation", *NAV, "--out", tmp / "o",
                                             "--config", write(tmp, "c.toml", NOT_UTF8)], "c.toml"),
    ("nav-config-missing", nav("--config", "/nonexistent/c.toml"), "c.toml"),
    ("nav-config-malformed", lambda ws, tmp: ["train", "navigation", *NAV, "--out", tmp / "o",
                                              "--config", write(tmp, "c.toml", "seeds = = 3")], "c.toml"),
    ("nav-layout-not-utf8", lambda ws, tmp: ["train", "navigation", *NAV, "--out", tmp / "o",
                                             "--layout", write(tmp, "l.toml", NOT_UTF8)], "l.toml"),
    ("nav-layout-unknown", nav("--layout", "nowhere"), "nowhere"),
    ("nav-obstacle-outside", lambda ws, tmp: ["train", "navigation", *NAV, "--out", tmp / "o",
                                              "--layout", write(tmp, "l.toml", OUTSIDE)], "obstacle"),
    ("nav-obstacle-partly-outside", lambda ws, tmp: ["train", "navigation", *NAV, "--out", tmp / "o",
                                                     "--layout", write(tmp, "l.toml", PARTLY)], "obstacle"),
    ("nav-start-in-obstacle", lambda ws, tmp: ["train", "navigation", *NAV, "--out", tmp / "o",
                                               "--layout", write(tmp, "l.toml", IN_OBSTACLE)], "obstacle"),
    # values: bounds, NaN and infinities
    ("nav-max-steps-0", nav("--set", "env.max_episode_steps=0"), "max_episode_steps"),
    ("nav-max-steps-negative", nav("--set", "env.max_episode_steps=-5"), "max_episode_steps"),
    ("nav-alpha-nan", nav("--set", "rvq.alpha=nan"), "alpha"),
    ("nav-v-init-inf", nav("--set", "rvq.v_init=inf"), "v_init"),
    ("nav-step-length-inf", nav("--set", "env.step_length=inf"), "step_length"),
    ("nav-heading-noise-nan", nav("--set", "env.heading_noise=nan"), "heading_noise"),
    ("nav-goal-reward-inf", nav("--set", "env.goal_reward=inf"), "goal_reward"),
    ("nav-srrv-alpha-inf", nav("--set", "rvq.srrv_alpha=inf"), "srrv_alpha"),
    ("nav-unknown-key", nav("--set", "nothing.here=1"), "nothing"),
    ("nav-epsilon-2", nav("--set", "eval_epsilon=2"), "eval_epsilon"),
    ("nav-agent-unknown", nav("--agent", "bogus"), "agent"),
    ("nav-trials-flag", nav("--trials", "3"), "--trials"),
    ("gym-unknown-env", lambda ws, tmp: ["train", "gym:Nope-v9", "--out", tmp / "o", "--no-progress"], "Nope-v9"),
    ("gym-out-holds-run", lambda ws, tmp: ["train", "gym:Pendulum-v1", "--seeds", "1", "--set", "steps=400",
                                           "--no-progress", "--out", ws.folder("nav_rvq")], "--overwrite"),
    ("gym-unbounded-out-holds-run", lambda ws, tmp: ["train", "gym:rvq/CartPoleContinuous-v0", "--seeds", "1",
                                                     "--set", "steps=400", "--no-progress", "--out",
                                                     ws.folder("nav_rvq")], "--overwrite"),
    ("gym-bad-grid", lambda ws, tmp: ["train", "gym:Pendulum-v1", "--grid", "a,b", "--out", tmp / "o"], "--grid"),
    ("task-unknown", lambda ws, tmp: ["train", "walking", "--out", tmp / "o"], "walking"),
    # train bar
    ("bar-trials-0", bar("--trials", "0"), "trials"),
    ("bar-episodes-flag", bar("--episodes", "5"), "trials"),
    ("bar-base-seed-negative", bar("--base-seed", "-2"), "base_seed"),
    ("bar-max-cycles-0", bar("--set", "env.max_cycles=0"), "max_cycles"),
    ("bar-scale-nan", bar("--set", "env.bar_scale=nan"), "bar_scale"),
    ("bar-layout-not-utf8", lambda ws, tmp: ["train", "bar", *BAR, "--out", tmp / "o",
                                             "--layout", write(tmp, "b.toml", NOT_UTF8)], "b.toml"),
    ("bar-obstacle-outside", lambda ws, tmp: ["train", "bar", *BAR, "--out", tmp / "o",
                                              "--layout", write(tmp, "b.toml", bar_layout(True))], "obstacle"),
    ("bar-obstacle-partly-outside", lambda ws, tmp: ["train", "bar", *BAR, "--out", tmp / "o",
                                                     "--layout", write(tmp, "b.toml", bar_layout(False))], "obstacle"),
    ("bar-out-is-file", lambda ws, tmp: ["train", "bar", *BAR, "--out", a_file(tmp)], "a_file"),
    # funcmax
    ("funcmax-eta-0", funcmax("--eta", "0"), "eta"),
    ("funcmax-eta-nan", funcmax("--eta", "nan"), "eta"),
    ("funcmax-v-init-inf", funcmax("--set", "srrv_v_init=inf"), "srrv_v_init"),
    ("funcmax-alpha-inf", funcmax("--set", "srrv_alpha=inf"), "srrv_alpha"),
    ("funcmax-seeds-0", funcmax("--seeds", "0"), "seeds"),
    ("funcmax-evals-negative", funcmax("--evals", "-1"), "evals"),
    ("funcmax-base-seed-negative", funcmax("--base-seed", "-1"), "base_seed"),
    ("funcmax-out-is-file", lambda ws, tmp: ["funcmax", "--seeds", "1", "--evals", "5", "--out", a_file(tmp)],
     "a_file"),
    ("funcmax-out-empty", lambda ws, tmp: ["funcmax", "--seeds", "1", "--evals", "5", "--out", ""], "--out"),
    # plot
    ("plot-missing-folder", lambda ws, tmp: ["plot", tmp / "none"], "none"),
    ("plot-a-file", lambda ws, tmp: ["plot", a_file(tmp)], "a_file"),
    ("plot-empty-folder", lambda ws, tmp: ["plot", tmp], "summary.json"),
    ("plot-garbage-summary", lambda ws, tmp: ["plot", write(tmp, "summary.json", "{oops").parent], "summary.json"),
    ("plot-garbage-checkpoints", lambda ws, tmp: ["plot", copy_with("nav_rvq", garbage_checkpoints)(ws, tmp)],
     "checkpoints.csv"),
    ("plot-garbage-episodes", lambda ws, tmp: ["plot", copy_with("nav_rvq", garbage_episodes)(ws, tmp)],
     "episodes.csv"),
    ("plot-out-is-file", lambda ws, tmp: ["plot", ws.folder("nav_rvq"), "--out", a_file(tmp)], "a_file"),
    ("plot-q4-agent-in-rvq-folder", lambda ws, tmp: ["plot", copy_with("nav_rvq", q4_into(ws))(ws, tmp)],
     "seed_000.npz"),
    ("plot-no-summary", lambda ws, tmp: ["plot", copy_with("nav_rvq", no_summary)(ws, tmp)], "summary.json"),
    # transfer
    ("transfer-missing-folder", lambda ws, tmp: ["transfer", tmp / "none", "--no-progress"], "none"),
    ("transfer-navigation-folder", lambda ws, tmp: ["transfer", ws.folder("nav_rvq"), "--out", tmp / "t",
                                                    "--no-progress"], "bar"),
    ("transfer-scale-0", lambda ws, tmp: ["transfer", ws.folder("bar_rvq"), "--bar-scale", "0"], "--bar-scale"),
    ("transfer-scale-nan", lambda ws, tmp: ["transfer", ws.folder("bar_rvq"), "--bar-scale", "nan"], "--bar-scale"),
    ("transfer-trials-negative", lambda ws, tmp: ["transfer", ws.folder("bar_rvq"), "--trials", "-1"], "--trials"),
    ("transfer-workers-negative", lambda ws, tmp: ["transfer", ws.folder("bar_rvq"), "--workers", "-3",
                                                   "--out", tmp / "t"], "workers"),
    ("transfer-slave-over-master", lambda ws, tmp: [
        "transfer", copy_with("bar_rvq", slave_over_master)(ws, tmp), "--trials", "0", "--engine", "fast",
        "--workers", "1", "--no-progress", "--out", tmp / "t"], "seed_000_master.npz"),
    ("transfer-bad-seed-name", lambda ws, tmp: [
        "transfer", copy_with("bar_rvq", bad_seed_name)(ws, tmp), "--trials", "0", "--engine", "reference",
        "--workers", "1", "--no-progress", "--out", tmp / "t"], "seed_x_master.npz"),
    ("transfer-corrupt-agent", lambda ws, tmp: [
        "transfer", copy_with("bar_rvq", corrupt_master)(ws, tmp), "--trials", "0", "--engine", "reference",
        "--workers", "1", "--no-progress", "--out", tmp / "t"], "seed_000_master.npz"),
    ("transfer-out-is-file", lambda ws, tmp: ["transfer", ws.folder("bar_rvq"), "--trials", "0", "--engine",
                                              "reference", "--workers", "1", "--no-progress", "--out", a_file(tmp)],
     "a_file"),
    # sweep
    ("sweep-spec-missing", lambda ws, tmp: ["sweep", tmp / "none.toml", "--out", tmp / "s"], "none.toml"),
    ("sweep-spec-not-utf8", lambda ws, tmp: ["sweep", write(tmp, "s.toml", NOT_UTF8), "--out", tmp / "s"],
     "s.toml"),
    ("sweep-spec-malformed", lambda ws, tmp: ["sweep", write(tmp, "s.toml", "[[["), "--out", tmp / "s"], "s.toml"),
    ("sweep-out-is-file", lambda ws, tmp: ["sweep", write(tmp, "s.toml", SPEC), "--out", a_file(tmp),
                                           "--backend", "serial", "--no-progress"], "a_file"),
    ("sweep-out-empty", lambda ws, tmp: ["sweep", write(tmp, "s.toml", SPEC), "--out", "", "--backend", "serial"],
     "--out"),
    ("sweep-workers-negative", lambda ws, tmp: ["sweep", write(tmp, "s.toml", SPEC), "--out", tmp / "s",
                                                "--workers", "-3", "--backend", "serial"], "workers"),
    ("sweep-summary-missing", lambda ws, tmp: ["sweep", "--summary", tmp / "none"], "none"),
    # reproduce and baseline
    ("reproduce-out-is-file", lambda ws, tmp: ["reproduce", "--quick", "--out", a_file(tmp)], "a_file"),
    ("reproduce-baselines-missing", lambda ws, tmp: ["reproduce", "--quick", "--out", tmp / "r", "--baselines",
                                                     tmp / "none"], "none"),
    ("reproduce-workers-negative", lambda ws, tmp: ["reproduce", "--quick", "--out", tmp / "r", "--workers", "-3"],
     "workers"),
    ("baseline-compare-missing", lambda ws, tmp: ["baseline", "compare", tmp / "none"], "none"),
    ("baseline-compare-a-file", lambda ws, tmp: ["baseline", "compare", a_file(tmp)], "a_file"),
    # argparse's own errors, on the same one line
    ("usage-no-command", lambda ws, tmp: [], "COMMAND"),
    ("usage-unknown-command", lambda ws, tmp: ["walk"], "walk"),
    ("usage-unknown-flag", nav("--bogus"), "--bogus"),
    ("usage-seeds-not-int", nav("--seeds", "x"), "--seeds"),
    ("usage-engine-unknown", lambda ws, tmp: ["reproduce", "--engine", "warp", "--out", tmp / "r"], "warp"),
    ("usage-config-no-task", lambda ws, tmp: ["config", "show"], "task"),
    # watch, suite, compile, config show, bench
    ("watch-missing-folder", lambda ws, tmp: ["watch", tmp / "none"], "none"),
    ("watch-empty-folder", lambda ws, tmp: ["watch", tmp], "summary.json"),
    ("watch-fps-0", lambda ws, tmp: ["watch", ws.folder("nav_rvq"), "--fps", "0", "--gif", tmp / "w.gif"], "--fps"),
    ("watch-fps-nan", lambda ws, tmp: ["watch", ws.folder("nav_rvq"), "--fps", "nan", "--gif", tmp / "w.gif"], "--fps"),
    ("watch-fps-inf", lambda ws, tmp: ["watch", ws.folder("nav_rvq"), "--fps", "inf", "--gif", tmp / "w.gif"], "--fps"),
    ("watch-fps-negative", lambda ws, tmp: ["watch", ws.folder("nav_rvq"), "--fps", "-1", "--gif", tmp / "w.gif"],
     "--fps"),
    ("watch-fps-not-a-number", lambda ws, tmp: ["watch", ws.folder("nav_rvq"), "--fps", "x", "--gif", tmp / "w.gif"],
     "--fps"),
    # the agent cannot be loaded: a flag refused only when the film is written would be refused too late to be seen
    ("watch-fps-tiny-before-replay", lambda ws, tmp: ["watch", copy_with("nav_rvq", corrupt_agent)(ws, tmp),
                                                      "--fps", "1e-300", "--gif", tmp / "w.gif"], "--fps"),
    ("watch-fps-huge-before-replay", lambda ws, tmp: ["watch", copy_with("nav_rvq", corrupt_agent)(ws, tmp),
                                                      "--fps", "5000", "--gif", tmp / "w.gif"], "--fps"),
    ("watch-seed-negative", lambda ws, tmp: ["watch", ws.folder("nav_rvq"), "--seed", "-1", "--gif", tmp / "w.gif"],
     "--seed"),
    ("watch-seed-absent", lambda ws, tmp: ["watch", ws.folder("nav_rvq"), "--seed", "7", "--gif", tmp / "w.gif"],
     "seed_007"),
    ("watch-gif-is-folder", lambda ws, tmp: ["watch", ws.folder("nav_rvq"), "--gif", tmp], "--gif"),
    ("watch-gif-under-file", lambda ws, tmp: ["watch", ws.folder("nav_rvq"), "--gif", a_file(tmp) / "w.gif"], "a_file"),
    ("watch-gif-not-gif", lambda ws, tmp: ["watch", ws.folder("nav_rvq"), "--gif", tmp / "w.png"], "w.png"),
    ("suite-seeds-0", lambda ws, tmp: ["suite", "--quick", "--seeds", "0", "--out", tmp / "s", "--no-progress"], "seeds"),
    ("suite-agents-empty", lambda ws, tmp: ["suite", "--quick", "--agents", ",", "--out", tmp / "s"], "--agents"),
    ("suite-agents-unknown", lambda ws, tmp: ["suite", "--quick", "--agents", "bogus", "--out", tmp / "s",
                                              "--no-progress"], "bogus"),
    ("suite-workers-negative", lambda ws, tmp: ["suite", "--quick", "--workers", "-3", "--out", tmp / "s"], "workers"),
    ("suite-out-is-file", lambda ws, tmp: ["suite", "--quick", "--out", a_file(tmp)], "a_file"),
    ("compile-workers-negative", lambda ws, tmp: ["compile", "--workers", "-3"], "workers"),
    ("config-show-unknown-task", lambda ws, tmp: ["config", "show", "walking"], "walking"),
    ("config-show-unknown-agent", lambda ws, tmp: ["config", "show", "navigation", "--agent", "bogus"], "bogus"),
    ("bench-unknown-task", lambda ws, tmp: ["bench", "--task", "walking"], "walking"),
]
