"""The pendulum's evasive manoeuvre from Python: shells, trajectory optimisation, the check.

    python examples/python/evasive.py [OUTDIR]

1. Loads the pendulum's two generators (tests/fixtures/pendulum_theta05.json, θ_r ≤ 0.5, and
   pendulum_theta09.json, θ_r ≤ 0.9) and shows that switching back between them has no sound
   plan: neither funnel lies inside the other.
2. Certifies shell decreases for both (``FunnelGenerator.with_shell``: V̂ decreases on
   ``c·β ≤ V̂ ≤ β`` while |θ_r| is small), which give the dwell times that make switching back
   sound.
3. Plans A → B → A by trajectory optimisation (``funnelgen.optimize``), prints the switching
   rule at both joints, re-checks the plan with closed-loop runs of the true pendulum, and
   writes the plan, an SVG (θ over time) and, with matplotlib, a PNG.

Everything goes to OUTDIR (a new temporary folder without one). Exit code 1 when a check fails.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import funnelgen

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "fixtures"


def main(argv: list[str]) -> int:
    """Runs the example into ``argv[1]`` (or a temporary folder); 0 when every check passed."""
    out = Path(argv[1]) if len(argv) > 1 else Path(tempfile.mkdtemp(prefix="funnelgen-evasive-"))
    out.mkdir(parents=True, exist_ok=True)
    scene = funnelgen.Scene.load(str(ROOT / "examples" / "scenes" / "pendulum_evasive.json"))
    a = funnelgen.FunnelGenerator.load(str(FIXTURES / "pendulum_theta05.json"))
    b = funnelgen.FunnelGenerator.load(str(FIXTURES / "pendulum_theta09.json"))

    # 1. Without shells: no sound schedule for A → B → A.
    plain = funnelgen.optimize(scene, [a, b], sequence=[0, 1, 0])
    print(f"without shells: {'a plan' if plain.plan is not None else 'no sound plan'} for A -> B -> A")

    # 2. Shells: A near the start, B for its dwell before the way back.
    a = a.with_shell(0.3, {"theta_r": (-0.05, 0.05)})
    for level in (0.9, 0.7, 0.5, 0.4, 0.3, 0.21):
        b = b.with_shell(level, {"theta_r": (-0.1, 0.1)})
    for name, g in (("A", a), ("B", b)):
        rates = ", ".join(f"{s['level']}: {s['rate']:.3f}" for s in g.certificate["shells"])
        print(f"{name} shells (level: rate) {rates}")

    # 3. The plan, its joints, the check on the true pendulum.
    r = funnelgen.optimize(scene, [a, b], sequence=[0, 1, 0])
    if r.plan is None or not r.certified:
        print("no certified plan")
        return 1
    print(f"A -> B -> A: switch steps {r.switch_steps}, effort {r.cost:.3f}, QP {1e3 * (r.qp_time or 0.0):.1f} ms")
    for j in r.joints:
        print(
            f"  joint t = {j['time']:.2f} s: level {j['level_before']:.3f} -> {j['level_after']:.3f}"
            f" (inclusion ratio {j['inclusion_ratio']:.2f}): {'sound' if j['passes'] else 'FAILS'}"
        )
    report = r.plan.check(trials=1000, keep_runs=20)
    print(f"check: {report.trials} runs, {report.funnel_escapes} above the level bound, passed {report.passed}")
    r.plan.save(str(out / "evasive.plan.json"))
    r.plan.to_svg(str(out / "evasive.svg"), runs=report)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from funnelgen import plot

        fig, ax = plt.subplots(figsize=(8, 3))
        plot.plot_plan(r.plan, ax=ax, runs=report)
        fig.tight_layout()
        fig.savefig(str(out / "evasive.png"), dpi=120)
        plt.close(fig)
    except ImportError:
        print("matplotlib is not installed: no PNG (pip install 'funnelgen[plot]')")
    print(f"wrote {out}")
    return 0 if report.passed else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
