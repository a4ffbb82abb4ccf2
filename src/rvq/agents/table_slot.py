"""An agent's learnt table as an attribute that reads like an array and is never rebound.

The steps learn into the arrays an agent was built with (its compiled structure holds them),
so ``agent.q = other`` would leave learning on the old array while ``save()`` wrote the new
one. Writing into a table in place (``agent.q[...] = values``) is what a caller means, and
stays allowed; rebinding it is a ConfigError that says so.
"""

from __future__ import annotations

from typing import Any

from rvq.errors import ConfigError

PREFIX = "_table_"
"""Where a table lives in the agent's ``__dict__``: ``_table_q`` for ``agent.q``."""


class Table:
    """A data descriptor: set once (when the agent allocates it), read ever after, refused on rebinding."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name, self.slot = name, PREFIX + name

    def __get__(self, obj: Any, owner: type | None = None) -> Any:
        if obj is None:
            return self
        try:
            return obj.__dict__[self.slot]
        except KeyError:
            raise AttributeError(f"{type(obj).__name__} has no table {self.name!r} yet") from None

    def __set__(self, obj: Any, value: Any) -> None:
        if self.slot in obj.__dict__:
            raise ConfigError(f"agent.{self.name} cannot be rebound: the agent learns into the array it was built "
                              f"with; write into it in place (agent.{self.name}[...] = values) or load a saved agent")
        obj.__dict__[self.slot] = value

    def __delete__(self, obj: Any) -> None:
        raise ConfigError(f"agent.{self.name} cannot be deleted: it is the table the agent learns into")


def upgraded_tables(state: dict[str, Any], names: tuple[str, ...]) -> dict[str, Any]:
    """A pickled agent's state from before its tables were :class:`Table` s: ``q`` moved to ``_table_q``."""
    for name in names:
        if name in state:
            state[PREFIX + name] = state.pop(name)
    return state
