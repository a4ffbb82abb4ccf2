"""The command agents (Q, SRV-Q, RVQ): actions, eq. (20), eq. (22), commands, greedy, save/load."""

import json
import struct
import zipfile

import numpy as np
import pytest
from gymnasium.spaces import Box, Discrete
from hypothesis import given, settings
from hypothesis import strategies as st

from rvq.agents import CommandSet, QAgent, RVQAgent, SRVQAgent, load_agent, make_agent
from rvq.errors import CheckpointError, ConfigError

# Hypothesis runs derandomized (the same examples every run), without a deadline (no timed
# tests) and without writing an example database into the shared checkout.
SEEDED = settings(derandomize=True, database=None, deadline=None)

OBS = Box(-1.0, 1.0, (2,))
ACT = Box(-1.0, 1.0, (1,))
KINDS = ["q", "srv", "rvq"]


def run_episode(agent, seed, steps=60):
    """act/update on seeded random observations; returns the actions taken."""
    rng = np.random.default_rng(seed)
    obs = rng.uniform(-1, 1, 2).astype(np.float32)
    actions = []
    for _ in range(steps):
        a = agent.act(obs)
        actions.append(a)
        nxt = rng.uniform(-1, 1, 2).astype(np.float32)
        agent.update(obs, a, float(rng.uniform(-1, 1)), nxt, bool(rng.random() < 0.05), False)
        obs = nxt
    return np.array(actions)


# --- actions --------------------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_actions_are_float32_and_in_the_box(kind):
    agent = make_agent(kind, OBS, ACT, seed=0)
    rng = np.random.default_rng(1)
    for _ in range(300):
        obs = rng.uniform(-1, 1, 2).astype(np.float32)
        for a in (agent.act(obs), agent.greedy(obs)):
            assert a.dtype == np.float32 and a.shape == (1,)
            assert ACT.contains(a)
        agent.update(obs, a, float(rng.uniform(-1, 1)), rng.uniform(-1, 1, 2).astype(np.float32), False, False)


@pytest.mark.parametrize("kind", KINDS)
def test_same_seed_same_actions(kind):
    first = run_episode(make_agent(kind, OBS, ACT, seed=5), seed=11)
    second = run_episode(make_agent(kind, OBS, ACT, seed=5), seed=11)
    other = run_episode(make_agent(kind, OBS, ACT, seed=6), seed=11)
    np.testing.assert_array_equal(first, second)
    assert not np.array_equal(first, other)


def test_generator_is_accepted_as_seed():
    a = run_episode(make_agent("rvq", OBS, ACT, seed=np.random.default_rng(3)), seed=2)
    b = run_episode(make_agent("rvq", OBS, ACT, seed=np.random.default_rng(3)), seed=2)
    np.testing.assert_array_equal(a, b)


# --- eq. (20) -------------------------------------------------------------------------

HERE = np.array([0.1, 0.3])  # grid 9 x 5 over [-1, 1]^2: x cell 1.1 / (2/9) = 4.95 -> 4, y 1.3 / 0.4 -> 3
THERE = np.array([0.5, -0.5])  # x 1.5 / (2/9) = 6.75 -> 6, y 0.5 / 0.4 = 1.25 -> 1


def prepared(kind, **config):
    # the hand computations below use the paper's Q-table over the home cell
    agent = make_agent(kind, OBS, ACT, {"q_features": "cell", **config}, seed=0)
    assert agent.fcmac.home(HERE) == 4 * 5 + 3 == 23
    assert agent.fcmac.home(THERE) == 6 * 5 + 1 == 31
    agent.q[31] = [0.2, 1.0, -0.3, 0.4]
    agent.q[23] = [0.6, 0.1, 0.0, 0.0]
    return agent


