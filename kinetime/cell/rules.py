"""The cell's ``[[pairs]]`` rules: which rule applies to a body pair, and that every pattern names
a body of the scene.

Body names (the labels the rules match, the report prints and standard II names):

- the retimed robot's links by their URDF names (``tool``); a link with several collision
  elements gives one body each, ``link#0``, ``link#1``, ...;
- a neighbour's bodies as ``neighbour/link`` (``feeder-upstream/tool``);
- a station's dies as ``station.lower_die`` and ``station.upper_die`` (``press-1.upper_die``).

Patterns are ``fnmatch`` patterns matched against whole names, case-sensitive (``*`` also
matches ``/``, so ``*tool`` matches the robot's and every neighbour's tool). A rule matches a pair
in either order.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Iterable

from ..errors import ConfigError
from .model import PairRule

#: Body names listed in full in an error message; beyond this, the count of the rest.
LISTED_NAMES = 40


def pair_rule(a: str, b: str, rules: tuple[PairRule, ...]) -> PairRule | None:
    """The first rule whose patterns match the pair (either order)."""
    for r in rules:
        if (fnmatch.fnmatchcase(a, r.a) and fnmatch.fnmatchcase(b, r.b)) or (
            fnmatch.fnmatchcase(a, r.b) and fnmatch.fnmatchcase(b, r.a)
        ):
            return r
    return None


def rule_margin(rule: PairRule | None, margin: float) -> float:
    """The clearance a pair needs [m]: its rule's margin (``rule``: :func:`pair_rule`'s), else
    ``margin`` (the cell's ``safety_margin``)."""
    return margin if rule is None or rule.margin is None else rule.margin


def check_rules(
    labels: Iterable[str], rules: tuple[PairRule, ...] | list[PairRule], source: str = "cell"
) -> None:
    """Raise unless every pattern of every rule matches at least one body name.

    Args:
        labels: the scene's body names (see the module's docstring for the scheme).
        rules: the cell's ``[[pairs]]``, in file order.
        source: the cell file, for the message.

    Raises:
        ConfigError: naming the rule, the pattern and the body names there are.
    """
    names = list(dict.fromkeys(labels))
    for i, rule in enumerate(rules):
        for key in ("a", "b"):
            pattern = getattr(rule, key)
            if not any(fnmatch.fnmatchcase(n, pattern) for n in names):
                raise ConfigError(
                    f"pairs[{i}].{key} = {pattern!r} matches no body; the bodies are "
                    f"{_listing(names)}; write a name or an fnmatch pattern of these "
                    "(a robot link, link#k, neighbour/link, station.lower_die or "
                    "station.upper_die)",
                    source,
                )


def _listing(names: list[str]) -> str:
    shown = ", ".join(names[:LISTED_NAMES]) or "none"
    rest = len(names) - LISTED_NAMES
    return shown + (f" and {rest} more" if rest > 0 else "")
