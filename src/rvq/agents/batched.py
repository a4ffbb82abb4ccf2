"""A command agent's batches: one agent, N streams, each batch size with streams of its own.

:class:`BatchedSteps` is the part of rvq.agents.base.CommandAgent that takes a batch (a vector
environment's observations, shape (N, d)): the streams (rvq.units.batch.Streams) of each batch
size, the batch steps bound to them, compiled (rvq.compiled.agent.batch_entries) or readable
(rvq.agents.steps.readable_batch_entries; on ``auto``, while rvq.agents.background_compile
compiles the others), and the checks of a batch's inputs. It reads the
agent's ``fcmac``, ``commands``, ``engine``, ``kind``, its rules' state ``_state`` and its
``_refuse``, which CommandAgent has.
"""

from __future__ import annotations

import types
from typing import Any

import numpy as np

from rvq.agents.background_compile import bound_steps
from rvq.agents.inputs import F32, F64, batch_input, bool_flags, reset_mask
from rvq.agents.steps import update_error
from rvq.errors import ConfigError
from rvq.units.batch import Streams, streams

KEPT_BATCH_SIZES = 8
"""At most this many batch sizes keep their streams (BatchedSteps._batch_steps)."""


def upgraded_batch_state(state: dict[str, Any]) -> dict[str, Any]:
    """A pickled agent's state with its streams kept by batch size (it once held one Streams, or None)."""
    kept = state.get("_streams")
    if not isinstance(kept, dict):
        state["_streams"] = {} if kept is None else {kept.obs.shape[0]: kept}
    state.setdefault("_batches", {})
    state.setdefault("_learning_sizes", set(state["_streams"]))
    return state


