"""The stamping cell and standard II: the cell's values (:mod:`.model`) read from ``cell.toml``
(:mod:`.reader`), press stroke curves (:mod:`.press`), collision geometry (:mod:`.geometry`), the
bodies' placements over the line period (:mod:`.scene`) and the FCL sweep (:mod:`.collision`)."""

from .model import Cell, Neighbour, PairRule, Pose, Solid, Station
from .reader import parse_cell, read_cell

__all__ = ["Cell", "Neighbour", "PairRule", "Pose", "Solid", "Station", "parse_cell", "read_cell"]
