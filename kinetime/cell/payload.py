"""The cell's ``[payload]`` table: what the tool carries, and when.

    [payload]
    mass = 30.0                    # [kg], required
    com = [0.0, 0.0, -0.05]        # [m] in the tool frame, required
    box = [1.2, 0.8, 0.002]        # [m] a uniform box centred at com (optional), or
    # inertia = [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]]  # [kg m^2] about com
    carried = [[550, 2550]]        # original sample windows [pick, drop] (default: always)

Neither ``box`` nor ``inertia``: a point mass. A window [pick, drop] runs from the sample where
the part is picked to the sample where it is dropped (inclusive, in the original cycle's sample
indices, like ``die_areas``); pick > drop runs across the cycle's end. The windows' upper bound
(the trajectory's length) is checked when the trajectory is known
(:func:`check_payload`).
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from .model import Payload
from .toml import Table, short

#: The heaviest payload [kg]: more is a typo (a tonne in grams).
MAX_PAYLOAD_MASS = 1e5


def parse_payload(t: Table | None) -> Payload | None:
    """The ``[payload]`` table, checked (None when absent)."""
    if t is None:
        return None
    mass = t.number("mass", positive=True)
    if mass is None:
        raise t.err("mass", "is missing: give the payload's mass in [kg], e.g. mass = 30.0")
    if mass > MAX_PAYLOAD_MASS:
        raise t.err("mass", f"= {mass:g} is implausibly large (at most {MAX_PAYLOAD_MASS:g} kg)")
    com = t.vector("com", 3)
    if com is None:
        raise t.err(
            "com", "is missing: give its centre of mass in the tool frame [m], e.g. [0, 0, 0]"
        )
    box = t.vector("box", 3, positive=True)
    inertia = _inertia(t)
    if box is not None and inertia is not None:
        raise t.err("box", "and inertia both given: give one (a box's inertia follows from it)")
    carried = _windows(t)
    t.finish()
    return Payload(mass, com, inertia, box, carried)


def _inertia(t: Table) -> tuple[tuple[float, float, float], ...] | None:
    """``inertia``: a symmetric positive semi-definite 3x3 matrix [kg m^2], or None."""
    value = t.get("inertia")
    if value is None:
        return None
    rows = value if isinstance(value, list) and len(value) == 3 else None
    if rows is None or not all(isinstance(r, list) and len(r) == 3 for r in rows):
        raise t.err("inertia", f"= {short(value)} must be a 3x3 matrix [[..], [..], [..]]")
    matrix = np.array([t.numbers("inertia", r) for r in rows])
    scale = max(float(np.abs(matrix).max()), 1e-300)
    if not np.allclose(matrix, matrix.T, atol=1e-9 * scale):
        raise t.err("inertia", f"= {short(value)} is not symmetric; give Ixy, Ixz, Iyz twice")
    if np.linalg.eigvalsh(matrix).min() < -1e-9 * scale:
        raise t.err("inertia", f"= {short(value)} is not positive semi-definite [kg m^2]")
    return tuple(tuple(float(v) for v in r) for r in matrix)


def _windows(t: Table) -> tuple[tuple[int, int], ...] | None:
    """``carried``: [[pick, drop], ...] whole sample indices >= 0, or None (always carried)."""
    value = t.get("carried")
    if value is None:
        return None
    ok = isinstance(value, list) and value
    ok = ok and all(
        isinstance(w, list)
        and len(w) == 2
        and all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in w)
        and w[0] != w[1]
        for w in value
    )
    if not ok:
        raise t.err(
            "carried",
            f"= {short(value)} must be a list of [pick, drop] windows, two different whole "
            "sample indices >= 0 each, e.g. [[550, 2550]]; leave it out when always carried",
        )
    return tuple((int(a), int(b)) for a, b in value)


def check_payload(payload: Payload | None, n_samples: int, robot: bool, source: str) -> None:
    """Refuse a payload without a robot, or a ``carried`` window past the trajectory's last
    sample ``n_samples - 1``.

    Raises:
        ConfigError: naming ``source`` (the cell file) and what is wrong.
    """
    if payload is None:
        return
    if not robot:
        raise ConfigError(
            "has a [payload] but the run has no robot: give the URDF before the trajectory, or "
            "remove [payload]",
            source,
        )
    for pick, drop in payload.carried or ():
        if max(pick, drop) >= n_samples:
            raise ConfigError(
                f"payload.carried window [{pick}, {drop}] runs past the trajectory's last "
                f"sample {n_samples - 1}; give sample indices of the original cycle",
                source,
            )
