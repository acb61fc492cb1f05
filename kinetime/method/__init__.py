"""The paper's method: the trajectory, die areas, timing, the periodic spline refit, standards
and limits. It imports no robot, cell, view or report."""
