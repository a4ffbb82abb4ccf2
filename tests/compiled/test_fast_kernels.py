"""The compiled engine's building blocks against the reference, beyond what navigation reaches.

Navigation's agents see a 2-D, unhashed FCMAC; the kernels must handle any dimension,
single-cell dimensions, unnormalised and hashed tables too.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

pytest.importorskip("numba", reason="the fast engine needs numba (pip install 'rvq[fast]')")

from rvq.compiled import kernels  # noqa: E402
from rvq.envs.navigation import NavigationEnv, observe, step_robot  # noqa: E402
from rvq.features.fcmac import FCMAC, encode_into  # noqa: E402
from rvq.units.numerics import pairwise_sum, weighted_sum  # noqa: E402
from tests.same_bits import assert_jit_on, assert_jitted, assert_same_bits, compiled_rule  # noqa: E402

assert_jit_on()  # the compiled side must be numba's code: fail, not compare Python with itself
K = kernels()


@pytest.mark.parametrize("cells, tilings, normalise, max_table_size", [
    ((9,), 1, True, 1 << 20),
    ((9, 5), 1, True, 1 << 20),
    ((9, 5), 3, True, 1 << 20),
    ((4, 1, 3), 2, False, 1 << 20),
    ((1, 6), 3, True, 1 << 20),
    ((5, 4, 3, 2), 2, True, 1 << 20),
    ((30, 30, 30), 2, True, 997),
    ((7, 1, 5, 3), 3, False, 101),
])
def test_encoding_matches_the_reference_fcmac_features_and_home(cells, tilings, normalise, max_table_size):
    n = len(cells)
    low, high = -np.arange(1, n + 1, dtype=float), np.linspace(0.5, 3.0, n)
    fcmac = FCMAC(low, high, cells, tilings, normalise=normalise, max_table_size=max_table_size)
    assert fcmac.hashed == (max_table_size < 1 << 20)
    tables, scratch = fcmac.tables(), fcmac.scratch()
    indices, weights = np.zeros(fcmac.n_active, dtype=np.int64), np.zeros(fcmac.n_active)
    encode = compiled_rule(encode_into)
    rng = np.random.default_rng(len(cells) * 10 + tilings)
    points = rng.uniform(low - 0.3, high + 0.3, size=(400, n))
    points[:20] = low + (high - low) * rng.integers(0, 2, size=(20, n))  # corners of the box
    for x in points:
        ref_indices, ref_weights = fcmac.features(x)
        home = encode(tables, x, scratch, indices, weights)
        assert_same_bits(indices, ref_indices, "indices")
        assert_same_bits(weights, ref_weights, "weights")
        assert home == fcmac.home(x)


def test_hypot_is_cpythons():
    assert_jitted(K.hypot)
    rng = np.random.default_rng(0)
    for scale in (20.0, 1.0, 1e-150, 1e150):
        for x, y in rng.standard_normal((20_000, 2)) * scale * rng.random((20_000, 1)):
            assert K.hypot(x, y) == math.hypot(x, y)
    assert_same_bits(K.hypot(0.0, -0.0), math.hypot(0.0, -0.0))
    assert K.hypot(math.inf, math.nan) == math.inf
    assert math.isnan(K.hypot(math.nan, 1.0))
    # the exponents where the bit-level scaling hands over to frexp and ldexp: the smallest normal
    # coordinates (a smaller one is subnormal, as the result may be), and the largest, whose 2 ** -max_e is subnormal
    for top in (2.0 ** -1022, 1.5 * 2.0 ** -1022, 2.0 ** -1021, 2.0 ** 1021, 2.0 ** 1022, 2.0 ** 1023, 1.7e308):
        for x in rng.random(2_000) * top:
            assert K.hypot(top, x) == math.hypot(top, x)
            assert K.hypot(x * 0.999, -top * 0.999) == math.hypot(x * 0.999, -top * 0.999)


def test_pairwise_sum_compiled_is_numpys():
    compiled_sum = compiled_rule(pairwise_sum)
    rng = np.random.default_rng(1)
    for n in (0, 1, 7, 8, 9, 15, 16, 17, 128, 129, 1000, 4099):
        values = rng.standard_normal(n) * 10.0 ** rng.integers(-6, 6, n)
        assert_same_bits(compiled_sum(values, n), values.sum(), f"sum of {n}")
        weights = rng.random(n)
        assert_same_bits(compiled_sum(weights * values, n), weighted_sum(weights, values), f"weighted sum of {n}")


@pytest.mark.parametrize("observation", ["cartesian", "polar"])
def test_step_and_observe_match_the_environment(observation):
    env = NavigationEnv(layout="cluttered", heading_noise=0.3, distance_noise=0.4, observation=observation)
    env.reset(seed=5)
    world, obs = env.world(), np.zeros(2, dtype=np.float32)
    step, look = compiled_rule(step_robot), compiled_rule(observe)
    actions = np.random.default_rng(2).uniform(-1.2, 1.2, size=(3000, 1)).astype(np.float32)
    bumps = 0
    for action in actions:
        x, y = env.position
        rng = copy.deepcopy(env.np_random)
        ref_obs, ref_reward, ref_terminated, _, info = env.step(action)
        nx, ny, reward, terminated, bumped, moved = step(world, rng, x, y, action[0])
        look(world, nx, ny, obs)
        assert_same_bits((nx, ny), info["position"], "position")
        assert bumped == info["bumped"] and terminated == ref_terminated
        assert_same_bits(reward, ref_reward, "reward")
        assert_same_bits(obs, ref_obs, "observation")
        assert rng.random() == env.np_random.random()  # the same number of draws
        if not bumped:
            assert_same_bits(moved, math.hypot(nx - x, ny - y), "distance moved")
        bumps += bumped
        if terminated:
            env.reset()
    assert bumps > 0


def test_an_edit_to_an_inlined_file_never_loads_the_old_machine_code(tmp_path, monkeypatch):
    """numba keys a cached kernel on its own file; rvq.compiled.cache's directory on every file it compiles.
    Each import below is a fresh one, as in a new process: its kernel loads from the disk cache or compiles."""
    import importlib
    import sys

    import numba

    from rvq.compiled.cache import cache_directory, caching_in, is_compiled

    monkeypatch.setattr(sys, "dont_write_bytecode", True)  # a rewritten file of the same size, in the same second
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path / "numba"))
    kernel_file, rule_file = tmp_path / "tiny_kernel.py", tmp_path / "tiny_rule.py"
    kernel_file.write_text("from numba import njit\nfrom tiny_rule import value\n\n"
                           "@njit(cache=True)\ndef run():\n    return value()\n")

    def run(value, files=(kernel_file, rule_file)):
        rule_file.write_text(f"from numba import njit\n\n@njit\ndef value():\n    return {value}\n")
        for name in ("tiny_kernel", "tiny_rule"):
            sys.modules.pop(name, None)
        importlib.invalidate_caches()
        directory = cache_directory(list(files))
        with caching_in(directory):
            module = importlib.import_module("tiny_kernel")
        loaded = is_compiled(module.run, directory)
        return module.run(), loaded, len(list(directory.parent.iterdir()))

    try:
        assert run(1) == (1, False, 1)  # compiled and cached
        assert run(2) == (2, False, 1)  # the rule's file changed: compiled again, the old directory removed
        # the same directory whatever the rule's file holds (the kernel's file alone): the old code loads
        assert run(3, files=(kernel_file,))[0] == 3
        assert run(4, files=(kernel_file,)) == (3, True, 1)
    finally:
        for name in ("tiny_kernel", "tiny_rule"):
            sys.modules.pop(name, None)


def test_an_inlined_rule_leaves_no_call_in_its_caller():
    """rvq.compiled.rules marks ``"inlined"`` rules ``alwaysinline`` for LLVM (on numba 0.67 and 0.68): the caller
    computes the same maximum, to the bit, with no call to the rule left in its machine code."""
    import numba

    from rvq.units.numerics import largest

    rule = compiled_rule(largest)

    @numba.njit
    def caller(values):
        return rule(values, values.shape[0]) + rule(values[1:], values.shape[0] - 1)

    values = np.array([0.5, -0.0, 3.0, 0.0, 2.5])
    assert caller(values) == largest(values, 5) + largest(values[1:], 4)
    for result in rule.overloads.values():
        function = result.library._get_module_for_linking().get_function(result.fndesc.mangled_name)
        assert any(b"alwaysinline" in group for group in function.attributes)
    asm = next(iter(caller.inspect_asm().values()))
    assert "7largest" in asm  # its environment's symbol: the name as numba mangles it
    assert not [line for line in asm.splitlines() if "call" in line and "7largest" in line]
    assert not [line for line in asm.splitlines() if line.startswith("_ZN3rvq5units8numerics7largest")]


_TRIALS_OUTLIVE_THEIR_TEAM = """
import gc
import numpy as np
from rvq.experiments.bar import BarConfig
from rvq.runs.warmup import smallest_bar_trials

learn = smallest_bar_trials(BarConfig()).learn
gc.collect()
junk = [np.full(4096, 7.7e300) for _ in range(2000)]  # what reuses a freed structure's memory
print(learn())
"""


def test_a_bound_trial_keeps_its_structure_alive():
    # kept only through the step: the structure it reads must not be freed (it was: a segfault)
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", _TRIALS_OUTLIVE_THEIR_TEAM], capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip().startswith("(")
