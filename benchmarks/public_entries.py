"""The agent's single steps reached through numba's public interfaces, against rvq.compiled.agent's bound entries.

    python benchmarks/public_entries.py rate main     # the user loop on rvq.compiled.agent.entries
    python benchmarks/public_entries.py rate a        # ... on ordinary dispatchers taking the structure
    python benchmarks/public_entries.py rate b        # ... on their compiled overloads, fetched once
    python benchmarks/public_entries.py compile       # the cold compile of the candidates' steps
    python benchmarks/public_entries.py calls         # CPU microseconds of one greedy act, each way
    python benchmarks/public_entries.py refusals      # what each candidate does with a wrong array
    python benchmarks/public_entries.py arguments     # CPU microseconds of a call that takes the state's parts

A candidate's steps take the agent's AgentState structure (rvq.compiled.agent) as an argument and
read its fields through numba's own attribute access, with reference counting on: no payload
address, no hand-built structure model. They run the same rules (rvq.units.single) as
rvq.compiled.agent's, so their bits are the same. ``rate`` prints agent-steps per second of
rvq.experiments.bench.navigation_user_loop (``rvq bench``'s user-loop row), wall and CPU:
alternate its runs between candidates on a shared machine, one core each (``taskset -c 1``).

Reference counting cannot be turned off for them: compiled without it, numba refuses to read a
StructRef's field ("NRT required but not enabled"), which is why rvq.compiled.agent reads the payload.

(a) calls the dispatchers: numba works out the structure's type at every call, through Python.
(b) calls ``dispatcher.overloads[signature].entry_point``, which skips that; neither name is in
numba's documented Dispatcher interface, and the entry point takes the signature on trust for
an array's dimensions (``refusals``), so its caller must check them.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from functools import partial
from types import SimpleNamespace

if sys.argv[1:2] == ["compile"]:  # numba reads its cache directory when it is imported
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="rvq_public_entries_")

import numpy as np  # noqa: E402
from numba import njit, typeof, types  # noqa: E402

from rvq import compiled  # noqa: E402
from rvq.compiled import rules  # noqa: E402
from rvq.units.numerics import copy_into  # noqa: E402
from rvq.units.single import AgentState as Parts  # noqa: E402
from rvq.units.single import agent_act as act_step  # noqa: E402
from rvq.units.single import agent_reset as reset_step  # noqa: E402
from rvq.units.single import agent_update as update_step  # noqa: E402

jit = njit(error_model="numpy", cache=True)


# one body per step for both observation dtypes, as rvq.compiled.agent's entries share theirs
@jit
def agent_act(state, obs, explore):
    x = state.x
    copy_into(x, obs, x.shape[0])
    return _act(state, explore)


@jit
def agent_update(state, obs, action, reward, next_obs, terminated):
    x, nx = state.x, state.nx
    copy_into(x, obs, x.shape[0])
    copy_into(nx, next_obs, nx.shape[0])
    return _update(state, action, reward, terminated)


@jit
def agent_reset(state):
    reset_step(Parts(state.p, state.tables, state.ws, state.fc, state.scratch, state.pend, state.rng))


@jit
def _act(state, explore):
    parts = Parts(state.p, state.tables, state.ws, state.fc, state.scratch, state.pend, state.rng)
    return act_step(parts, state.x, explore)


@jit
def _update(state, action, reward, terminated):
    parts = Parts(state.p, state.tables, state.ws, state.fc, state.scratch, state.pend, state.rng)
    return update_step(parts, state.x, action, reward, state.nx, terminated)


def signatures(state):
    t = typeof(state)
    out = {}
    for dtype in (np.float32, np.float64):
        obs = types.Array(typeof(dtype(0)), 1, "A")
        out[np.dtype(dtype)] = ((t, obs, types.boolean),
                                (t, obs, types.Array(types.float32, 1, "A"), types.float64, obs, types.boolean))
    return (t,), out


def candidates(state):
    """The candidates' signatures for ``state``, compiled (or loaded) the first time."""
    reset, sigs = signatures(state)
    if reset not in agent_reset.overloads:
        compiled.kernels()
        rules.bind(sys.modules[__name__])  # the steps call the compiled rules, as a kernel module does
        agent_reset.compile(reset)
        for act_sig, update_sig in sigs.values():
            agent_act.compile(act_sig)
            agent_update.compile(update_sig)
        for f in (agent_act, agent_update, agent_reset):
            f.disable_compile()  # an env's C-contiguous observation takes the declared 'A' overload
    return reset, sigs


def entries_a(state):
    _, sigs = candidates(state)
    return SimpleNamespace(act={dt: partial(agent_act, state) for dt in sigs},
                           update={dt: partial(agent_update, state) for dt in sigs},
                           reset=partial(agent_reset, state))