@pytest.mark.parametrize("kind", KINDS)
def test_update_follows_eq20_at_the_home_cell(kind):
    agent = prepared(kind)
    before = agent.q.copy()
    # action 0.0 is command 0 (heading 0); alpha 0.5, gamma 0.95, V(X') = max Q(31, .) = 1.0
    # Q(23, 0) <- 0.5 * 0.6 + 0.5 * (0.3 + 0.95 * 1.0) = 0.3 + 0.625 = 0.925
    agent.update(HERE, np.array([0.0], np.float32), 0.3, THERE, False, False)
    assert agent.q[23, 0] == pytest.approx(0.925, abs=1e-12)
    changed = np.argwhere(agent.q != before)
    np.testing.assert_array_equal(changed, [[23, 0]])


@pytest.mark.parametrize("kind", KINDS)
def test_update_at_a_terminal_state_ignores_the_next_value(kind):
    agent = prepared(kind)
    # command 1 (heading 0.5): Q(23, 1) <- 0.5 * 0.1 + 0.5 * 0.3 = 0.2
    agent.update(HERE, np.array([0.5], np.float32), 0.3, THERE, True, False)
    assert agent.q[23, 1] == pytest.approx(0.2, abs=1e-12)


def test_update_with_the_behaviour_target():
    agent = prepared("q", target="behaviour", epsilon=0.1)
    # V(X') = 0.9 * 1.0 + 0.1 * mean(0.2, 1.0, -0.3, 0.4) = 0.9 + 0.0325 = 0.9325
    # Q(23, 0) <- 0.3 + 0.5 * (0.3 + 0.95 * 0.9325) = 0.3 + 0.5 * 1.185875 = 0.8929375
    agent.update(HERE, np.array([0.0], np.float32), 0.3, THERE, False, False)
    assert agent.q[23, 0] == pytest.approx(0.8929375, abs=1e-12)


def test_update_after_act_uses_the_chosen_command():
    for kind in KINDS:
        agent = prepared(kind)
        agent.q[23] = 0.6  # every command has the same old value, so any choice gives 0.925
        before = agent.q.copy()
        a = agent.act(HERE)
        agent.update(HERE, a, 0.3, THERE, False, False)
        changed = np.argwhere(agent.q != before)
        assert changed.shape == (1, 2) and changed[0, 0] == 23
        assert agent.q[23, changed[0, 1]] == pytest.approx(0.925, abs=1e-12)


def test_moved_only_q_update_skips_a_bump():
    agent = prepared("q", q_update="moved")
    before = agent.q.copy()
    agent.update(HERE, np.array([0.0], np.float32), -1.0, HERE, False, False)
    np.testing.assert_array_equal(agent.q, before)
    agent.update(HERE, np.array([0.0], np.float32), 0.3, THERE, False, False)
    assert agent.q[23, 0] == pytest.approx(0.925)


# --- eq. (22) -------------------------------------------------------------------------

# Grid 4 x 4 over [-1, 1]^2: centres at -0.75, -0.25, 0.25, 0.75 in each dimension.
# The unit acts at the centre of cell 0 and the next observation (0.5, 0.375) lies at
# u = (2.5, 2.25) cells from the first centre, so its memberships are
#   cell (2,2) = 10: 0.5 * 0.75 = 0.375    cell (2,3) = 11: 0.5 * 0.25 = 0.125
#   cell (3,2) = 14: 0.375                 cell (3,3) = 15: 0.125
# With V(10), V(11), V(14), V(15) = 1, 2, 3, 4 (greedy values of the Q rows):
#   V_hat(x') = 0.375 * 1 + 0.125 * 2 + 0.375 * 3 + 0.125 * 4 = 2.25
# and V_hat(x) = V(0) = 5 (the Q updates of command 1 stay below Q(0, 3) = 5).
START = np.array([-0.75, -0.75])
NEXT = np.array([0.5, 0.375])


