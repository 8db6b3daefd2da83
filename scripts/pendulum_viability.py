#!/usr/bin/env python3
"""How far can any funnel of the pendulum task reach? A viability-kernel estimate.

The certificate synthesis looks for (docs/GUIDE.md §3) asks, for `V̂` independent of the
reference, that `V̂` decrease on the funnel's boundary for *every* `(θ_r, u_r)` of the region,
with the feedback free to depend on `(e, θ_r, u_r)`. Such a funnel is a set of errors inside the
tracking box that the controller keeps invariant while an adversary picks `(θ_r, u_r)` in the
region at every instant. The largest such set is the viability (discriminating) kernel of

    ė_θ = e_ω − 0.2 sin(θ_r + e_θ)
    ė_ω = sin(θ_r + e_θ) + u − u_r,      |u| ≤ 1.15,  |θ_r| ≤ θ̄,  |u_r| ≤ p,

in the box |e_θ|, |e_ω| ≤ 0.2. When the kernel is empty at p, no funnel of that kind exists at
p — of any shape or degree, polynomial or not, and for any feedback.

A funnel that may depend on θ_r as well (`V̂(e, θ_r)`, the paper's form and `degree_v_ref`) is
not covered by that: θ_r cannot jump. It is bounded by the *frozen* kernel instead, the same
system with θ_r held at one value and only u_r adversarial. The certificate asks `V̂` to
decrease on the funnel's boundary at every point of the region, and (θ_r, ω_r = 0, u_r) is one
for every u_r, where θ̇_r = ω_r = 0 makes `V̂`'s rate that of the frozen system. So each slice
{e : V̂(e, θ_r) ≤ β} is invariant for the frozen system at its θ_r, whatever `V̂`'s shape, and
no such funnel exists at a p where the frozen kernel at some θ_r ∈ [−θ̄, θ̄] loses e = 0. (A `V̂`
that depends on ω_r as well is not bounded by this: its rate has the term ∂V̂/∂ω_r · u_r, and
its slices may use that a reference cannot hold u_r = −p near θ_r = θ̄ for long without leaving
the region. `degree_v_ref` builds no such `V̂`.)

The kernel is computed on a grid (Saint-Pierre's scheme): a point stays when, for every
adversary value (a grid of θ_r and both ends of u_r; fewer values than the region has, which
favours the controller), some input in [−1.15, 1.15] keeps its Euler step within `slack` grid
cells of a point of the current set (every input is tried at once: the step's e_θ does not
depend on u, its e_ω moves along an interval). Two slacks give two estimates:

* **outer**, `slack = 1.1`: the computed set contains the true kernel of the Euler steps. A true
  kernel point lies within half a cell of a grid point; that grid point's step lands within
  half a cell times the step's Lipschitz factor (1 + 1.2·dt ≤ 1.16 per axis here) of the true
  point's step, which lies in the kernel, hence within half a cell of a grid point of the
  computed set: 0.5 + 0.5·1.16 ≤ 1.1 cells in all. So where the outer set loses e = 0, no
  funnel exists, up to the time step (Euler steps against the continuous-time system).
* **central**, `slack = 0.5` (a step counts where it rounds to): a consistent scheme without
  that guarantee, the best guess of where the limit is.

Both converge to the same kernel as the grid is refined; the script bisects on p for the largest
p whose computed kernel contains e = 0, for θ_r jumping and for θ_r frozen, at several
discretisations.

    .venv/bin/python scripts/pendulum_viability.py            # θ̄ = 0.5 and 0.9; numpy
    .venv/bin/python scripts/pendulum_viability.py --frozen   # only the frozen kernels (fast)
"""

import sys

import numpy as np

TASKS = ((0.5, "0.745"), (0.9, "0.460"))
"""θ̄ of each task and the best bound synthesis certifies for it (docs/REPRODUCTION.md)."""

CENTRAL, OUTER = 0.5, 1.1
"""The two slacks of the module doc, in grid cells."""

JUMPING = ((161, 6.44, CENTRAL), (161, 25.8, CENTRAL), (321, 12.9, CENTRAL), (321, 12.9, OUTER))
"""Discretisations of the jumping kernel: the grid, the cells the fastest error moves per step
(4 %, 16 % and 4 % of the grid: dt = 0.032 s, 0.128 s, 0.032 s), the slack."""

FROZEN = JUMPING + ((641, 25.8, CENTRAL), (641, 12.9, CENTRAL), (641, 25.8, OUTER))
"""The frozen kernel is 41 times cheaper per step (one θ_r): two finer grids as well (dt 0.032 s
and 0.016 s)."""