def entries_b(state):
    reset, sigs = candidates(state)
    return SimpleNamespace(
        act={dt: partial(agent_act.overloads[a].entry_point, state) for dt, (a, _) in sigs.items()},
        update={dt: partial(agent_update.overloads[u].entry_point, state) for dt, (_, u) in sigs.items()},
        reset=partial(agent_reset.overloads[reset].entry_point, state))


def use(variant: str) -> None:
    """Make new agents bind ``variant``'s steps (``main``: rvq.compiled.agent's)."""
    if variant != "main":
        compiled.kernels().entries = globals()[f"entries_{variant}"]


def smallest_state():
    from rvq.agents.compile_steps import smallest_agent
    from rvq.units.batch import streams

    agent, env = smallest_agent()
    fc, c = agent.fcmac, agent.commands
    return compiled.kernels().new_state(agent._state, streams(0, fc.n_dims, c.dims, fc.n_active, c.n)), env


def rate(variant: str, steps: int = 20_000) -> None:
    from rvq.experiments import bench

    bench.steps_compiled("agent")  # rvq.compiled.agent's, as the bench row needs them
    use(variant)
    if variant != "main":
        candidates(smallest_state()[0])  # compiled (or loaded) here, untimed
    n, timer = bench.navigation_user_loop(steps)
    print(f"{variant}: {n / timer.wall:,.0f} agent-steps/s wall, {n / timer.cpu:,.0f} per CPU second "
          f"(load average {os.getloadavg()[0]:.1f})")


def cold_compile() -> None:
    wall, cpu = time.perf_counter(), time.process_time()
    compiled.kernels()
    state, _ = smallest_state()
    built = time.process_time() - cpu
    candidates(state)
    print(f"candidates' single steps: {time.process_time() - cpu:.1f} s CPU ({built:.1f} s of it the rules and the "
          f"structure's constructor), {time.perf_counter() - wall:.1f} s wall")


def calls(n: int = 50_000) -> None:
    from rvq.experiments import bench

    bench.steps_compiled("agent")
    state, env = smallest_state()
    obs, _ = env.reset(seed=0)
    # a greedy act on a fresh agent: almost all of it is the call's own cost
    for name, steps in (("main", compiled.kernels().entries(state)), ("a", entries_a(state)), ("b", entries_b(state))):
        act = steps.act[obs.dtype]
        cpu = time.process_time()
        for _ in range(n):
            act(obs, False)
        print(f"{name}: a greedy act {(time.process_time() - cpu) / n * 1e6:.2f} us CPU")


@jit
def _takes_int(i):
    return i + 1


@jit
def _takes_generator(rng):
    return 0


@jit
def _takes_parts(p, tables, ws, fc, scratch, pend):
    return tables.q[0, 0]


def arguments(n: int = 50_000) -> None:
    """What a dispatcher costs per call to take the parts as arguments instead of a structure: the routes
    with no structure at all. Each callee does nothing with what it is given."""
    from rvq.agents.compile_steps import smallest_agent

    s = smallest_agent()[0]._state
    parts = s.p, s.tables, s.ws, s.fc, s.scratch, s.pend
    for what, f, args in (("an int", _takes_int, (3,)), ("the agent's Generator", _takes_generator, (s.rng,)),
                          ("the parts but the Generator (58 arrays)", _takes_parts, parts)):
        f(*args)
        cpu = time.process_time()
        for _ in range(n):
            f(*args)
        print(f"a call taking {what}: {(time.process_time() - cpu) / n * 1e6:.2f} us CPU")


def refusals() -> None:
    state, env = smallest_state()
    obs, _ = env.reset(seed=0)
    d = obs.shape[0]
    for variant in ("a", "b"):
        act = globals()[f"entries_{variant}"](state).act[np.dtype(np.float32)]
        for what, wrong in (("float64", np.zeros(d)), ("2-D", np.zeros((2, d), dtype=np.float32))):
            # (a) dispatches on the array's own type, so an answer there is its dtype's own step
            verdict = "its own overload" if variant == "a" else "misread"
            try:
                print(f"({variant}) float32 step given a {what} array: answered {act(wrong, True)}, {verdict}")
            except TypeError as exc:
                print(f"({variant}) float32 step given a {what} array: refused ({str(exc).splitlines()[0][:70]})")


def main(argv: list[str]) -> None:
    if argv[:1] == ["rate"]:
        rate(argv[1], int(argv[2]) if len(argv) > 2 else 20_000)
    elif argv[:1] == ["compile"]:
        cold_compile()
    elif argv[:1] == ["calls"]:
        calls()
    elif argv[:1] == ["refusals"]:
        refusals()
    elif argv[:1] == ["arguments"]:
        arguments()
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])
