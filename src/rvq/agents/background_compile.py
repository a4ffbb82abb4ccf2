"""An agent on ``engine="auto"`` does not wait for numba: it runs its readable steps while a process compiles.

The readable steps (rvq.agents.steps.readable_entries) and the compiled ones (rvq.compiled.agent)
work over the same arrays and draw from the same Generator, to the same bits. So when an
agent's first step finds its compiled steps missing from numba's cache
(rvq.compiled.cache.is_compiled), :func:`aside` starts one process that compiles them as
``rvq compile`` does (``python -m rvq.agents.compile_steps TASK``) and the agent binds its
readable steps. Every :data:`CHECK_SECONDS`, at an ``act``, :meth:`Compile.ready` looks whether
that process has ended; once it has and the steps are cached, the agent binds the compiled
steps, which load from the cache without compiling, and carries on with them.

One compile per task runs on the machine at a time: its process holds an exclusive ``flock``
on ``compiling-TASK.lock`` in the cache directory, which the operating system releases when
the process ends, however it ends, so a compile that died blocks no later one. An agent
that finds the lock taken waits for that compile rather than starting its own; if it ends
without the steps, the agent starts one itself, once; when that one fails too, the agents of
this process keep their readable steps and say so. The process reads nothing from its
parent and writes to ``compiling-TASK.log`` beside the lock, never to the parent's stdout or
stderr, so a CI step waiting for those to close does not wait for it. When the parent exits
first, the process finishes its compile (ending itself after
rvq.agents.compile_steps.TIME_LIMIT) and exits, and the next run on the machine loads the
steps at once; it is in the parent's process group, so Ctrl-C in a terminal ends it too.

``RVQ_BACKGROUND_COMPILE=0`` turns this off: ``auto`` then compiles in the process at the
first step, as ``engine="fast"`` always does. So does a system without ``fcntl`` (Windows).
Under ``NUMBA_DISABLE_JIT``, ``auto`` is the reference engine and nothing compiles.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import time
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rvq import compiled
from rvq.agents.inputs import F64
from rvq.agents.steps import readable_batch_entries, readable_entries
from rvq.units.batch import Streams, streams

try:
    import fcntl
except ImportError:  # not POSIX: no background compile
    fcntl = None

SWITCH = "RVQ_BACKGROUND_COMPILE"
"""The environment variable that turns the background compile off when set to 0 (or false, no, off)."""

CHECK_SECONDS = 0.5
"""How often, at most, an agent on its readable steps looks whether its compiled steps are ready."""

STEP_KERNELS = {
    "agent": ("agent_state", "agent_act", "agent_update", "agent_reset"),
    "batch": ("agent_state", "agent_act_batch", "agent_update_batch", "agent_reset_batch"),
}
"""The kernels of the agent's single-observation steps and of its batch steps (rvq.compiled.agent)."""

_COMPILES: dict[str, Compile] = {}  # this process's view of each task's compile


def enabled() -> bool:
    """Whether ``engine="auto"`` compiles in the background (see the module docstring)."""
    return fcntl is not None and os.environ.get(SWITCH, "1").strip().lower() not in ("0", "false", "no", "off")


def cached(k: Any, task: str) -> bool:
    """Whether the kernels of ``task`` load from numba's cache (or are loaded), ``k`` being rvq.compiled.kernels()."""
    from rvq.compiled.cache import is_compiled  # rvq.compiled.kernels() imported numba already

    return all(is_compiled(getattr(k, name)) for name in STEP_KERNELS[task])


def lock_path(task: str) -> Path:
    from rvq.compiled.cache import cache_directory

    return cache_directory() / f"compiling-{task}.lock"


def _what(task: str) -> str:
    return "the agent's batch steps" if task == "batch" else "the agent's steps"


def note(message: str) -> None:
    print(f"rvq: {message}", file=sys.stderr, flush=True)


def note_first_compile(k: Any, *, batch: bool) -> None:
    """Say so, once, before the first step on a machine waits for numba to compile the agent's (batch) steps."""
    if not cached(k, "batch" if batch else "agent"):
        note(f"compiling {_what('batch' if batch else 'agent')} for this machine (a minute or two, once; "
             "'rvq compile' does it ahead)")


