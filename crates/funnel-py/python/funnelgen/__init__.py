"""funnelgen: certified tracking-error funnels for motion planning.

Offline, :func:`synthesize` finds a funnel generator for a :class:`System` by sum-of-squares
programming; online, :func:`plan` plans in a :class:`Scene` with one or more
:class:`FunnelGenerator` objects and returns a :class:`Plan` whose funnels are certified, which
:meth:`Plan.check` re-checks on the true system; :func:`optimize` plans by trajectory
optimisation in scenes in state coordinates (the pendulum's evasive manoeuvre);
:func:`plan_waypoints` plans through a scene's waypoints by backward chaining (the U-turn).
:func:`synthesize_many` runs many syntheses on any ``concurrent.futures`` executor, a Dask
cluster's included; :mod:`funnelgen.plot` draws plans, funnels and regions with matplotlib (the
``funnelgen[plot]`` extra).

Arrays are numpy ``float64`` arrays in and out. Every error is a :class:`FunnelError`, a
subclass of ``ValueError``, with the core's message; a bad scene raises its subclass
:class:`InvalidScene`, a plan that cannot be read or checked :class:`InvalidPlan`, and a search
that finds no plan :class:`NoPlanFound`, each with ``kind`` and the indices at fault as
attributes.
"""

from ._funnelgen import (
    CheckReport,
    FunnelError,
    FunnelGenerator,
    InvalidPlan,
    InvalidScene,
    NoPlanFound,
    Plan,
    PlanOutcome,
    Planner,
    Polynomial,
    Scene,
    SdpRecord,
    SynthesisResult,
    System,
    TrajoptResult,
    VerifyReport,
    WaypointResult,
    __version__,
    optimize,
    plan,
    plan_many,
    plan_waypoints,
    synthesize,
)
from .batch import synthesize_many

__all__ = [
    "CheckReport",
    "FunnelError",
    "FunnelGenerator",
    "InvalidPlan",
    "InvalidScene",
    "NoPlanFound",
    "Plan",
    "PlanOutcome",
    "Planner",
    "Polynomial",
    "Scene",
    "SdpRecord",
    "SynthesisResult",
    "System",
    "TrajoptResult",
    "VerifyReport",
    "WaypointResult",
    "__version__",
    "optimize",
    "plan",
    "plan_many",
    "plan_waypoints",
    "synthesize",
    "synthesize_many",
]