def rvq_case(reinforcement):
    agent = make_agent("rvq", OBS, ACT, {"grid": [4, 4], "reinforcement": reinforcement, "q_features": "cell",
                                         "srrv_alpha": 0.5, "srrv_beta": 2.0, "r_max_refresh": 0.0}, seed=0)
    assert agent.fcmac.home(START) == 0 and agent.fcmac.home(NEXT) == 14
    for cell, value in zip((10, 11, 14, 15), (1.0, 2.0, 3.0, 4.0)):
        agent.q[cell] = [0.0, value, 0.0, 0.0]
    agent.q[0] = [0.0, 0.2, 0.0, 5.0]
    assert agent.value(NEXT) == pytest.approx(2.25)
    assert agent.value(START) == pytest.approx(5.0)
    return agent


def command1(offset):
    # command 1 is centred on 0.5 with half-width 0.25; these offsets are exact in float32
    return np.array([0.5 + 0.25 * offset], np.float32)


# (offset, reward, terminated) -> expected (mu, r_max, v) of unit (cell 0, command 1)
# alpha = 0.5, beta = 2
CASES = {
    # paper: r_s = V_hat(x') = 2.25, or the reward at a terminal state
    "paper": [
        ((0.25, 0.1, False), (0.25, 2.25, 0.0)),  # first trial: recorded, v unchanged
        ((0.5, 1.0, True), (0.25, 2.25, 0.625)),  # r_s = 1 worse: v += 0.5 * 1.25
        ((-0.25, 3.5, True), (-0.25, 3.5, 0.25)),  # r_s = 3.5 better: v += 0.5 * 1.25 - 2 * 0.5
    ],
    # td: r_s = r + 0.95 * 2.25 = r + 2.1375 (r alone at a terminal state)
    "td": [
        ((0.25, 0.1, False), (0.25, 2.2375, 0.0)),
        ((0.5, -0.4, False), (0.25, 2.2375, 0.25)),  # 1.7375: v += 0.5 * 0.5
        ((-0.25, 0.6, False), (-0.25, 2.7375, -0.5)),  # 2.7375: v += 0.25 - 2 * 0.5
        ((0.5, 5.0, True), (0.5, 5.0, -0.86875)),  # 5.0: v += 0.5 * 2.2625 - 2 * 0.75
    ],
    # advantage: r_s = r + 2.1375 - 5 = r - 2.8625 (r - 5 at a terminal state)
    "advantage": [
        ((0.25, 0.1, False), (0.25, -2.7625, 0.0)),
        ((0.5, -0.4, False), (0.25, -2.7625, 0.25)),  # -3.2625
        ((-0.25, 0.6, False), (-0.25, -2.2625, -0.5)),  # -2.2625
        ((0.5, 5.0, True), (0.5, 0.0, -0.86875)),  # 0.0: v += 0.5 * 2.2625 - 2 * 0.75
    ],
}


@pytest.mark.parametrize("reinforcement", sorted(CASES))
def test_rvq_unit_follows_eq22(reinforcement):
    agent = rvq_case(reinforcement)
    for (offset, reward, terminated), (mu, r_max, v) in CASES[reinforcement]:
        agent.update(START, command1(offset), reward, NEXT, terminated, False)
        assert agent.srrv_mu[0, 1, 0] == pytest.approx(mu, abs=1e-12)
        assert agent.srrv_r_max[0, 1] == pytest.approx(r_max, abs=1e-12)
        assert agent.srrv_v[0, 1, 0] == pytest.approx(v, abs=1e-12)
        assert agent.q[0, 3] == 5.0 and agent.q[0, 1] < 5.0  # V(0) stayed 5
    # no other unit was touched
    others = np.ones(agent.srrv_r_max.shape, bool)
    others[0, 1] = False
    assert np.all(agent.srrv_r_max[others] == -np.inf)
    assert np.all(agent.srrv_mu[others] == 0.0) and np.all(agent.srrv_v[others] == 0.0)


def test_rvq_greedy_acts_at_the_recorded_mean():
    agent = rvq_case("td")
    agent.update(START, command1(-0.5), 0.1, NEXT, False, False)
    agent.q[0] = [0.0, 9.0, 0.0, 0.0]  # make command 1 the greedy one
    np.testing.assert_array_equal(agent.greedy(START), command1(-0.5))


