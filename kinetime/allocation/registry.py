"""The registry of allocations: name -> :class:`~kinetime.allocation.choice.Allocation`.

Each allocation's module calls :func:`register` when imported; ``kinetime.allocation`` imports
them all, and the command line's ``--allocation`` choices are the registry's names.
"""

from __future__ import annotations

from ..errors import ConfigError
from .choice import Allocation

#: name -> allocation, in the order registered.
ALLOCATIONS: dict[str, Allocation] = {}

#: The allocation of ``kinetime retime`` and :func:`~kinetime.run.pipeline.retime` unless one
#: is named (:mod:`.best`).
DEFAULT_ALLOCATION = "best"


def register(allocation: Allocation) -> Allocation:
    """Add ``allocation`` under its name; returns it (so a module can keep it as a constant).

    Raises:
        ValueError: another allocation already has that name.
    """
    known = ALLOCATIONS.get(allocation.name)
    if known is not None and known is not allocation:
        raise ValueError(f"an allocation named {allocation.name!r} is already registered")
    ALLOCATIONS[allocation.name] = allocation
    return allocation


def get_allocation(name: str) -> Allocation:
    """The allocation registered as ``name``.

    Raises:
        ConfigError: no such allocation; lists the registered names.
    """
    if name not in ALLOCATIONS:
        choices = ", ".join(repr(n) for n in ALLOCATIONS)
        raise ConfigError(f"allocation {name!r} is not one of {choices}", "--allocation")
    return ALLOCATIONS[name]
