"""Controllers by their cycle and units, and the named presets ``--controller`` offers
(:data:`CONTROLLERS`: one entry per controller, the list users see comes from it). Light: the
command line reads it while it parses."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigError


@dataclass(frozen=True)
class Controller:
    """A controller's cycle and units.

    Attributes:
        name: its preset name, or ``rate-<T>`` for ``--rate T``.
        cycle: T [s].
        degrees: revolute joints in [deg] and prismatic in [mm] (else [rad] and [m]).
        about: what it is, for the sidecar.
    """

    name: str
    cycle: float
    degrees: bool = False
    about: str = ""


#: The named presets, by ``--controller`` name.
CONTROLLERS: dict[str, Controller] = {
    c.name: c
    for c in (
        Controller("kuka-rsi-12ms", 0.012, True, "KUKA RSI, 12 ms cycle, axes in deg (mm)"),
        Controller("kuka-rsi-4ms", 0.004, True, "KUKA RSI fast mode, 4 ms cycle, deg (mm)"),
    )
}


def controller_of(rate: float | None, preset: str | None) -> Controller | None:
    """The controller ``--rate`` or ``--controller`` names, or None for neither.

    Raises:
        ConfigError: both given, an unknown preset, a rate that is not a positive number.
    """
    if rate is not None and preset is not None:
        raise ConfigError("give --rate S or --controller NAME, not both", "--rate")
    if preset is not None:
        if preset not in CONTROLLERS:
            raise ConfigError(
                f"{preset!r} is not a controller preset; choose one of {', '.join(CONTROLLERS)} "
                "or give --rate S",
                "--controller",
            )
        return CONTROLLERS[preset]
    if rate is None:
        return None
    if not (math.isfinite(rate) and rate > 0):
        raise ConfigError(f"= {rate} must be a positive cycle in seconds, e.g. 0.004", "--rate")
    return Controller(f"rate-{rate:g}", float(rate))
