"""Experiments built on :func:`quadbench.simulate`: breaking points, the paper reproduction."""

from .breaking import BreakingPoint, breaking_point, feasibility_bound

__all__ = ["BreakingPoint", "breaking_point", "feasibility_bound"]
