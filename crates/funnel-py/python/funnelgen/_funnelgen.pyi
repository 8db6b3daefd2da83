"""Type stubs of the compiled core, ``funnelgen._funnelgen``.

Arrays are numpy ``float64`` arrays. Inputs may be any array-like of numbers; a C-contiguous
``float64`` array is read without a copy. Shapes are checked and a wrong one is a
:class:`FunnelError` naming the argument, the shape it had and the shape it needs.
"""

import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, Optional, Union, overload

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.int64]
ArrayLike = npt.ArrayLike
PathLike = Union[str, os.PathLike[str]]

__version__: str

class FunnelError(ValueError):
    """An error reported by funnelgen's core, with the core's message."""

class NoPlanFound(FunnelError):
    """``plan`` found no plan within its limits; the message says why."""

class InvalidScene(FunnelError):
    """A scene that is not valid.

    ``kind`` names the cause: ``parse``, ``shape``, ``time_window``, ``waypoint_form``,
    ``waypoint_blocked``, ``waypoints_with_coords``, ``coords``, ``start`` or ``start_blocked``;
    the other attributes name the parts of the scene at fault (``None`` where there is none).
    """

    kind: str
    obstacle: Optional[int]
    waypoint: Optional[int]
    position: Optional[list[float]]

class InvalidPlan(FunnelError):
    """A plan that cannot be read, checked or drawn (a bad scene in it is an :class:`InvalidScene`).

    ``kind`` names the cause: ``io``, ``parse``, ``format``, ``inconsistent``, ``no_generator``,
    ``generator``, ``mixed_systems``, ``metadata``, ``evaluation``, ``unsupported``, ``options``,
    ``too_much_work`` or ``worker_panicked``; ``segment`` and ``generator`` the indices at fault
    and ``path`` the file (``None`` where there is none).
    """

    kind: str
    segment: Optional[int]
    generator: Optional[int]
    path: Optional[str]

class Polynomial:
    """A sparse multivariate polynomial with named variables."""

    @staticmethod
    def from_json(text: str) -> Polynomial: ...
    @staticmethod
    def var(name: str) -> Polynomial: ...
    def to_json(self) -> str: ...
    @property
    def vars(self) -> list[str]: ...
    def degree(self) -> int: ...
    def __call__(self, values: Mapping[str, float]) -> float: ...
    def derivative(self, name: str) -> Polynomial: ...
    def __add__(self, o: Polynomial) -> Polynomial: ...
    def __sub__(self, o: Polynomial) -> Polynomial: ...
    def __mul__(self, o: Polynomial) -> Polynomial: ...
    def __eq__(self, o: object) -> bool: ...