def test_rvq_r_max_decay_in_the_agent():
    agent = make_agent("rvq", OBS, ACT, {"grid": [4, 4], "reinforcement": "td", "r_max_decay": 0.5,
                                         "q_features": "cell", "r_max_refresh": 0.0}, seed=0)
    agent.update(START, command1(0.0), 1.0, NEXT, True, False)  # record r_max = 1
    agent.update(START, command1(0.5), 0.2, NEXT, True, False)  # worse: r_max <- 1 - 0.5 * 0.8 = 0.6
    assert agent.srrv_r_max[0, 1] == pytest.approx(0.6)
    assert agent.srrv_mu[0, 1, 0] == 0.0


def test_srv_unit_step_hand_computed():
    agent = make_agent("srv", OBS, ACT, {"grid": [4, 4], "q_features": "cell", "reinforcement": "td",
                                         "srv_alpha": 0.1}, seed=0)
    # Q is zero, so r_s = r + 0.95 * 0 = 0.5 (td), mapped from [-1, 1] to 0.75;
    # r_hat = 0, sigma = 1, mu = 0, offset 0.25:
    # w <- 0 + 0.1 * 0.75 * (0.25 - 0) / 1 = 0.01875;  v <- 0 + 0.1 * (0.75 - 0) = 0.075
    agent.update(START, command1(0.25), 0.5, NEXT, False, False)
    assert agent.srv_w[0, 1, 0] == pytest.approx(0.01875)
    assert agent.srv_v[0, 1] == pytest.approx(0.075)
    assert np.count_nonzero(agent.srv_w) == 1 and np.count_nonzero(agent.srv_v) == 1


# --- commands -------------------------------------------------------------------------


def test_four_headings():
    cs = CommandSet.headings(4, -1.0, 1.0)
    np.testing.assert_allclose(cs.centres[:, 0], [0.0, 0.5, -1.0, -0.5])
    np.testing.assert_allclose(cs.half_widths[:, 0], [0.25] * 4)
    assert make_agent("q", OBS, ACT).commands.centres[:, 0].tolist() == [0.0, 0.5, -1.0, -0.5]
    # heading sectors wrap around +-1: command 2 (centred on -1) at offset -0.5 is 0.875
    assert cs.to_action(2, np.array([-0.5]))[0] == pytest.approx(0.875)
    assert cs.to_action(2, np.array([0.5]))[0] == pytest.approx(-0.875)
    command, offset = cs.locate(np.array([0.875]))
    assert command == 2 and offset[0] == pytest.approx(-0.5)
    # offsets beyond the sector are clipped to its edge
    assert cs.to_action(0, np.array([3.0]))[0] == pytest.approx(0.25)


@SEEDED
@given(st.integers(0, 3), st.floats(-0.99, 0.99))
def test_locate_inverts_to_action_for_headings(command, offset):
    cs = CommandSet.headings(4, -1.0, 1.0)
    got_command, got_offset = cs.locate(cs.to_action(command, np.array([offset])))
    assert got_command == command
    assert got_offset[0] == pytest.approx(offset, abs=1e-5)


@SEEDED
@given(st.integers(0, 5), st.lists(st.floats(-0.99, 0.99), min_size=3, max_size=3))
def test_locate_inverts_to_action_for_grids(command, offset):
    cs = CommandSet.grid([-2.0, 0.0, 0.5], [2.0, 1.0, 1.0], [3, 2, 1])
    assert cs.n == 6
    a = cs.to_action(command, np.array(offset))
    assert np.all(a >= cs.low) and np.all(a <= cs.high)
    got_command, got_offset = cs.locate(a)
    assert got_command == command
    np.testing.assert_allclose(got_offset, offset, atol=1e-5)


# --- greedy ---------------------------------------------------------------------------