class BatchedSteps:
    """Batches for a command agent (see the module docstring); the state lives on the agent."""

    def _init_batches(self) -> None:
        self._batch: types.SimpleNamespace | None = None  # the last batch size's steps, one of _batches
        self._batches: dict[int, types.SimpleNamespace] = {}  # by batch size, each bound to its _streams
        self._streams: dict[int, Streams] = {}  # by batch size: its streams' memory (rvq.units.batch)
        self._learning_sizes: set[int] = set()  # the batch sizes an update learnt from

    def _unbind_batches(self) -> None:
        """Forget the steps bound to the streams (a new config, a copy): the next batch binds them anew."""
        self._batch, self._batches = None, {}

    def _batch_steps(self, n: int) -> tuple[types.SimpleNamespace, Streams]:
        """The batch steps (rvq.compiled.agent.batch_entries' interface) and the streams of a batch of ``n``.

        Compiled apart from the single steps, which a batch never builds: a user of a vector
        environment does not wait for both. Each batch size has streams of its own, and steps bound
        to them (their compiled code serves every size): an evaluation on a batch of another size
        between two training steps leaves the training streams' pending steps as they were.
        Kept are the sizes an update learnt from and the latest other one, at most
        :data:`KEPT_BATCH_SIZES` (the oldest go first): an evaluation of shrinking batches
        (``greedy(obs[~done])``) does not pile up streams."""
        b = self._batches.get(n)
        if b is None:
            st = self._streams.get(n)
            if st is None:
                self._forget_batch_sizes()
                fc = self.fcmac
                st = self._streams[n] = streams(n, fc.n_dims, self.commands.dims, fc.n_active, self.commands.n,
                                                    len(self._ws.traces) - 1)
            b = bound_steps(self, st, self._unbind_batches)
            # what a batch of n must look like to go straight to the steps, and the default ``learn``
            b.streams, b.obs_shape, b.action_shape = st, (n, self.fcmac.n_dims), (n, self.commands.dims)
            b.every_stream = np.ones(n, dtype=np.bool_)
            self._batches[n] = b
        self._batch = b
        return b, b.streams

    def _forget_batch_sizes(self) -> None:
        """Make room for a new batch size's streams (see _batch_steps): the latest size stays, and those learnt from."""
        kept = self._learning_sizes | ({self._batch.obs_shape[0]} if self._batch is not None else set())
        for k in [k for k in self._streams if k not in kept] + list(self._streams):
            if k in self._streams and (k not in kept or len(self._streams) >= KEPT_BATCH_SIZES):
                del self._streams[k]
                self._batches.pop(k, None)
                self._learning_sizes.discard(k)

    def _act_batch(self, entry, obs: np.ndarray, explore: bool) -> np.ndarray:
        actions = np.empty(self._batch.action_shape, dtype=F32)
        bad = entry(obs, explore, actions)
        if bad >= 0:
            raise ConfigError(f"stream {bad} of the batch: observation must be finite numbers, got "
                              f"{np.asarray(obs[bad], dtype=np.float64).tolist()!r} (no stream acted)")
        return actions

    def _update_batch_as_given(self, obs, action, reward, next_obs, terminated, truncated, learn) -> bool:
        """The batched update on the caller's arrays when they have the steps' types; False if not (nothing done)."""
        b = self._batch
        n = (obs.shape[0],)
        # checked before a new size's streams replace the live ones: a refused update changes nothing
        if not (action.shape == (n[0], self.commands.dims) and type(reward) is np.ndarray
                and (reward.dtype is F64 or reward.dtype == F64) and reward.shape == n
                and bool_flags(terminated, n) and bool_flags(truncated, n)
                and (learn is None or bool_flags(learn, n))):
            return False
        if b is None or obs.shape != b.obs_shape:
            b = self._batch_steps(n[0])[0]
        entry = b.update.get(obs.dtype)  # the readable steps take float64 alone
        if entry is None:
            return False
        self._learning_sizes.add(n[0])
        learn = b.every_stream if learn is None else learn
        self._batch_status(entry(obs, action, reward, next_obs, terminated, truncated, learn), obs, action, reward,
                           next_obs, learn)
        return True

    def _update_batch(self, x, action, reward, nx, terminated, truncated, learn) -> None:
        n = x.shape[0]
        if nx.shape != x.shape:
            raise ConfigError(f"a batched update needs next observations of the observations' shape {x.shape}, "
                              f"got {nx.shape}")
        a = batch_input(action, (n, self.commands.dims), F32, "actions", also=(n,) if self.commands.dims == 1 else None)
        r = batch_input(reward, (n,), F64, "rewards", also=(n, 1))
        flags = [batch_input(f, (n,), np.dtype(np.bool_), name) for f, name in
                 ((terminated, "terminated"), (truncated, "truncated"),
                  (np.ones(n, dtype=np.bool_) if learn is None else learn, "learn"))]
        steps, st = self._batch_steps(n)
        self._learning_sizes.add(n)
        self._batch_status(steps.update[F64](x, a, r, nx, *flags), x, a, r, nx, flags[2])

    def _batch_status(self, status: int, obs, action, reward, next_obs, learn) -> None:
        """Raise what a batched update answered (rvq.compiled.agent.agent_update_batch), if anything."""
        if status < 0:
            i = int(np.flatnonzero(learn & ~np.isfinite(reward))[0])
            raise ConfigError(f"stream {i} of the batch: reward must be finite, got {float(reward[i])!r} "
                              "(nothing learnt)")
        if status:
            code, i = divmod(status, obs.shape[0])
            self._refuse(update_error(code, np.asarray(obs[i], dtype=np.float64), action[i],
                                      np.asarray(next_obs[i], dtype=np.float64), self.kind, stream=i))

    def _reset_batches(self, which: Any) -> None:
        """CommandAgent.reset's part for the batches: every stream of every size, or ``which``'s of its size."""
        if which is None:
            for n in list(self._streams):
                self._batch_steps(n)[0].reset(np.ones(n, dtype=np.bool_))
            return
        which = reset_mask(which, set(self._streams))
        self._batch_steps(which.shape[0])[0].reset(which)
