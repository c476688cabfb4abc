"""Grasp planners behind one interface (:mod:`vgn.planners.base`), by name
(:mod:`vgn.planners.registry`): the built-in ``vgn``, ``giga`` and ``antipodal``, and those an
installed package adds through the entry point group ``vgn_inspect.planners``."""

from vgn.planners.base import GraspPlanner, Prediction, Scan, identity_of
from vgn.planners.registry import (
    ENTRY_POINT_GROUP,
    make_planner,
    planner_names,
    planner_spec,
    plugin_problems,
    register,
    reload_plugins,
)
from vgn.planners.spec import PlannerSpec

__all__ = [
    "GraspPlanner",
    "Prediction",
    "Scan",
    "identity_of",
    "ENTRY_POINT_GROUP",
    "PlannerSpec",
    "make_planner",
    "planner_names",
    "planner_spec",
    "plugin_problems",
    "register",
    "reload_plugins",
]
