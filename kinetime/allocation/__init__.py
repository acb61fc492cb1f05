"""Step 7 and the time allocation of each district: one module per allocation, each registering
an :class:`Allocation` (its districts' :class:`~kinetime.method.timing.Shape` and the chooser of
their parameters) in :data:`ALLOCATIONS`, where the ``--allocation`` choices come from.

- ``normal`` (:mod:`.normal`): the paper's normal curve, its parameters searched
  (:mod:`.search`) unless ``--no-tune``;
- ``optimal`` (:mod:`.optimal`): a jerk-optimal smooth shape per district;
- ``convex`` (:mod:`.convex`): every district's time stretch by sequential convex programming;
- ``best`` (:mod:`.best`, the command's default): per district the best-judged of them.

The choosers share :mod:`.scoring` (window refits, scores), :mod:`.verdict` (the final run's
standards of a candidate) and :mod:`.die_move` (the die-area motion kept within
``max_die_move``). A new allocation is one new module calling :func:`register`, plus its name in
the import line below.
"""

from . import best, convex, normal, optimal, warp  # noqa: F401  (each registers itself)
from .choice import Allocation, Choice, ChoiceReport, DistrictChoice
from .registry import ALLOCATIONS, DEFAULT_ALLOCATION, get_allocation, register

__all__ = [
    "ALLOCATIONS",
    "DEFAULT_ALLOCATION",
    "Allocation",
    "Choice",
    "ChoiceReport",
    "DistrictChoice",
    "get_allocation",
    "register",
]