def test_greedy_unstick_tries_the_next_best_command():
    agent = make_agent("q", OBS, ACT, {"greedy_unstick": True}, seed=0)
    home = agent.fcmac.home(HERE)
    agent.q[home] = [0.1, 0.4, 0.3, 0.2]  # order of preference: 1, 2, 3, 0
    picks = [agent.commands.locate(agent.greedy(HERE))[0] for _ in range(5)]
    assert picks == [1, 2, 3, 0, 1]
    # a new observation starts afresh with the best command there
    agent.q[agent.fcmac.home(THERE)] = [0.0, 0.0, 0.0, 1.0]
    assert agent.commands.locate(agent.greedy(THERE))[0] == 3
    assert agent.commands.locate(agent.greedy(HERE))[0] == 1


def test_greedy_is_the_policy_as_learned_by_default():
    # the aid is off unless asked for: greedy() and predict(deterministic=True) repeat the best command
    agent = make_agent("q", OBS, ACT, seed=0)
    assert agent.config.greedy_unstick is False
    agent.q[agent.fcmac.home(HERE)] = [0.1, 0.4, 0.3, 0.2]
    picks = [agent.commands.locate(agent.greedy(HERE))[0] for _ in range(4)]
    assert picks == [1, 1, 1, 1]


def test_predict_deterministic_is_the_plain_greedy_action():
    # what SB3's evaluate_policy calls: a stuck robot keeps its best command, as the policy learned it
    agent = make_agent("rvq", OBS, ACT, seed=0)
    agent.q[agent.fcmac.home(HERE)] = [0.1, 0.4, 0.3, 0.2]
    actions = [agent.predict(HERE, deterministic=True)[0] for _ in range(3)]
    assert all(np.array_equal(a, agent.greedy(HERE)) for a in actions)
    assert {agent.commands.locate(a)[0] for a in actions} == {1}


def test_reset_forgets_the_greedy_record():
    agent = make_agent("q", OBS, ACT, {"greedy_unstick": True}, seed=0)
    agent.q[agent.fcmac.home(HERE)] = [0.1, 0.4, 0.3, 0.2]
    agent.greedy(HERE)
    agent.reset()
    assert agent.commands.locate(agent.greedy(HERE))[0] == 1


# --- save / load ----------------------------------------------------------------------


def arrays_of(agent):
    return agent.arrays()


@pytest.mark.parametrize("kind", KINDS)
def test_save_load_round_trip(kind, tmp_path):
    agent = make_agent(kind, OBS, ACT, {"grid": [5, 4], "tilings": 2}, seed=1)
    run_episode(agent, seed=4, steps=400)
    path = tmp_path / "agent.npz"
    agent.save(path)
    assert not (tmp_path / "agent.npz.tmp").exists()
    cls = {"q": QAgent, "srv": SRVQAgent, "rvq": RVQAgent}[kind]
    for loaded in (load_agent(path), cls.load(path), QAgent.load(path)):
        assert type(loaded) is type(agent)
        assert loaded.config == agent.config
        mine, theirs = arrays_of(agent), arrays_of(loaded)
        assert mine.keys() == theirs.keys()
        for name in mine:
            np.testing.assert_array_equal(theirs[name], mine[name], err_msg=name)
        rng = np.random.default_rng(9)
        for _ in range(50):
            obs = rng.uniform(-1, 1, 2).astype(np.float32)
            np.testing.assert_array_equal(loaded.greedy(obs), agent.greedy(obs))


def test_load_of_the_wrong_kind_is_rejected(tmp_path):
    path = tmp_path / "q.npz"
    make_agent("q", OBS, ACT).save(path)
    with pytest.raises(CheckpointError, match="not a 'rvq' agent"):
        RVQAgent.load(path)


@pytest.fixture
def saved(tmp_path):
    agent = make_agent("rvq", OBS, ACT, seed=0)
    run_episode(agent, seed=0, steps=50)
    path = tmp_path / "good.npz"
    agent.save(path)
    with np.load(path) as data:
        meta = json.loads(str(data["meta"]))
        arrays = {k: data[k] for k in data.files if k != "meta"}
    return path, meta, arrays