def kernel(p, theta_max, n=161, cells=None, slack=CENTRAL, thetas=41, max_iter=4000, frozen=None):
    """The computed kernel at p (boolean n×n over e_θ × e_ω), and its iteration count.

    A step moves the fastest error by about `cells` grid cells (default: 8 % of the grid);
    `slack` is how far from its landing point, in cells, a step may be counted as landing.
    The adversary's θ_r takes `thetas` values in [−θ̄, θ̄] at every step, or only `frozen`."""
    h = 0.4 / (n - 1)
    e = np.linspace(-0.2, 0.2, n)
    eth, eom = np.meshgrid(e, e, indexing="ij")
    if cells is None:
        cells = max(1.0, 0.08 * n)
    dt = cells * h / 0.5  # the fastest error motion is about 0.5 per second
    adv_theta = np.linspace(-theta_max, theta_max, thetas) if frozen is None else np.array([frozen])
    k = np.ones((n, n), dtype=bool)
    for it in range(max_iter):
        # Prefix sums along e_ω for the interval test "some e_ω' in [lo, hi] of column j is in K".
        pref = np.concatenate([np.zeros((n, 1), dtype=np.int64), np.cumsum(k, axis=1)], axis=1)
        keep = k.copy()
        for th_r in adv_theta:
            s = np.sin(th_r + eth)
            eth_next = eth + dt * (eom - 0.2 * s)
            # Optimistic: any column within half a cell of the landing point.
            j_lo = np.clip(np.ceil((eth_next + 0.2) / h - slack - 1e-9), 0, n - 1).astype(int)
            j_hi = np.clip(np.floor((eth_next + 0.2) / h + slack + 1e-9), 0, n - 1).astype(int)
            outside_t = (eth_next < -0.2 - slack * h) | (eth_next > 0.2 + slack * h)
            for ur in (-p, p):
                lo = eom + dt * (s - ur - 1.15)
                hi = eom + dt * (s - ur + 1.15)
                i_lo = np.clip(np.ceil((lo + 0.2) / h - slack - 1e-9), 0, n).astype(int)
                i_hi = np.clip(np.floor((hi + 0.2) / h + slack + 1e-9), -1, n - 1).astype(int)
                ok = np.zeros((n, n), dtype=bool)
                for dj in range(0, int((j_hi - j_lo).max()) + 1):
                    j = np.minimum(j_lo + dj, n - 1)
                    valid = (j_lo + dj) <= j_hi
                    cnt = pref[j, np.clip(i_hi + 1, 0, n)] - pref[j, np.clip(i_lo, 0, n)]
                    ok |= valid & (i_hi >= i_lo) & (cnt > 0)
                keep &= ok & ~outside_t
        if (keep == k).all():
            return k, it
        k = keep
        if not k.any():
            return k, it
    return k, max_iter


def contains_origin(k):
    n = k.shape[0]
    return bool(k[n // 2, n // 2])


def largest_p(theta_max, n, cells, slack=CENTRAL, lo=0.0, hi=1.15, tol=0.001, frozen=None):
    """Bisection on p for the largest p whose computed kernel contains e = 0."""
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        k, _ = kernel(mid, theta_max, n=n, cells=cells, slack=slack, frozen=frozen)
        if contains_origin(k):
            lo = mid
        else:
            hi = mid
    return lo, hi


def describe(n, cells, slack):
    kind = "outer" if slack == OUTER else "central"
    return f"grid {n}x{n}, dt {cells * 0.4 / (n - 1) / 0.5:.3f} s, {kind} (slack {slack})"


def main(argv):
    frozen_only = "--frozen" in argv[1:]
    for theta_max, ours in TASKS:
        if not frozen_only:
            for n, cells, slack in JUMPING:
                lo, hi = largest_p(theta_max, n, cells, slack=slack)
                print(
                    f"theta_r <= {theta_max}, theta_r jumping: {describe(n, cells, slack)}: the kernel holds e = 0 "
                    f"up to p in [{lo:.4f}, {hi:.4f}]; synthesis certifies {ours}",
                    flush=True,
                )
        # Frozen: the smallest limit over θ_r (by symmetry θ_r ≥ 0 suffices) bounds every
        # V̂(e, θ_r); a scan on the coarsest grid finds where it is, the other grids refine it.
        n, cells, slack = FROZEN[0]
        scan = [(th, largest_p(theta_max, n, cells, slack=slack, frozen=th)) for th in np.linspace(0.0, theta_max, 6)]
        worst = min(scan, key=lambda s: s[1][0])[0]
        for th, (lo, hi) in scan:
            print(f"theta_r <= {theta_max}, theta_r frozen at {th:.2f}: {describe(n, cells, slack)}: p in [{lo:.4f}, {hi:.4f}]", flush=True)
        for n, cells, slack in FROZEN[1:]:
            lo, hi = largest_p(theta_max, n, cells, slack=slack, frozen=worst)
            print(
                f"theta_r <= {theta_max}, theta_r frozen at {worst:.2f}: {describe(n, cells, slack)}: p in [{lo:.4f}, {hi:.4f}]",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