def bound_steps(agent: Any, st: Streams | None, switch: Callable[[], None]) -> types.SimpleNamespace:
    """The steps a command agent binds: its single-observation steps (``st`` None) or its batch steps on
    ``st``, with rvq.compiled.agent.entries' interface. On engine ``fast``, compiled, unless the agent was
    built on ``auto`` and :func:`aside` has a compile to wait for: then readable, and ``switch`` (which
    unbinds them) is called at an ``act`` once the compiled ones are ready."""
    state = agent._state

    def readable() -> types.SimpleNamespace:
        return readable_entries(state) if st is None else readable_batch_entries(state, st)

    if agent.engine == "reference":
        return readable()
    task = "agent" if st is None else "batch"
    k = compiled.kernels()
    compile_ = aside(k, task) if agent._compile_aside else None
    if compile_ is not None:
        return watched(readable(), compile_, k, switch)
    note_first_compile(k, batch=st is not None)
    if st is None:
        fc, commands = agent.fcmac, agent.commands
        return k.entries(k.new_state(state, streams(0, fc.n_dims, commands.dims, fc.n_active, commands.n)))
    return k.batch_entries(k.new_state(state, st))


def watched(steps: types.SimpleNamespace, compile_: Compile, k: Any,
            switch: Callable[[], None]) -> types.SimpleNamespace:
    """The readable ``steps`` whose act calls ``switch`` once ``compile_`` is ready (the step still runs readable)."""
    act = steps.act[F64]

    def act_and_look(*args: Any) -> int:
        if compile_.ready(k):
            switch()
        return act(*args)

    steps.act = {F64: act_and_look}
    steps.compile = compile_
    return steps


def aside(k: Any, task: str) -> Compile | None:
    """The background compile of ``task``'s steps the agent waits for on its readable steps, started here
    or by another agent or process; None when the compiled steps can be bound now (they are cached), or
    must be compiled here (the background compile is off, or cannot start)."""
    compile_ = _COMPILES.get(task)
    if compile_ is not None and compile_.state != "ready":
        return compile_
    if not enabled() or cached(k, task):
        return None
    compile_ = Compile(task, lock_path(task))
    try:
        compile_.start(k)
    except OSError:  # no lock file or no process: compile here, as engine fast does
        return None
    if compile_.state == "ready":
        return None
    _COMPILES[task] = compile_
    note(f"the agent runs its readable steps while {_what(task)} compile in a background process (a minute or "
         "two, once; 'rvq compile' does it ahead), then switches to them")
    return compile_


class Compile:
    """One task's background compile as this process sees it: ``running``, ``ready`` or ``failed``."""

    def __init__(self, task: str, lock: Path) -> None:
        self.task, self.lock = task, lock
        self.state = "running"
        self.process: subprocess.Popen | None = None  # when this process started it
        self.next_check = time.monotonic() + CHECK_SECONDS

    def start(self, k: Any) -> None:
        """Start the compiling process unless another holds the lock (its compile is this one's)."""
        fd = os.open(self.lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                return
            if cached(k, self.task):  # a compile ended between the agent's look and the lock
                self.state = "ready"
                return
            # the process inherits the open lock, which stays taken until it ends; this process lets go of it
            self.process = start_process(self.task, fd, self.lock.with_suffix(".log"))
        finally:
            os.close(fd)

    def ready(self, k: Any) -> bool:
        """Whether the compiled steps can be bound; looked at most every :data:`CHECK_SECONDS`."""
        if self.state == "running":
            now = time.monotonic()
            if now < self.next_check:
                return False
            self.next_check = now + CHECK_SECONDS
            if not taken(self.lock):
                self._ended(k)
        return self.state == "ready"

    def _ended(self, k: Any) -> None:
        if self.process is not None:
            self.process.poll()  # reaps it
        if cached(k, self.task):
            self.state = "ready"
        elif self.process is None:  # another's compile ended without the steps: compile them here, once
            with contextlib.suppress(OSError):
                self.start(k)
            if self.process is None and self.state == "running" and not taken(self.lock):
                self._failed()
        else:
            self._failed()

    def _failed(self) -> None:
        self.state = "failed"
        note(f"the background compile of {_what(self.task)} ended without them (its output: "
             f"{self.lock.with_suffix('.log')}); the agent carries on with its readable steps")


def taken(lock: Path) -> bool:
    """Whether a process holds ``lock`` (a compile runs)."""
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)  # lets go of the lock if it was taken here
    return False


def start_process(task: str, lock_fd: int, log: Path) -> subprocess.Popen:
    """The compiling process of ``task``, holding ``lock_fd``, its output in ``log``, none of this process's files."""
    import rvq

    # the process imports this rvq, wherever the caller found it
    here = str(Path(rvq.__file__).resolve().parent.parent)
    path = os.pathsep.join([here, *filter(None, [os.environ.get("PYTHONPATH")])])
    env = {**os.environ, "PYTHONPATH": path, SWITCH: "0"}
    with open(log, "wb") as out:
        return subprocess.Popen([sys.executable, "-m", "rvq.agents.compile_steps", task], stdin=subprocess.DEVNULL,
                                stdout=out, stderr=subprocess.STDOUT, pass_fds=(lock_fd,), env=env)