def write_npz(path, meta, arrays):
    with path.open("wb") as fh:
        np.savez(fh, meta=np.array(json.dumps(meta)), **arrays)
    return path


def assert_rejected(path):
    for loader in (load_agent, RVQAgent.load):
        with pytest.raises(CheckpointError) as info:
            loader(path)
        message = str(info.value)
        assert message and "\n" not in message


@pytest.mark.parametrize("keep", [0.0, 0.1, 0.5, 0.99])
def test_truncated_file_is_rejected(saved, tmp_path, keep):
    path = saved[0]
    data = path.read_bytes()
    bad = tmp_path / "truncated.npz"
    bad.write_bytes(data[: int(len(data) * keep)])
    assert_rejected(bad)


def test_random_bytes_are_rejected(tmp_path):
    rng = np.random.default_rng(0)
    for i, head in enumerate((b"", b"PK\x03\x04", b"\x93NUMPY")):
        bad = tmp_path / f"random{i}.npz"
        bad.write_bytes(head + rng.bytes(2000))
        assert_rejected(bad)


def test_flipped_byte_is_rejected(saved, tmp_path):
    # a byte of each member's stored data (the header fields zip itself ignores are not a corruption)
    data = saved[0].read_bytes()
    with zipfile.ZipFile(saved[0]) as archive:
        members = archive.infolist()
    for member in members:
        name_len, extra_len = struct.unpack("<HH", data[member.header_offset + 26:member.header_offset + 30])
        start = member.header_offset + 30 + name_len + extra_len
        flipped = bytearray(data)
        flipped[start + member.compress_size // 2] ^= 0xFF
        bad = tmp_path / f"flipped-{member.filename}.npz"
        bad.write_bytes(bytes(flipped))
        assert_rejected(bad)


def test_wrong_format_version_is_rejected(saved, tmp_path):
    _, meta, arrays = saved
    for version in (3, 0, "1", None):
        bad = write_npz(tmp_path / "version.npz", {**meta, "format_version": version}, arrays)
        assert_rejected(bad)
    # the untouched rewrite loads: the rejections above are the version's doing
    assert isinstance(load_agent(write_npz(tmp_path / "same.npz", meta, arrays)), RVQAgent)


def test_format_1_files_still_load_and_wrong_recorded_shapes_are_rejected(saved, tmp_path):
    _, meta, arrays = saved
    old = {k: v for k, v in meta.items() if k not in ("role", "shapes")}
    assert isinstance(load_agent(write_npz(tmp_path / "v1.npz", {**old, "format_version": 1}, arrays)), RVQAgent)
    shapes = {**meta["shapes"], "q": [1, 1]}
    assert_rejected(write_npz(tmp_path / "shapes.npz", {**meta, "shapes": shapes}, arrays))


def test_wrong_array_shape_is_rejected(saved, tmp_path):
    _, meta, arrays = saved
    assert_rejected(write_npz(tmp_path / "shape.npz", meta, {**arrays, "array_q": np.zeros((3, 3))}))
    assert_rejected(write_npz(tmp_path / "dtype.npz", meta, {**arrays, "array_q": arrays["array_q"].astype(np.float32)}))


def test_nan_in_q_is_rejected(saved, tmp_path):
    _, meta, arrays = saved
    q = arrays["array_q"].copy()
    q[3, 1] = np.nan
    assert_rejected(write_npz(tmp_path / "nan.npz", meta, {**arrays, "array_q": q}))
    q[3, 1] = np.inf
    assert_rejected(write_npz(tmp_path / "inf.npz", meta, {**arrays, "array_q": q}))


def test_missing_or_extra_arrays_and_bad_meta_are_rejected(saved, tmp_path):
    _, meta, arrays = saved
    without = {k: v for k, v in arrays.items() if k != "array_srrv_mu"}
    assert_rejected(write_npz(tmp_path / "missing.npz", meta, without))
    assert_rejected(write_npz(tmp_path / "extra.npz", meta, {**arrays, "array_more": np.zeros(2)}))
    assert_rejected(write_npz(tmp_path / "kind.npz", {**meta, "kind": "nope"}, arrays))
    assert_rejected(write_npz(tmp_path / "kindlist.npz", {**meta, "kind": ["rvq"]}, arrays))
    assert_rejected(write_npz(tmp_path / "config.npz", {**meta, "config": {**meta["config"], "nope": 1}}, arrays))
    assert_rejected(write_npz(tmp_path / "nokey.npz", {k: v for k, v in meta.items() if k != "act_low"}, arrays))
    with (tmp_path / "nometa.npz").open("wb") as fh:
        np.savez(fh, **arrays)
    assert_rejected(tmp_path / "nometa.npz")


def test_missing_file_is_rejected(tmp_path):
    assert_rejected(tmp_path / "nowhere.npz")
    assert_rejected(tmp_path)  # a folder is not an agent file


# --- configuration --------------------------------------------------------------------


@pytest.mark.parametrize(
    "kind, config, field",
    [
        ("q", {"nope": 1}, "nope"),
        ("rvq", {"srrv_gamma": 1}, "srrv_gamma"),
        ("q", {"alpha": "abc"}, "alpha"),
        ("q", {"greedy_unstick": 1}, "greedy_unstick"),
        ("q", {"grid": 0}, "grid"),  # one number is every dimension; 0 cells is none
        ("q", {"alpha": -0.1}, "alpha"),
        ("q", {"epsilon": 1.5}, "epsilon"),
        ("q", {"temperature": 0.0}, "temperature"),
        ("q", {"exploration": "softmax"}, "exploration"),
        ("rvq", {"srrv_alpha": -1.0}, "srrv_alpha"),
        ("rvq", {"srrv_beta": -1.0}, "srrv_beta"),
        ("rvq", {"r_max_decay": 2.0}, "r_max_decay"),
        ("srv", {"srv_alpha": -0.1}, "srv_alpha"),
        ("srv", {"reward_low": 1.0, "reward_high": 1.0}, "reward_low"),
        ("srv", {"reward_high": float("inf")}, "reward_high"),
        ("q", {"q_init": float("nan")}, "q_init"),  # a NaN table could never be saved and loaded
        ("rvq", {"v_init": float("inf")}, "v_init"),
        ("rvq", {"grid": [3, 3, 3]}, "grid"),  # 3 entries for a 2-D observation (1 is every dimension)
        ("rvq", {"obs_low": [-1.0, -1.0]}, "obs_low"),  # without obs_high
    ],
)
def test_config_errors_name_the_field(kind, config, field):
    with pytest.raises(ConfigError, match=field):
        make_agent(kind, OBS, ACT, config)


def test_unknown_kind():
    with pytest.raises(ConfigError, match="unknown agent 'nope'"):
        make_agent("nope", OBS, ACT)


def test_unbounded_observation_space():
    unbounded = Box(-np.inf, np.inf, (2,))
    with pytest.raises(ConfigError, match="obs_low"):
        make_agent("rvq", unbounded, ACT)
    # with explicit bounds it works, and clamps observations outside them
    agent = make_agent("rvq", unbounded, ACT, {"obs_low": [-5.0, -5.0], "obs_high": [5.0, 5.0]}, seed=0)
    assert ACT.contains(agent.act(np.array([100.0, -100.0], np.float32)))


@pytest.mark.parametrize("kind", ["q", "srv", "rvq"])
@pytest.mark.parametrize("obs, act, field", [(Discrete(4), ACT, "observation"), (OBS, Discrete(4), "action"),
                                             (OBS, Box(-np.inf, np.inf, (1,)), "action"),
                                             (OBS, Box(1.0, 1.0, (1,)), "action space.s bounds need low < high"),
                                             (OBS, Box(np.array([0.0, 1.0]), np.array([1.0, 1.0])),
                                              "dimension 1 has low 1, high 1")])
def test_unsupported_spaces(kind, obs, act, field):
    with pytest.raises(ConfigError, match=field):
        make_agent(kind, obs, act)


def test_headings_need_a_one_dimensional_action():
    with pytest.raises(ConfigError, match="command_layout"):
        make_agent("rvq", OBS, Box(-1.0, 1.0, (3,)))


@pytest.mark.parametrize("kind", KINDS)
def test_grid_commands_for_a_box_action(kind):
    act = Box(np.array([-2.0, 0.0, 0.5], np.float32), np.array([2.0, 1.0, 1.0], np.float32))
    agent = make_agent(kind, OBS, act, {"command_layout": "grid", "commands": 4}, seed=0)
    assert agent.commands.n == 4 and agent.commands.dims == 3
    np.testing.assert_allclose(agent.commands.centres[:, 0], [-1.5, -0.5, 0.5, 1.5])
    rng = np.random.default_rng(0)
    for _ in range(100):
        obs = rng.uniform(-1, 1, 2).astype(np.float32)
        a = agent.act(obs)
        assert a.dtype == np.float32 and a.shape == (3,) and act.contains(a)
        agent.update(obs, a, float(rng.uniform(-1, 1)), rng.uniform(-1, 1, 2).astype(np.float32), False, False)
        g = agent.greedy(obs)
        assert g.shape == (3,) and act.contains(g)


def test_bad_observation_and_reward_are_config_errors():
    agent = make_agent("rvq", OBS, ACT, seed=0)
    with pytest.raises(ConfigError, match="observation"):
        agent.act(np.array([0.0, np.nan]))
    with pytest.raises(ConfigError, match="observation"):
        agent.act(np.array([0.0, 0.0, 0.0]))
    a = agent.act(HERE)
    with pytest.raises(ConfigError, match="reward"):
        agent.update(HERE, a, float("nan"), THERE, False, False)


def test_srv_sigma_min_of_zero_is_refused_since_eq7_divides_by_sigma():
    from rvq.agents.srv_q import SRVQConfig

    with pytest.raises(ConfigError, match=r"sigma_min must lie in \(0, 1\]"):
        SRVQConfig(sigma_min=0.0)
    assert SRVQConfig(sigma_min=1.0).sigma_min == 1.0


@pytest.mark.parametrize("seed", ["x", -1, 1.5, True])
def test_a_bad_seed_is_a_config_error_on_every_route_and_load_blames_the_argument(seed, tmp_path):
    import gymnasium as gym

    env = gym.make("rvq/Navigation-v0")
    for build in (lambda: make_agent("rvq", OBS, ACT, seed=seed), lambda: make_agent("rvq", env, seed=seed)):
        with pytest.raises(ConfigError, match="seed must be a non-negative integer"):
            build()
    make_agent("rvq", OBS, ACT, seed=0).save(tmp_path / "good.npz")
    with pytest.raises(ConfigError, match="seed must be a non-negative integer"):
        load_agent(tmp_path / "good.npz", seed=seed)
    with pytest.raises(ConfigError, match="engine must be one of"):
        load_agent(tmp_path / "good.npz", engine="turbo")


@pytest.mark.parametrize("seed", [lambda: np.random.SeedSequence(7), lambda: np.random.PCG64(7), lambda: [7, 8]])
def test_what_default_rng_takes_seeds_an_agent_as_default_rng_does(seed):
    a = make_agent("rvq", OBS, ACT, seed=seed())
    b = make_agent("rvq", OBS, ACT, seed=np.random.default_rng(seed()))
    obs = np.zeros(2, np.float32)
    assert np.array_equal(a.act(obs), b.act(obs))


def test_load_agent_names_a_folder_as_a_folder_and_a_missing_file_as_missing(tmp_path):
    (tmp_path / "somedir.npz").mkdir()
    with pytest.raises(CheckpointError, match="somedir.npz is a folder, not an agent file"):
        load_agent(tmp_path / "somedir.npz")
    with pytest.raises(CheckpointError, match="agent file not found: .*absent.npz"):
        load_agent(tmp_path / "absent.npz")
