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

The kernel is computed on a grid (Saint-Pierre's scheme): a point stays when, for every
adversary value on a grid of θ_r and both ends of u_r (ė_ω is affine in u_r), some input keeps
its Euler step in the current set. Each test is *optimistic for the controller*: the step may
land anywhere within half a grid cell of where it goes, and every input in [−1.15, 1.15] is
tried at once (the step's e_θ does not depend on u, its e_ω moves along an interval). So the
computed set contains the true discrete kernel; an empty computed set says the task is
infeasible at that p up to the time step. The script bisects on p for the largest p whose
kernel contains e = 0, at three discretisations.

    .venv/bin/python scripts/pendulum_viability.py     # θ̄ = 0.5 and 0.9, three grids; numpy
"""

import sys

import numpy as np


def kernel(p, theta_max, n=161, cells=None, slack=0.5, thetas=41, max_iter=4000):
    """The computed kernel at p (boolean n×n over e_θ × e_ω), and its iteration count.

    A step moves the fastest error by about `cells` grid cells (default: 8 % of the grid);
    `slack` is how far from its landing point, in cells, a step may be counted as landing."""
    h = 0.4 / (n - 1)
    e = np.linspace(-0.2, 0.2, n)
    eth, eom = np.meshgrid(e, e, indexing="ij")
    if cells is None:
        cells = max(1.0, 0.08 * n)
    dt = cells * h / 0.5  # the fastest error motion is about 0.5 per second
    adv_theta = np.linspace(-theta_max, theta_max, thetas)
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


def largest_p(theta_max, n, cells, lo=0.0, hi=1.15, tol=0.002):
    """Bisection on p for the largest p whose computed kernel contains e = 0."""
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        k, _ = kernel(mid, theta_max, n=n, cells=cells)
        if contains_origin(k):
            lo = mid
        else:
            hi = mid
    return lo, hi


def main():
    # Three discretisations: the grid, and the time step (cells moved per step by the fastest
    # error, 4 %, 16 % and 4 % of the grid: dt = 0.032 s, 0.128 s, 0.032 s).
    for theta_max, ours in ((0.5, 0.738), (0.9, 0.457)):
        for n, cells in ((161, 6.44), (161, 25.8), (321, 12.9)):
            lo, hi = largest_p(theta_max, n, cells)
            print(
                f"theta_r <= {theta_max}: grid {n}x{n}, dt {cells * 0.4 / (n - 1) / 0.5:.3f} s: the kernel holds e = 0 "
                f"up to p in [{lo:.3f}, {hi:.3f}]; synthesis certifies {ours}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
