"""Pictures of scenes, plans, funnels, regions and libraries with matplotlib.

matplotlib is an optional dependency (``pip install funnelgen[plot]``); it is imported when a
function of this module is called, never when the module is. Every function draws on the
``ax`` it is given, or on a new figure's axes, and returns those axes. Only public matplotlib
API is used: :class:`~matplotlib.patches.Ellipse`, :class:`~matplotlib.patches.Rectangle`,
:class:`~matplotlib.patches.Polygon`, :class:`~matplotlib.patches.Circle` patches and lines.

Every artist drawn carries a ``gid`` naming what it is, so a figure can be inspected (or
restyled) afterwards::

    ax = funnelgen.plot.plot_plan(plan, runs=plan.check(trials=50))
    funnels = [p for p in ax.patches if p.get_gid() == "funnel"]

The gids: ``workspace``, ``obstacle``, ``goal``, ``waypoint``, ``start`` (:func:`plot_scene`); ``tree``,
``funnel``, ``reference``, ``run`` (:func:`plot_plan`); ``funnel``, ``tracking``
(:func:`plot_funnel`); ``region``, ``region_max`` (:func:`plot_region`); ``library``,
``uncertified`` (:func:`plot_library`).

A cross-section ``(centre, shape)`` (from :meth:`FunnelGenerator.project`,
:meth:`FunnelGenerator.world_ellipse` or :meth:`Plan.sections`) is the ellipse
``{centre + y : yᵀ shape⁻¹ y ≤ 1}``: its semi-axes are the square roots of ``shape``'s
eigenvalues, along its eigenvectors.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Optional, Union

import numpy as np
import numpy.typing as npt

from ._funnelgen import CheckReport, FunnelError, FunnelGenerator, Plan, Scene, SynthesisResult

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.patches import Patch

__all__ = [
    "ellipse_patch",
    "section_indices",
    "plot_funnel",
    "plot_library",
    "plot_plan",
    "plot_region",
    "plot_scene",
]

Box = Mapping[str, tuple[float, float]]
"""Bounds by variable name, ``{name: (lo, hi)}``, as :attr:`FunnelGenerator.region`."""

_INSTALL_HINT = "funnelgen.plot needs matplotlib: pip install funnelgen[plot] (or pip install matplotlib)"

_OBSTACLE: dict[str, Any] = {"facecolor": "0.55", "edgecolor": "0.25", "alpha": 0.8}
_TIMED_OBSTACLE: dict[str, Any] = {"facecolor": "0.75", "edgecolor": "0.35", "alpha": 0.6, "hatch": "//"}
_GOAL: dict[str, Any] = {"facecolor": "tab:green", "edgecolor": "darkgreen", "alpha": 0.35}
_FUNNEL: dict[str, Any] = {"facecolor": "tab:blue", "edgecolor": "tab:blue", "alpha": 0.15, "linewidth": 0.8}


def _require() -> None:
    """Nothing when matplotlib is importable; an ImportError naming the extra otherwise."""
    try:
        import matplotlib  # noqa: F401
    except ImportError as e:  # pragma: no cover - exercised only without matplotlib
        raise ImportError(_INSTALL_HINT) from e


def _axes(ax: Optional[Axes]) -> Axes:
    """``ax``, or the axes of a new pyplot figure; an ImportError without matplotlib."""
    _require()
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, new = plt.subplots()
    return new


def ellipse_patch(centre: npt.ArrayLike, shape: npt.ArrayLike, **kwargs: Any) -> Patch:
    """The matplotlib :class:`~matplotlib.patches.Ellipse` of a 2-D cross-section.

    Args:
        centre: ``(2,)``, the ellipse's centre.
        shape: ``(2, 2)``, symmetric positive semidefinite: the ellipse is
            ``{centre + y : yᵀ shape⁻¹ y ≤ 1}``.
        **kwargs: Passed to ``Ellipse`` (``facecolor``, ``alpha``, ``gid``, ``label``, ...).

    Returns:
        The patch, not yet added to any axes.

    Raises:
        ValueError: ``centre`` is not ``(2,)`` or ``shape`` not ``(2, 2)``.
    """
    c = np.asarray(centre, dtype=np.float64)
    s = np.asarray(shape, dtype=np.float64)
    if c.shape != (2,) or s.shape != (2, 2):
        raise ValueError(f"an ellipse needs a (2,) centre and a (2, 2) shape, got {c.shape} and {s.shape}")
    w, v = np.linalg.eigh(0.5 * (s + s.T))
    w = np.clip(w, 0.0, None)
    # eigh sorts ascending: the major axis is the last eigenvector.
    angle = math.degrees(math.atan2(float(v[1, 1]), float(v[0, 1])))
    _require()
    from matplotlib.patches import Ellipse

    return Ellipse((float(c[0]), float(c[1])), 2.0 * math.sqrt(float(w[1])), 2.0 * math.sqrt(float(w[0])), angle=angle, **kwargs)


def _shape_patch(shape: Mapping[str, Any], **kwargs: Any) -> Patch:
    """The patch of a scene shape: ``{"box": [x0, y0, x1, y1]}``, ``{"polygon": [[x, y], ...]}``
    or ``{"disc": {"center": [x, y], "radius": r}}``."""
    _require()
    from matplotlib.patches import Circle, Polygon, Rectangle

    if "box" in shape:
        x0, y0, x1, y1 = (float(v) for v in shape["box"])
        return Rectangle((x0, y0), x1 - x0, y1 - y0, **kwargs)
    if "polygon" in shape:
        return Polygon(np.asarray(shape["polygon"], dtype=np.float64), closed=True, **kwargs)
    if "disc" in shape:
        d = shape["disc"]
        cx, cy = (float(v) for v in d["center"])
        return Circle((cx, cy), float(d["radius"]), **kwargs)
    raise ValueError(f"unknown scene shape with keys {sorted(shape)}: expected box, polygon or disc")


def _plot_scene_in_space(scene: Scene, ax: Optional[Axes], start: bool) -> Axes:
    """:func:`plot_scene` of a scene in space: refused, pointing to the pictures that draw one."""
    raise FunnelError(
        "plot_scene draws the plane; a scene in space is drawn as a top and a side view by "
        "`funnel show SCENE --svg OUT` (and as Foxglove primitives with --mcap)"
    )


def _plot_plan_in_space(plan: Plan, ax: Optional[Axes], runs: Any, tree: bool, every: int, sections: bool, legend: bool) -> Axes:
    """:func:`plot_plan` of a plan in space: refused, pointing to the pictures that draw one."""
    raise FunnelError(
        "plot_plan draws the plane; draw a plan in space with Plan.to_svg (a top and a side view) "
        "or Plan.to_mcap (Foxglove's 3D panel)"
    )


def plot_scene(scene: Scene, ax: Optional[Axes] = None, *, start: bool = True) -> Axes:
    """Draws a planning scene: the workspace's border, the obstacles, the goal and the start.

    A scene in space (``scene.dimension == 3``) raises :class:`FunnelError` pointing to
    ``funnel show SCENE --svg`` (a top and a side view) and ``--mcap``.

    Obstacles with a ``time_window`` (present only then) are drawn hatched and lighter, with
    their window written next to them; the scene's waypoints (if any) as open circles
    (``gid="waypoint"``, one line). The axes get equal aspect and the workspace as limits.

    Args:
        scene: The scene.
        ax: The axes to draw on; a new figure's when ``None``.
        start: Also mark the start position (the first two entries of ``scene.start``).

    Returns:
        The axes drawn on.
    """
    if scene.dimension == 3:
        return _plot_scene_in_space(scene, ax, start)
    ax = _axes(ax)
    from matplotlib.patches import Rectangle

    x0, y0, x1, y1 = (float(v) for v in scene.workspace)
    ws = Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, edgecolor="black", linewidth=1.0, gid="workspace")
    ax.add_patch(ws)
    for i, ob in enumerate(scene.obstacles):
        window = ob.get("time_window")
        style = _TIMED_OBSTACLE if window is not None else _OBSTACLE
        patch = _shape_patch(ob, gid="obstacle", label="obstacle" if i == 0 else None, **style)
        ax.add_patch(patch)
        if window is not None:
            bx0, by0, _, _ = _bounds_of(ob)
            ax.annotate(
                f"t ∈ [{float(window[0]):g}, {float(window[1]):g}]",
                (bx0, by0),
                fontsize=7,
                color="0.3",
                xytext=(0, -9),
                textcoords="offset points",
            )
    ax.add_patch(_shape_patch(scene.goal, gid="goal", label="goal", **_GOAL))
    coords = scene.coords
    if scene.waypoints and coords is None:
        wx = [float(w[0]) for w in scene.waypoints]
        wy = [float(w[1]) for w in scene.waypoints]
        ax.plot(wx, wy, marker="o", markerfacecolor="white", color="black", linestyle="none", gid="waypoint", label="waypoint")
    if start and coords is None:
        s = scene.start
        ax.plot([float(s[0])], [float(s[1])], marker="o", color="black", linestyle="none", gid="start", label="start")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    if coords is None:
        ax.set_aspect("equal")
        ax.set_xlabel("x")
        ax.set_ylabel("y")
    else:
        # A scene in state coordinates, e.g. (t, θ): the axes have different units.
        ax.set_xlabel(coords[0])
        ax.set_ylabel(coords[1])
    return ax


def _bounds_of(shape: Mapping[str, Any]) -> tuple[float, float, float, float]:
    """The bounding box ``(x0, y0, x1, y1)`` of a scene shape."""
    if "box" in shape:
        x0, y0, x1, y1 = (float(v) for v in shape["box"])
        return x0, y0, x1, y1
    if "polygon" in shape:
        p = np.asarray(shape["polygon"], dtype=np.float64)
        return float(p[:, 0].min()), float(p[:, 1].min()), float(p[:, 0].max()), float(p[:, 1].max())
    d = shape["disc"]
    cx, cy, r = float(d["center"][0]), float(d["center"][1]), float(d["radius"])
    return cx - r, cy - r, cx + r, cy + r


def section_indices(count: int, every: int) -> list[int]:
    """The sections :func:`plot_plan` draws out of ``count``: every ``every``-th from the first,
    and always the last (the funnel that must lie in the goal).

    Returns:
        The indices into the sections, ascending.

    Raises:
        ValueError: ``every`` is below 1.
    """
    if every < 1:
        raise ValueError(f"every must be at least 1, got {every}")
    idx = list(range(0, count, every))
    if count and idx[-1] != count - 1:
        idx.append(count - 1)
    return idx


def _run_arrays(runs: Union[CheckReport, Sequence[npt.ArrayLike], None]) -> list[npt.NDArray[np.float64]]:
    """Closed-loop runs as ``(T, 2)`` position arrays: a report's ``runs`` (``(T, 3)``,
    ``[t, x, y]``) or given arrays of ``[t, x, y]`` or ``[x, y]`` rows."""
    if runs is None:
        return []
    raw: Sequence[npt.ArrayLike] = runs.runs if isinstance(runs, CheckReport) else runs
    out = []
    for k, r in enumerate(raw):
        a = np.asarray(r, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] not in (2, 3):
            raise ValueError(f"runs[{k}] must be a (T, 3) array of [t, x, y] rows (or (T, 2) of [x, y]), got {a.shape}")
        out.append(a[:, -2:])
    return out


def plot_plan(
    plan: Plan,
    ax: Optional[Axes] = None,
    runs: Union[CheckReport, Sequence[npt.ArrayLike], None] = None,
    tree: bool = True,
    every: int = 1,
    *,
    sections: bool = True,
    legend: bool = True,
) -> Axes:
    """Draws a plan: its scene, the planner's tree, the funnel along it, the reference, runs.

    A plan in space (``plan.dimension == 3``) raises :class:`FunnelError` pointing to
    ``Plan.to_svg`` (a top and a side view) and ``Plan.to_mcap``.

    Args:
        plan: The plan.
        ax: The axes to draw on; a new figure's when ``None``.
        runs: Closed-loop runs to draw: a :class:`CheckReport` (its ``runs``, ``(T, 3)``
            arrays of ``[t, x, y]``) or a sequence of such arrays.
        tree: Draw the planner's tree (faint), when the plan kept it
            (``plan(..., record_tree=True)``); a plan without one draws none.
        every: Draw every ``every``-th funnel cross-section of :meth:`Plan.sections`, and the
            last one always (:func:`section_indices` says which).
        sections: Draw the cross-sections at all.
        legend: Add a legend.

    Returns:
        The axes drawn on: the tree is one line (``gid="tree"``, edges split by NaN), each
        cross-section an ``Ellipse`` patch (``gid="funnel"``), the reference one line
        (``gid="reference"``), each run one line (``gid="run"``).
    """
    if plan.dimension == 3:
        return _plot_plan_in_space(plan, ax, runs, tree, every, sections, legend)
    ax = plot_scene(plan.scene, ax)
    if tree:
        edges = plan.tree
        if edges:
            gap = np.full((1, 2), np.nan)
            joined = np.concatenate([part for e in edges for part in (np.asarray(e, dtype=np.float64)[:, :2], gap)])
            ax.plot(joined[:, 0], joined[:, 1], color="0.6", linewidth=0.5, alpha=0.6, gid="tree", label="tree")
    if sections:
        _, centres, shapes = plan.sections()
        for n, k in enumerate(section_indices(len(centres), every)):
            ax.add_patch(ellipse_patch(centres[k], shapes[k], gid="funnel", label="funnel" if n == 0 else None, **_FUNNEL))
    ax.plot(*_reference_xy(plan), color="tab:blue", linewidth=1.5, gid="reference", label="reference")
    for n, r in enumerate(_run_arrays(runs)):
        ax.plot(
            r[:, 0], r[:, 1], color="tab:red", linewidth=0.6, alpha=0.7, gid="run", label="closed loop" if n == 0 else None
        )
    ax.set_title(f"{plan.system}: plan of {plan.duration:.2f} s" + ("" if plan.certified else " (not certified)"))
    if legend:
        ax.legend(loc="best", fontsize="small")
    return ax


def _reference_xy(plan: Plan) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """The reference in the scene's plane: the position ``(x, y)``, or the scene's ``coords``
    (``"t"`` is plan time, any other name a reference state)."""
    coords = plan.scene.coords
    if coords is None:
        return plan.states[:, 0], plan.states[:, 1]
    names = plan.generators[0].state_vars

    def column(c: str) -> npt.NDArray[np.float64]:
        return plan.times if c == "t" else plan.states[:, names.index(c)]

    return column(coords[0]), column(coords[1])


def _reference_states(generator: FunnelGenerator, n: int, vary: Optional[str]) -> tuple[npt.NDArray[np.float64], list[str]]:
    """Reference states spread over the generator's region, and a label for each.

    The restricted reference states sit at their region's middle, the unrestricted ones at 0;
    ``vary`` (by default the first restricted state with a range) sweeps its range in ``n``
    steps.
    """
    names = generator.ref_state_vars
    region = generator.region

    def finite(v: str) -> bool:
        return v in region and all(math.isfinite(b) for b in region[v])

    base = np.array([0.5 * (region[v][0] + region[v][1]) if finite(v) else 0.0 for v in names], dtype=np.float64)
    if vary is None:
        vary = next((v for v in names if finite(v) and region[v][1] > region[v][0]), None)
        if vary is None:
            return base[None, :], [", ".join(f"{v} = {b:.3g}" for v, b in zip(names, base)) or "x_r"]
    elif vary not in names:
        raise ValueError(f"vary must be a reference state of the generator ({', '.join(names)}), got {vary!r}")
    elif not finite(vary):
        raise ValueError(f"{vary} is not restricted by the generator's region: pass x_r to choose its values")
    lo, hi = region[vary]
    j = names.index(vary)
    values = np.linspace(lo, hi, n) if n > 1 else np.array([0.5 * (lo + hi)])
    states = np.repeat(base[None, :], len(values), axis=0)
    states[:, j] = values
    return states, [f"{vary} = {v:.3g}" for v in values]


def plot_funnel(
    generator: FunnelGenerator,
    x_r: Optional[npt.ArrayLike] = None,
    coords: Sequence[int] = (0, 1),
    ax: Optional[Axes] = None,
    *,
    n: int = 5,
    vary: Optional[str] = None,
    t: float = 0.0,
    tracking: bool = True,
    cmap: str = "viridis",
    legend: bool = True,
) -> Axes:
    """Draws a generator's funnel cross-sections on two error coordinates.

    Each cross-section is :meth:`FunnelGenerator.project` at a reference state: the set of
    errors on ``coords`` that some error in the funnel ``V̂ ≤ β`` projects to.

    Args:
        generator: The funnel generator.
        x_r: Reference states, ``(n_r,)`` or ``(N, n_r)`` (in ``generator.ref_state_vars``
            order). ``None``: ``n`` states across the region, sweeping ``vary`` over its range
            with the other restricted states at their middle and the unrestricted ones at 0
            (for the pendulum: ``theta_r`` from -0.5 to 0.5 at ``omega_r = 0``).
        coords: Two indices into ``generator.error_vars``, the horizontal and vertical axis.
        ax: The axes to draw on; a new figure's when ``None``.
        n: How many reference states when ``x_r`` is ``None``.
        vary: The reference state swept when ``x_r`` is ``None``; by default the first
            restricted one.
        t: The generator's clock (for a time-varying generator).
        tracking: Also draw the tracking box on ``coords`` (dashed, ``gid="tracking"``).
        cmap: The colormap the sections are coloured from, in order.
        legend: Add a legend.

    Returns:
        The axes drawn on, with one ``Ellipse`` patch (``gid="funnel"``) per reference state.

    Raises:
        ValueError: ``coords`` is not two error indices, ``x_r`` has the wrong width, or
            ``vary`` is not a restricted reference state.
    """
    k = [int(c) for c in coords]
    errs = generator.error_vars
    if len(k) != 2 or not all(0 <= c < len(errs) for c in k):
        raise ValueError(f"coords must be two indices into error_vars {errs}, got {list(coords)}")
    if n < 1:
        raise ValueError(f"n must be at least 1, got {n}")
    nr = len(generator.ref_state_vars)
    if x_r is None:
        states, labels = _reference_states(generator, n, vary)
    else:
        states = np.atleast_2d(np.asarray(x_r, dtype=np.float64))
        if states.ndim != 2 or states.shape[1] != nr:
            raise ValueError(f"x_r must be ({nr},) or (N, {nr}) ({', '.join(generator.ref_state_vars)}), got {np.shape(x_r)}")
        labels = ["x_r = [" + ", ".join(f"{v:.3g}" for v in row) + "]" for row in states]
    ax = _axes(ax)
    import matplotlib

    colours = matplotlib.colormaps[cmap]
    for i, (row, label) in enumerate(zip(states, labels)):
        centre, shape = generator.project(row, k, t)
        colour = colours(i / max(len(states) - 1, 1))
        ax.add_patch(
            ellipse_patch(centre, shape, facecolor=colour, edgecolor=colour, alpha=0.3, linewidth=1.0, gid="funnel", label=label)
        )
    if tracking:
        bounds = json.loads(generator.to_json()).get("tracking_bounds")
        if bounds:
            (a0, a1), (b0, b1) = bounds[k[0]], bounds[k[1]]
            from matplotlib.patches import Rectangle

            ax.add_patch(
                Rectangle(
                    (a0, b0), a1 - a0, b1 - b0, fill=False, edgecolor="0.3", linestyle="--", gid="tracking", label="tracking box"
                )
            )
    ax.autoscale_view()
    ax.set_xlabel(errs[k[0]])
    ax.set_ylabel(errs[k[1]])
    ax.set_title(f"{generator.name}: funnel cross-sections (V̂ ≤ β)" + (f" at t = {t:g}" if t else ""))
    if legend:
        ax.legend(loc="best", fontsize="small")
    return ax


def _spec_region_max(generator: FunnelGenerator) -> dict[str, tuple[float, float]]:
    """``region_max`` of the ``[synthesis]`` table of the spec the generator embeds, or ``{}``.

    Needs ``tomllib`` (Python 3.11+) or ``tomli``; without either, ``{}``.
    """
    if sys.version_info >= (3, 11):
        import tomllib as toml_reader
    else:  # pragma: no cover - Python < 3.11
        try:
            import tomli as toml_reader  # type: ignore[import-not-found, unused-ignore]
        except ImportError:
            return {}
    try:
        table = toml_reader.loads(generator.system().to_toml()).get("synthesis", {})
    except Exception:  # the spec parsed in Rust; a reader that disagrees only loses the box
        return {}
    raw = table.get("region_max", {})
    out: dict[str, tuple[float, float]] = {}
    if isinstance(raw, dict):
        for name, b in raw.items():
            if isinstance(b, list) and len(b) == 2 and all(isinstance(v, (int, float)) for v in b):
                out[str(name)] = (float(b[0]), float(b[1]))
    return out


def plot_region(
    result_or_generator: Union[SynthesisResult, FunnelGenerator, Box],
    region_max: Optional[Box] = None,
    ax: Optional[Axes] = None,
    *,
    pair: Optional[tuple[str, str]] = None,
    legend: bool = True,
) -> Axes:
    """Draws a certified admissible region against ``region_max``, the box it could grow into.

    Args:
        result_or_generator: A :class:`SynthesisResult` (its ``region``; empty without a
            certificate), a :class:`FunnelGenerator` (its ``region``) or a region
            ``{name: (lo, hi)}``.
        region_max: The bounding box the synthesis was allowed to grow into. ``None``: the
            ``region_max`` of the ``[synthesis]`` table of the spec the generator embeds
            (when readable; pass it explicitly when the synthesis overrode it); ``{}``: none.
        ax: The axes to draw on; a new figure's when ``None``.
        pair: Two region variables ``(horizontal, vertical)``: draw the region and
            ``region_max`` as rectangles in that plane. ``None``: one horizontal bar per
            variable, the certified interval over the allowed one.
        legend: Add a legend.

    Returns:
        The axes drawn on: ``Rectangle`` patches with ``gid="region"`` (the certified region:
        one per variable, or one for ``pair``) and ``gid="region_max"`` (likewise, where
        ``region_max`` bounds the variable).

    Raises:
        ValueError: ``pair`` names a variable that neither box has.
    """
    generator: Optional[FunnelGenerator] = None
    title = "region"
    order: list[str] = []
    if isinstance(result_or_generator, SynthesisResult):
        region = dict(result_or_generator.region)
        generator = result_or_generator.generator
        title = f"{result_or_generator.system}: certified region" + ("" if generator is not None else " (no certificate)")
    elif isinstance(result_or_generator, FunnelGenerator):
        generator = result_or_generator
        region = dict(generator.region)
        title = f"{generator.name}: certified region"
    else:
        region = {str(k): (float(v[0]), float(v[1])) for k, v in result_or_generator.items()}
    if generator is not None:
        order = generator.ref_state_vars + generator.ref_input_vars
    if region_max is None:
        limits = _spec_region_max(generator) if generator is not None else {}
    else:
        limits = {str(k): (float(v[0]), float(v[1])) for k, v in region_max.items()}
    names = [v for v in order if v in region or v in limits]
    names += sorted((set(region) | set(limits)) - set(names))

    ax = _axes(ax)
    from matplotlib.patches import Rectangle

    allowed: dict[str, Any] = {"facecolor": "0.9", "edgecolor": "0.4", "linestyle": "--", "gid": "region_max"}
    certified: dict[str, Any] = {"facecolor": "tab:blue", "edgecolor": "tab:blue", "alpha": 0.6, "gid": "region"}
    if pair is not None:
        a, b = pair
        for v in (a, b):
            if v not in region and v not in limits:
                raise ValueError(f"pair names {v!r}, which is not a region variable ({', '.join(names)})")
        for box, style, label in ((limits, allowed, "region_max"), (region, certified, "certified")):
            if a in box and b in box and _finite(box[a]) and _finite(box[b]):
                (a0, a1), (b0, b1) = box[a], box[b]
                ax.add_patch(Rectangle((a0, b0), a1 - a0, b1 - b0, label=label, **style))
        ax.set_xlabel(a)
        ax.set_ylabel(b)
    else:
        for i, v in enumerate(names):
            if v in limits and _finite(limits[v]):
                lo, hi = limits[v]
                ax.add_patch(Rectangle((lo, i - 0.35), hi - lo, 0.7, label="region_max" if i == 0 else None, **allowed))
            if v in region and _finite(region[v]):
                lo, hi = region[v]
                ax.add_patch(Rectangle((lo, i - 0.25), hi - lo, 0.5, label="certified" if i == 0 else None, **certified))
        ax.set_yticks(range(len(names)))
        ax.set_yticklabels(names)
        ax.set_ylim(-0.75, len(names) - 0.25)
        ax.set_xlabel("bounds")
    ax.autoscale_view()
    ax.set_title(title)
    if legend and (region or limits):
        ax.legend(loc="best", fontsize="small")
    return ax


def _finite(b: tuple[float, float]) -> bool:
    """Both bounds finite (an unbounded side cannot be drawn)."""
    return math.isfinite(b[0]) and math.isfinite(b[1])


def plot_library(
    results: Sequence[SynthesisResult],
    x: Union[Sequence[float], Callable[[SynthesisResult], float]],
    y: Union[str, Callable[[SynthesisResult], float]],
    ax: Optional[Axes] = None,
    *,
    label: Optional[str] = None,
    xlabel: Optional[str] = None,
    ylabel: Optional[str] = None,
) -> Axes:
    """Draws one quantity of a library of syntheses against the parameter that varies.

    For a library over tracking bounds (see :func:`funnelgen.batch.synthesize_many`)::

        plot_library(results, x=bounds, y="u_r", xlabel="tracking bound")

    draws the certified ``u_r`` bound against the tracking bound.

    Args:
        results: The syntheses.
        x: The parameter of each result (as many as ``results``), or a function of a result.
        y: A region variable, whose certified upper bound is drawn, or a function of a result.
        ax: The axes to draw on; a new figure's when ``None``.
        label: The legend label of the line.
        xlabel: The horizontal axis's label (default ``"parameter"``).
        ylabel: The vertical axis's label (default ``"<y> bound"`` for a variable).

    Returns:
        The axes drawn on: the certified results as one line with markers
        (``gid="library"``), the ones without a certificate as crosses at 0
        (``gid="uncertified"``).

    Raises:
        ValueError: ``x`` has not one value per result.
    """
    xs = [float(x(r)) for r in results] if callable(x) else [float(v) for v in x]
    if len(xs) != len(results):
        raise ValueError(f"x has {len(xs)} values for {len(results)} results")

    def value(r: SynthesisResult) -> float:
        if callable(y):
            return float(y(r))
        return float(r.region[y][1]) if y in r.region else math.nan

    ax = _axes(ax)
    good = [(xv, value(r)) for xv, r in zip(xs, results) if r.certified]
    bad = [xv for xv, r in zip(xs, results) if not r.certified]
    good.sort()
    if good:
        ax.plot([g[0] for g in good], [g[1] for g in good], marker="o", gid="library", label=label or "certified")
    if bad:
        ax.plot(bad, [0.0] * len(bad), marker="x", linestyle="none", color="tab:red", gid="uncertified", label="no certificate")
    ax.set_xlabel(xlabel or "parameter")
    ax.set_ylabel(ylabel or (f"{y} bound" if isinstance(y, str) else "value"))
    ax.grid(True, alpha=0.3)
    if good or bad:
        ax.legend(loc="best", fontsize="small")
    return ax
