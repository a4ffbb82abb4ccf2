"""A user's own env through the command line: ``rvq train gym:MODULE:ID`` in their folder, then ``rvq watch``.

The training runs the installed console script in a subprocess, in a temporary working
directory that holds the module: the script's own folder, not the working directory, is
first on its ``sys.path``, which is the case a user meets.
"""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import rvq
from rvq.runs.episodes import CycleWatch

SCRIPT = Path(sys.executable).parent / "rvq"
SRC = Path(rvq.__file__).resolve().parents[1]  # the rvq these tests import, not another checkout's

MODULE = '''
import gymnasium as gym
import numpy as np


class Slide(gym.Env):
    """A bead on a rail: the action pushes it, and with frozen=True nothing moves it (a stuck robot)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, render_mode=None, frozen=False):
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.render_mode, self.frozen = render_mode, frozen

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = 0.0 if self.frozen else float(self.np_random.uniform(-0.5, 0.5))
        return np.array([self.x, 0.0]), {}

    def step(self, action):
        if not self.frozen:
            self.x = float(np.clip(self.x + 0.1 * float(action[0]), -1.0, 1.0))
        return np.array([self.x, 0.0]), -abs(self.x - 0.5) - 0.1 * abs(float(action[0])), False, False, {}

    def render(self):
        frame = np.full((120, 240, 3), 255, np.uint8)
        col = int((self.x + 1.0) * 119.5)
        frame[56:64, max(col - 3, 0):col + 4] = (200, 30, 30)
        return frame


class NeedsRenderer(Slide):
    """Slide whose frames need a package that is not installed, as classic_control's need pygame."""

    def render(self):
        raise gym.error.DependencyNotInstalled('pygame is not installed, run `pip install "gymnasium[classic_control]"`')


gym.register("Slide-v0", entry_point=Slide, max_episode_steps=30)
gym.register("NeedsRenderer-v0", entry_point=NeedsRenderer, max_episode_steps=30)
gym.register("Stuck-v0", entry_point=Slide, kwargs={"frozen": True}, max_episode_steps=30)
'''

BUDGET = ["--seeds", "1", "--episodes", "4", "--set", "eval_every=2", "--set", "eval_episodes=1",
          "--engine", "reference", "--workers", "1", "--no-progress"]


def rvq_script(argv, cwd):
    """The console script in ``cwd``, importing this checkout's rvq."""
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    return subprocess.run([str(SCRIPT), *argv], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def user_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("user")
    (folder / "slide.py").write_text(MODULE)
    return folder


@pytest.fixture(scope="module")
def slide_run(user_folder):
    done = rvq_script(["train", "gym:slide:Slide-v0", *BUDGET, "--out", "run"], user_folder)
    return user_folder / "run", done


def test_train_imports_the_module_from_the_working_directory(slide_run):
    out, done = slide_run
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    assert (out / "summary.json").is_file() and (out / "agents" / "seed_000.npz").is_file()
    assert 'env_id = "slide:Slide-v0"' in (out / "config.toml").read_text()
    assert done.stderr.strip().splitlines()[-1].startswith("slide:Slide-v0 rvq: ")


@pytest.mark.parametrize("source, needles", [
    (None, ["imports module 'absent'", "neither in the working directory", "registers ID"]),
    ("x = 1 / 0\n", ["importing module 'absent'", "ZeroDivisionError: division by zero", "absent.py, line 1"]),
    ("def f(:\n", ["importing module 'absent'", "SyntaxError", "absent.py, line 1"]),
])
def test_a_missing_or_broken_module_is_one_line_and_code_2(tmp_path, source, needles):
    if source is not None:
        (tmp_path / "absent.py").write_text(source)
    done = rvq_script(["train", "gym:absent:Slide-v0", *BUDGET, "--out", "run"], tmp_path)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rvq: error: "), done.stderr
    for needle in needles:
        assert needle in lines[0]
    assert not (tmp_path / "run").exists()


def test_a_module_that_registers_another_id_is_one_line(user_folder, tmp_path):
    done = rvq_script(["train", "gym:slide:Nothing-v0", *BUDGET, "--out", str(tmp_path / "run")], user_folder)
    assert done.returncode == 2
    assert done.stderr.startswith("rvq: error: cannot make Gymnasium environment 'slide:Nothing-v0'")
    assert len(done.stderr.strip().splitlines()) == 1


def frames_of(gif):
    with Image.open(gif) as im:
        return im.n_frames, im.size


def test_watch_of_an_env_whose_renderer_is_missing_is_one_line_and_code_2(user_folder, tmp_path):
    done = rvq_script(["train", "gym:slide:NeedsRenderer-v0", *BUDGET, "--out", "needs"], user_folder)
    assert done.returncode == 0, done.stderr
    watched = rvq_script(["watch", "needs", "--gif", str(tmp_path / "never.gif")], user_folder)
    assert watched.returncode == 2 and "Traceback" not in watched.stderr
    assert watched.stderr.strip().splitlines()[-1] == (
        'rvq: error: slide:NeedsRenderer-v0 cannot draw its frames here: pygame is not installed, run '
        '`pip install "gymnasium[classic_control]"`')
    assert not (tmp_path / "never.gif").exists()


def test_watch_films_a_gym_run(slide_run, tmp_path):
    out, done = slide_run
    assert done.returncode == 0, done.stderr
    gif = tmp_path / "slide.gif"
    watched = rvq_script(["watch", "run", "--gif", str(gif)], out.parent)
    assert watched.returncode == 0, watched.stderr
    line = watched.stderr.strip().splitlines()[-1]
    assert line.startswith("seed 0: slide:Slide-v0: return ") and str(gif) in line
    n = int(line.rsplit("(", 1)[1].split()[0])
    assert frames_of(gif) == (n, (240, 120))  # each frame its own: the step counter tells them apart
    assert 2 <= n <= 31  # the reset and at most the time limit's 30 steps


def test_watch_stops_a_loop_and_says_so(user_folder, tmp_path):
    out = tmp_path / "stuck"
    done = rvq_script(["train", "gym:slide:Stuck-v0", *BUDGET, "--out", str(out)], user_folder)
    assert done.returncode == 0, done.stderr
    watched = rvq_script(["watch", str(out), "--gif", str(tmp_path / "stuck.gif")], user_folder)
    assert watched.returncode == 0, watched.stderr
    # the bead never moves: the reset's observation comes round at steps 1 and 2
    assert "in 2 steps, stopped: from step 0 the same 1-step loop came round twice" in watched.stderr
    assert frames_of(tmp_path / "stuck.gif")[0] == 3
    whole = rvq_script(["watch", str(out), "--whole", "--gif", str(tmp_path / "whole.gif")], user_folder)
    assert whole.returncode == 0 and "stopped" not in whole.stderr and "in 30 steps" in whole.stderr
    assert frames_of(tmp_path / "whole.gif")[0] == 31


def test_cycle_watch_waits_for_the_loop_to_come_round_twice():
    def stop_at(observations):
        watch = CycleWatch()
        for t, obs in enumerate(observations):
            if watch(np.array(obs, dtype=np.float64)):
                return t, watch.cycle
        return None, watch.cycle

    assert stop_at([[0], [0], [0], [0]]) == (2, (0, 1))
    assert stop_at([[5], [1], [2], [1], [2], [1], [9]]) == (5, (1, 2))
    # one repetition is not a loop: the next observation differs from the one after the first visit
    assert stop_at([[1], [2], [1], [3], [1], [4]]) == (None, None)
    assert stop_at([[0.1], [0.2], [0.3]]) == (None, None)