class System:
    """A dynamical system with its reference model and error map."""

    @staticmethod
    def load(name_or_path: PathLike) -> System: ...
    @staticmethod
    def from_toml(text: str) -> System: ...
    @staticmethod
    def builtins() -> list[str]: ...
    def to_toml(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def states(self) -> list[str]: ...
    @property
    def inputs(self) -> list[str]: ...
    @property
    def disturbances(self) -> list[str]: ...
    @property
    def error_vars(self) -> list[str]: ...
    @property
    def frame(self) -> Optional[str]:
        """The frame in words (position, heading, convention), or None without a position."""
    @property
    def position_states(self) -> Optional[list[int]]:
        """The indices of the position states, or None."""
    @property
    def input_bounds(self) -> FloatArray: ...
    @property
    def disturbance_bounds(self) -> FloatArray: ...
    def f(self, x: ArrayLike, u: ArrayLike, d: Optional[ArrayLike] = None) -> FloatArray: ...
    def error(self, x: ArrayLike, x_r: ArrayLike) -> FloatArray: ...
    def error_dynamics(self, domain: Mapping[str, tuple[float, float]], taylor_degree: int = 3) -> dict[str, Any]: ...

class VerifyReport:
    """The Monte Carlo check of a generator on the true system."""

    trials: int
    funnel_escapes: int
    tracking_escapes: int
    max_level: float
    seconds: float
    generator: FunnelGenerator
    """The generator with this result recorded in its certificate (as ``funnel verify`` writes it)."""
    @property
    def passed(self) -> bool: ...

class FunnelGenerator:
    """A funnel generator: V̂, the level β, the feedback K̂ and the region it holds on."""

    @staticmethod
    def load(path: PathLike) -> FunnelGenerator: ...
    @staticmethod
    def from_json(text: str) -> FunnelGenerator: ...
    def to_json(self) -> str: ...
    def save(self, path: PathLike) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def system_name(self) -> str: ...
    def system(self) -> System: ...
    @property
    def error_vars(self) -> list[str]: ...
    @property
    def state_vars(self) -> list[str]: ...
    @property
    def ref_state_vars(self) -> list[str]: ...
    @property
    def ref_input_vars(self) -> list[str]: ...
    @property
    def beta(self) -> float: ...
    @property
    def projection_is_exact(self) -> bool: ...
    @property
    def certified(self) -> bool: ...
    @property
    def region(self) -> dict[str, tuple[float, float]]: ...
    @property
    def certificate(self) -> dict[str, Any]: ...
    @property
    def v(self) -> Polynomial: ...
    @property
    def k(self) -> list[Polynomial]: ...
    @overload
    def value(self, e: Sequence[float], x_r: Sequence[float], t: Optional[float] = None) -> float: ...
    @overload
    def value(
        self, e: ArrayLike, x_r: ArrayLike, t: Union[float, ArrayLike, None] = None
    ) -> Union[float, FloatArray]: ...
    def contains_error(
        self, e: ArrayLike, x_r: ArrayLike, t: Union[float, ArrayLike, None] = None
    ) -> Union[bool, BoolArray]: ...
    def contains(
        self, x: ArrayLike, x_r: ArrayLike, t: Union[float, ArrayLike, None] = None
    ) -> Union[bool, BoolArray]: ...
    def feedback(
        self, e: ArrayLike, x_r: ArrayLike, u_r: ArrayLike, t: Union[float, ArrayLike, None] = None
    ) -> FloatArray: ...
    def project(self, x_r: ArrayLike, coords: Sequence[int], t: float = 0.0) -> tuple[FloatArray, FloatArray]: ...
    def world_ellipse(self, x_r: ArrayLike, states: Sequence[int], t: float = 0.0) -> tuple[FloatArray, FloatArray]: ...
    def verify(self, trials: int = 1000, seed: int = 1, duration: float = 3.0) -> VerifyReport: ...
    def check(self) -> dict[str, object]: ...
    def with_shell(
        self, level: float, box: Optional[Mapping[str, tuple[float, float]]] = None
    ) -> FunnelGenerator: ...
    def with_shells_into(
        self,
        others: Union[FunnelGenerator, Sequence[FunnelGenerator]],
        box: Optional[Mapping[str, tuple[float, float]]] = None,
        rungs: int = 12,
    ) -> FunnelGenerator: ...

class SdpRecord:
    """One SDP of a synthesis, as its log line: which step, at which region scale, the result."""

    index: int
    step: str
    p: float
    iteration: int
    gamma: Optional[float]
    status: str
    certified: bool
    seconds: float
    solver_iterations: int
    rows: int
    columns: int
    nnz: int
    largest_gram: int

class SynthesisResult:
    """What a synthesis found: the generator (or None), the bracket on p, the region, the log."""

    generator: Optional[FunnelGenerator]
    p_certified: Optional[float]
    p_failed: Optional[float]
    region: dict[str, tuple[float, float]]
    gamma: Optional[float]
    margins: dict[str, float]
    sdps: list[SdpRecord]
    seconds: float
    system: str
    chosen: list[str]
    why_uncertified: Optional[str]
    @property
    def certified(self) -> bool: ...

def synthesize(
    system: System,
    *,
    progress: Optional[Callable[[SdpRecord], object]] = None,
    threads: int = 1,
    **options: Any,
) -> SynthesisResult: ...

class Scene:
    """A planning scene in the plane or in space: workspace (4 or 6 numbers), obstacles (boxes, polygons, discs in the
    plane; boxes, spheres, cylinders, convex hulls in space; optional time windows), start, goal, waypoints."""

    @staticmethod
    def load(path: PathLike) -> Scene: ...
    @staticmethod
    def from_json(text: str) -> Scene: ...
    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> Scene: ...
    def to_json(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...
    def save(self, path: PathLike) -> None: ...
    @property
    def workspace(self) -> FloatArray:
        """``(4,)`` in the plane, ``(6,)`` in space."""
    @property
    def dimension(self) -> int:
        """2 (the plane) or 3 (space)."""
    @property
    def coords(self) -> Optional[tuple[str, str]]:
        """The scene's state coordinates, or ``None`` (always ``None`` in space)."""
    @property
    def start(self) -> FloatArray: ...
    @property
    def goal(self) -> dict[str, Any]: ...
    @property
    def obstacles(self) -> list[dict[str, Any]]: ...
    @property
    def waypoints(self) -> list[list[float]]: ...

class CheckReport:
    """``Plan.check``: the plan re-checked from its data, then closed-loop runs of the true system."""

    passed: bool
    problems: list[str]
    reference_error: float
    reference_drift: float
    proofs_checked: int
    scene_samples: int
    trials: int
    funnel_escapes: int
    collisions: int
    goal_misses: int
    max_level: float
    start_level: Optional[float]
    seconds: float
    runs: list[FloatArray]

class Plan:
    """A plan (the ``funnelgen.plan/1`` file) in the plane or in space: reference, generators per segment, scene, stats."""

    @staticmethod
    def load(path: PathLike) -> Plan: ...
    @staticmethod
    def from_json(text: str) -> Plan: ...
    def to_json(self) -> str: ...
    def save(self, path: PathLike) -> None: ...
    @property
    def system(self) -> str: ...
    @property
    def dimension(self) -> int:
        """2 (a plan in the plane) or 3 (in space)."""
    @property
    def scene(self) -> Scene: ...
    @property
    def generators(self) -> list[FunnelGenerator]: ...
    @property
    def duration(self) -> float: ...
    @property
    def certified(self) -> bool: ...
    @property
    def times(self) -> FloatArray: ...
    @property
    def positions(self) -> FloatArray:
        """The reference position at every sample, ``(N, 2)`` in the plane, ``(N, 3)`` in space: the system's position
        states."""
    @property
    def states(self) -> FloatArray: ...
    @property
    def inputs(self) -> FloatArray: ...
    @property
    def segment_of_sample(self) -> IntArray: ...
    @property
    def segments(self) -> list[dict[str, Any]]: ...
    @property
    def stats(self) -> dict[str, Any]: ...
    @property
    def tree(self) -> list[FloatArray]: ...
    def sections(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(times (K,), centres (K, d), shapes (K, d, d))``, ``d`` = 2 in the plane, 3 in space."""
    def check(self, trials: int = 200, seed: int = 1, keep_runs: int = 40) -> CheckReport:
        """The re-check from the plan alone, then closed-loop runs of the true system (either dimension)."""
    def to_svg(self, path: PathLike, runs: Optional[CheckReport] = None) -> None: ...
    def svg(self, runs: Optional[CheckReport] = None) -> str: ...
    def to_mcap(self, path: PathLike, runs: Optional[CheckReport] = None) -> None: ...

class PlanOutcome:
    """One planning run of ``plan_many``: the plan or None, its stats, and why it failed."""

    plan: Optional[Plan]
    stats: dict[str, Any]
    failure: Optional[str]
    @property
    def success(self) -> bool: ...

def plan(
    scene: Scene,
    generators: Union[FunnelGenerator, Sequence[FunnelGenerator]],
    *,
    seed: int = 1,
    time_limit: float = 10.0,
    shortcut: bool = True,
    allow_uncertified: bool = False,
    record_tree: bool = False,
    **options: Any,
) -> Plan: ...
def plan_many(
    scene: Scene,
    generators: Union[FunnelGenerator, Sequence[FunnelGenerator]],
    seeds: Iterable[int],
    *,
    time_limit: float = 10.0,
    shortcut: bool = True,
    allow_uncertified: bool = False,
    **options: Any,
) -> list[PlanOutcome]: ...

class TrajoptResult:
    """What ``optimize`` found: the best plan or None, whether its switches are sound, the search's counts."""

    plan: Optional[Plan]
    certified: bool
    sequence: Optional[list[int]]
    switch_steps: Optional[list[int]]
    cost: Optional[float]
    qp_time: Optional[float]
    joints: list[dict[str, Any]]
    sequences: list[tuple[list[int], bool]]
    schedules: int
    qps: int
    seconds: float

def optimize(
    scene: Scene,
    generators: Union[FunnelGenerator, Sequence[FunnelGenerator]],
    *,
    sequence: Optional[Sequence[int]] = None,
    dt: Optional[float] = None,
    steps: Optional[int] = None,
) -> TrajoptResult: ...

class WaypointResult:
    """What ``plan_waypoints`` found: the plan through the waypoints, its legs and entry levels, the check."""

    plan: Plan
    certified: bool
    entry_level: float
    problems: list[str]
    legs_evaluated: int
    legs: list[dict[str, Any]]
    seconds: float

def plan_waypoints(
    scene: Scene,
    generators: Union[FunnelGenerator, Sequence[FunnelGenerator]],
    *,
    max_dt: Optional[float] = None,
    headings: Optional[int] = None,
    turn_widths: Optional[Sequence[float]] = None,
    clocks: Optional[int] = None,
    max_expansions: Optional[int] = None,
    allow_uncertified: bool = False,
) -> WaypointResult: ...

class Planner:
    """A planning problem checked once and planned many times (OMPL's ``SimpleSetup``)."""

    def __init__(
        self,
        scene: Scene,
        generators: Union[FunnelGenerator, Sequence[FunnelGenerator]],
        *,
        seed: int = 1,
        time_limit: float = 10.0,
        shortcut: bool = True,
        allow_uncertified: bool = False,
        record_tree: bool = False,
        **options: Any,
    ) -> None: ...
    def plan(self, seed: Optional[int] = None) -> Plan: ...
    def plan_many(self, seeds: Iterable[int]) -> list[PlanOutcome]: ...
    @property
    def certified(self) -> bool: ...
    @property
    def planner(self) -> str:
        """The planner the scene calls for: ``"rrt"``, ``"waypoints"`` or ``"trajopt"``."""
