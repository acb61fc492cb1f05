"""The whole press line: presses in line order and the robots between them (:mod:`.model`, read
from ``line.toml`` by :mod:`.reader`); every robot retimed to one period, its die-area visits in
line time (:mod:`.plan`), the presses phased for all of them and standard II against each other
(:mod:`.check`; the two parts of each robot's check overlapping the phases, :mod:`.check_stage`),
the fastest line period (:mod:`.fastest`), run on a pool or a Dask cluster
(:mod:`.executor`), reported (:mod:`.report`) and drawn (:mod:`.timeline`)."""

from .model import Line, LineRobot
from .reader import read_line

__all__ = ["Line", "LineRobot", "read_line"]
