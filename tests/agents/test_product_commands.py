"""Commands over every action dimension: the ``product`` layout, per-dimension counts, their checks and files."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.spaces import Box

from rvq.agents import CommandSet, QConfig, RVQConfig, SRVQConfig, load_agent, make_agent
from rvq.agents.checked import load_run_agent
from rvq.config import from_mapping, parse_overrides
from rvq.errors import CheckpointError, ConfigError
from tests.agents.loops import drive
from tests.same_bits import assert_same_bits

OBS = Box(-1.0, 1.0, (2,))
PLANE = Box(np.array([-1.0, 0.0], np.float32), np.array([1.0, 3.0], np.float32))
KINDS = {"q": QConfig, "srv": SRVQConfig, "rvq": RVQConfig}


class PointMass(gym.Env):
    """A point in [-1, 1]^2 pushed by a 2-D action toward a goal off both axes: both coordinates matter."""

    GOAL = np.array([0.55, -0.45])

    def __init__(self):
        self.observation_space = Box(-1.0, 1.0, (2,), np.float32)
        self.action_space = Box(-1.0, 1.0, (2,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.p, self.t = self.np_random.uniform(-0.9, 0.0, 2), 0
        return self.p.astype(np.float32), {}

    def step(self, action):
        self.p = np.clip(self.p + 0.15 * np.asarray(action, dtype=np.float64), -1.0, 1.0)
        self.t += 1
        reached = bool(np.linalg.norm(self.p - self.GOAL) < 0.2)
        return self.p.astype(np.float32), 1.0 if reached else -0.05, reached, self.t >= 40, {}


# --- the layouts' sub-boxes -------------------------------------------------------------


def test_a_list_of_parts_cuts_each_dimension_worked_by_hand():
    # [-1, 1] x [0, 3] cut 2 x 3: parts of width 1 and 1, in C order (dimension 1 fastest)
    for layout in ("grid", "product"):
        cs = make_agent("q", OBS, PLANE, {"command_layout": layout, "commands": [2, 3]}).commands
        np.testing.assert_allclose(cs.centres, [[-0.5, 0.5], [-0.5, 1.5], [-0.5, 2.5],
                                                [0.5, 0.5], [0.5, 1.5], [0.5, 2.5]], atol=1e-15)
        np.testing.assert_allclose(cs.half_widths, np.full((6, 2), 0.5))


def test_one_integer_cuts_every_dimension_under_product_and_dimension_0_under_grid():
    product = make_agent("q", OBS, PLANE, {"command_layout": "product", "commands": 3}).commands
    # widths 2/3 and 1: centres -2/3, 0, 2/3 by 0.5, 1.5, 2.5; half-widths 1/3 and 1/2
    thirds, halves = [-2 / 3, 0.0, 2 / 3], [0.5, 1.5, 2.5]
    np.testing.assert_allclose(product.centres, [[a, b] for a in thirds for b in halves], atol=1e-15)
    np.testing.assert_allclose(product.half_widths, [[1 / 3, 0.5]] * 9)
    grid = make_agent("q", OBS, PLANE, {"command_layout": "grid", "commands": 4}).commands
    # the layout saved agents use: four parts of dimension 0, dimension 1 whole (centre 1.5, half-width 1.5)
    np.testing.assert_array_equal(grid.centres, [[-0.75, 1.5], [-0.25, 1.5], [0.25, 1.5], [0.75, 1.5]])
    np.testing.assert_array_equal(grid.half_widths, [[0.25, 1.5]] * 4)


def test_bounds_centres_span_each_cut_dimension_from_bound_to_bound_worked_by_hand():
    # [-1, 1] x [0, 3], 2 x 3 commands: spacings 2 and 1.5, half a spacing wide; C order as for cells
    cs = make_agent("q", OBS, PLANE, {"command_layout": "product", "commands": [2, 3],
                                      "command_centres": "bounds"}).commands
    np.testing.assert_allclose(cs.centres, [[-1.0, 0.0], [-1.0, 1.5], [-1.0, 3.0],
                                            [1.0, 0.0], [1.0, 1.5], [1.0, 3.0]], atol=1e-15)
    np.testing.assert_allclose(cs.half_widths, [[1.0, 0.75]] * 6)
    # one integer under grid: four along dimension 0 (spacing 2/3), dimension 1 whole at its centre as for cells
    grid = make_agent("q", OBS, PLANE, {"command_layout": "grid", "commands": 4, "command_centres": "bounds"}).commands
    np.testing.assert_allclose(grid.centres, [[-1.0, 1.5], [-1 / 3, 1.5], [1 / 3, 1.5], [1.0, 1.5]], atol=1e-15)
    np.testing.assert_allclose(grid.half_widths, [[1 / 3, 1.5]] * 4)
    # the end commands' centres are the box's corners, reached at offset 0; their outer halves clip to the box
    np.testing.assert_array_equal(grid.to_action(0, np.zeros(2)), np.float32([-1.0, 1.5]))
    np.testing.assert_array_equal(grid.to_action(3, np.array([0.7, 0.0])), np.float32([1.0, 1.5]))
    assert grid.locate(np.array([0.9, 1.5]))[0] == 3


def test_headings_ignore_the_centres_and_a_wrong_word_is_refused_in_one_line():
    line = Box(-1.0, 1.0, (1,))
    a, b = (make_agent("q", OBS, line, {"command_layout": "headings", "command_centres": c}).commands
            for c in ("cells", "bounds"))
    np.testing.assert_array_equal(a.centres, b.centres)
    np.testing.assert_array_equal(a.half_widths, b.half_widths)
    with pytest.raises(ConfigError, match="command_centres must be one of 'cells', 'bounds'"):
        from_mapping(QConfig, {"command_centres": "edges"})


def test_on_a_one_dimensional_action_product_and_grid_are_the_same_commands():
    line = Box(-2.0, 2.0, (1,))
    a, b = (make_agent("rvq", OBS, line, {"command_layout": layout, "commands": 5}).commands
            for layout in ("grid", "product"))
    np.testing.assert_array_equal(a.centres, b.centres)
    np.testing.assert_array_equal(a.half_widths, b.half_widths)


@pytest.mark.parametrize("command", range(12))
def test_locate_inverts_to_action_for_every_product_command(command):
    cs = CommandSet.of_layout("product", (3, 2, 2), [-2.0, 0.0, 0.5], [2.0, 1.0, 1.0])
    assert cs.n == 12
    for offset in ([0.0, 0.0, 0.0], [0.5, -0.5, 0.25], [-0.75, 0.75, -0.5]):
        a = cs.to_action(command, np.array(offset))
        got_command, got_offset = cs.locate(a)
        assert got_command == command
        np.testing.assert_allclose(got_offset, offset, atol=1e-6)  # the action is float32


# --- settings that no action takes --------------------------------------------------------


@pytest.mark.parametrize("config, needles", [
    ({"commands": 0, "command_layout": "product"}, ["commands must be a positive integer", "got 0"]),
    ({"commands": [3, 0], "command_layout": "product"}, ["list of positive integers", "[3, 0]"]),
    ({"commands": [], "command_layout": "grid"}, ["list of positive integers", "[]"]),
    ({"commands": [3, 3]}, ["'headings' takes one number", "command_layout = 'product'"]),  # the default layout
    ({"commands": [40, 40], "command_layout": "grid"}, ["1600 commands", "more than 1024", "fewer parts"]),
    ({"commands": 2000, "command_layout": "grid"}, ["2000", "more than 1024"]),
])
def test_bad_counts_are_refused_with_what_to_set(config, needles):
    for build in (lambda: from_mapping(QConfig, config), lambda: make_agent("srv", OBS, PLANE, config)):
        with pytest.raises(ConfigError) as err:
            build()
        for needle in needles:
            assert needle in str(err.value), (needle, str(err.value))


@pytest.mark.parametrize("config, act, needles", [
    ({"commands": [3, 3, 3], "command_layout": "product"}, PLANE, ["3 counts for a 2-D action", "commands = [3, 3]"]),
    ({"commands": [4], "command_layout": "grid"}, PLANE, ["1 counts for a 2-D action"]),
    ({"commands": 11, "command_layout": "product"}, Box(-1.0, 1.0, (3,)), ["[11, 11, 11] make 1331 commands"]),
    ({"commands": 4}, PLANE, ["'headings' needs a 1-D action", "command_layout = 'product'"]),
])
def test_counts_that_do_not_fit_the_action_are_refused_when_the_agent_is_built(config, act, needles):
    with pytest.raises(ConfigError) as err:
        make_agent("rvq", OBS, act, config)
    for needle in needles:
        assert needle in str(err.value), (needle, str(err.value))


def test_a_list_of_counts_parses_from_set_and_toml():
    from rvq.experiments.gym_task import GymTaskConfig

    cfg = from_mapping(GymTaskConfig, parse_overrides(["rvq.commands=[3,3]", "rvq.command_layout=product"]))
    assert cfg.rvq.commands == (3, 3) and cfg.rvq.command_layout == "product"
    assert from_mapping(GymTaskConfig, parse_overrides(["q.commands=5"])).q.commands == 5
    with pytest.raises(ConfigError, match="commands"):
        from_mapping(GymTaskConfig, parse_overrides(["srv.commands=[3, 1.5]"]))


# --- saved agents -------------------------------------------------------------------------


def trained(kind, config, steps=300, seed=1, engine="reference"):
    env = PointMass()
    agent = make_agent(kind, env.observation_space, env.action_space, config, seed=seed, engine=engine)
    drive(agent, env, steps, seed=seed + 10, trace=[])
    return agent


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_an_agent_with_a_list_of_counts_saves_and_loads(kind, tmp_path):
    config = KINDS[kind](commands=(3, 2), command_layout="product", grid=(5, 5))
    agent = trained(kind, config)
    path = tmp_path / "agent.npz"
    agent.save(path, role="robot")
    loaded = load_agent(path, engine="reference")
    assert loaded.config == agent.config and loaded.config.commands == (3, 2)
    np.testing.assert_array_equal(loaded.commands.centres, agent.commands.centres)
    for name, table in agent.arrays().items():
        np.testing.assert_array_equal(loaded.arrays()[name], table, err_msg=name)
    rng = np.random.default_rng(4)
    for _ in range(30):
        obs = rng.uniform(-1, 1, 2).astype(np.float32)
        np.testing.assert_array_equal(loaded.greedy(obs), agent.greedy(obs))
    # a run's reader compares the counts of its config.toml with the file's
    checked = dict(kind=kind, role="robot", obs_dims=2, act_dims=2, engine="reference")
    assert load_run_agent(path, config=config, **checked).config.commands == (3, 2)
    with pytest.raises(CheckpointError, match="commands is \\[3, 2\\] in the agent file, \\[3, 3\\] in config.toml"):
        load_run_agent(path, config=KINDS[kind](commands=(3, 3), command_layout="product", grid=(5, 5)), **checked)
    with pytest.raises(CheckpointError, match="command_centres is 'cells' in the agent file, 'bounds' in config.toml"):
        load_run_agent(path, config=dataclasses.replace(config, command_centres="bounds"), **checked)


# --- both engines -------------------------------------------------------------------------


@pytest.mark.parametrize("kind, extra", [("q", {}), ("srv", {"tilings": 2}), ("rvq", {"q_step": "normalised"}),
                                         ("rvq", {"commands": (2, 4), "q_features": "cell"})])
def test_compiled_and_interpreted_agents_agree_on_product_commands(kind, extra):
    pytest.importorskip("numba", reason="the compiled agent needs numba (pip install -e '.[fast]')")
    config = KINDS[kind](**{"command_layout": "product", "commands": 3, "grid": (7, 7), **extra})
    traces, agents = [], []
    for engine in ("fast", "reference"):
        env = PointMass()
        agent = make_agent(kind, env.observation_space, env.action_space, config, seed=7, engine=engine)
        traces.append([])
        drive(agent, env, 400, seed=3, trace=traces[-1])
        agents.append(agent)
    actions = np.array(traces[0])
    assert_same_bits(actions, np.array(traces[1]), "actions")
    assert_same_bits(agents[0].arrays(), agents[1].arrays(), "tables")
    assert np.any(agents[0].q != config.q_init)
    # the commands moved both coordinates: each took more than one value of its command centres
    chosen = [agents[1].commands.locate(a)[0] for a in actions]
    centres = agents[1].commands.centres[chosen]
    assert len(np.unique(centres[:, 0])) > 1 and len(np.unique(centres[:, 1])) > 1
