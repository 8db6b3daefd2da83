"""`synthesize(system, **options)`: keyword options over the spec, the progress callback, the
result object."""

import pickle

import numpy as np

import pytest

import funnelgen

from test_synthesis import SCALAR


@pytest.fixture(scope="module")
def scalar():
    return funnelgen.System.from_toml(SCALAR.format(delta=0.3))


def test_keyword_options_override_the_spec(scalar):
    # With |d| <= 0.3 the bound is |u_r| < 0.7; a region_max of 0.5 caps it there instead.
    r = funnelgen.synthesize(scalar, region_max={"x_r": (-5, 5), "u_r": (-0.5, 0.5)})
    assert r.certified
    lo, hi = r.region["u_r"]
    assert hi == pytest.approx(0.5, abs=1e-9) and lo == pytest.approx(-0.5, abs=1e-9)
    # A coarser bisection takes fewer SDPs than the spec's default.
    fine = funnelgen.synthesize(scalar)
    coarse = funnelgen.synthesize(scalar, bisection_tol=0.05)
    assert len(coarse.sdps) < len(fine.sdps)
    assert coarse.p_certified <= fine.p_certified + 1e-12


def test_an_unknown_option_is_refused_with_a_suggestion(scalar):
    with pytest.raises(funnelgen.FunnelError, match="degree_kk.*degree_k"):
        funnelgen.synthesize(scalar, degree_kk=2)
    with pytest.raises(funnelgen.FunnelError, match="degree_k"):
        funnelgen.synthesize(scalar, degree_k="two")
    with pytest.raises(funnelgen.FunnelError, match="None has no TOML form"):
        funnelgen.synthesize(scalar, degree_k=None)


def test_progress_receives_every_sdp_in_order(scalar):
    seen = []
    r = funnelgen.synthesize(scalar, progress=seen.append)
    assert [s.index for s in seen] == list(range(len(r.sdps)))
    assert [(s.step, s.p, s.gamma) for s in seen] == [(s.step, s.p, s.gamma) for s in r.sdps]
    assert {s.step for s in seen} <= {"controller", "lyapunov", "margin", "shape"}
    assert all(s.seconds >= 0 and s.rows > 0 and s.columns > 0 for s in seen)


def test_an_exception_in_progress_stops_the_synthesis_and_propagates(scalar):
    calls = []

    def stop(record):
        calls.append(record)
        raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        funnelgen.synthesize(scalar, progress=stop)
    assert len(calls) == 1, "the synthesis stopped after the SDP whose callback raised"


def test_the_result_pickles_with_its_generator(scalar):
    r = funnelgen.synthesize(scalar)
    back = pickle.loads(pickle.dumps(r))
    assert back.certified and back.p_certified == r.p_certified and back.region == r.region
    assert back.generator.to_json() == r.generator.to_json()
    assert [s.gamma for s in back.sdps] == [s.gamma for s in r.sdps]
    assert back.chosen == r.chosen
    assert back.why_uncertified is None and r.why_uncertified is None
    assert "certified=true" in repr(back)


def test_verify_returns_a_report_with_the_result_recorded(scalar):
    g = funnelgen.synthesize(scalar).generator
    assert g.certificate["monte_carlo"] is None
    report = g.verify(trials=100, seed=4)
    assert report.passed and report.trials == 100
    mc = report.generator.certificate["monte_carlo"]
    assert mc["trials"] == 100 and mc["funnel_escapes"] == 0 and mc["seed"] == 4
    assert report.generator.certified


@pytest.fixture(scope="module")
def drift():
    """`ẋ = x²/2 + u` (tests/fixtures/quadratic_drift.toml) and its synthesis with V̂ = pe²."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "tests" / "fixtures" / "quadratic_drift.toml").read_text()
    system = funnelgen.System.from_toml(text)
    return system, funnelgen.synthesize(system)


def test_degree_v_ref_makes_the_funnel_depend_on_the_reference_from_python(drift):
    # ẋ = x²/2 + u: the error dynamics change with x_r, so V̂ = p(x_r)e² certifies more.
    system, plain = drift
    rich = funnelgen.synthesize(system, degree_v_ref=2)
    assert plain.certified and rich.certified
    assert rich.p_certified > plain.p_certified + 0.02
    g = rich.generator
    # The same error is inside the funnel by a different margin at two reference states.
    e = [0.05]
    assert g.value(e, [0.0]) != pytest.approx(g.value(e, [0.5]), rel=1e-3)
    assert g.verify(trials=200).passed
    with pytest.raises(funnelgen.FunnelError, match="degree_v_ref"):
        funnelgen.synthesize(system, degree_v_ref=3)
    # v_ref_states names what P depends on; a name that is no reference state is refused.
    with pytest.raises(funnelgen.FunnelError, match="v_ref_states.*`u_r` is not a reference state"):
        funnelgen.synthesize(system, degree_v_ref=2, v_ref_states=["u_r"])
    named = funnelgen.synthesize(system, degree_v_ref=2, v_ref_states=["x_r"])
    assert named.certified and named.p_certified == rich.p_certified


def test_a_quartic_v_certifies_more_and_projects_to_an_outer_ellipse_from_python(drift):
    # ẋ = x²/2 + u: V̂ with e³ and e⁴ terms fits the funnel to error dynamics that are not odd.
    system, plain = drift
    quartic = funnelgen.synthesize(system, degree_v=4)
    assert plain.certified and quartic.certified
    assert quartic.p_certified > plain.p_certified + 0.03
    g = quartic.generator
    assert plain.generator.projection_is_exact and not g.projection_is_exact
    # The projection holds every error of the funnel, and not much more.
    centre, shape = g.project([0.0], [0])
    half = float(np.sqrt(shape[0, 0]))
    es = np.linspace(-0.2, 0.2, 4001)
    inside = es[g.contains_error(es[:, None], np.zeros((es.size, 1)))]
    assert inside.size > 0
    assert np.all(np.abs(inside - centre[0]) <= half)
    assert np.max(np.abs(inside)) > 0.99 * half
    assert g.verify(trials=200).passed
    with pytest.raises(funnelgen.FunnelError, match="degree_v"):
        funnelgen.synthesize(system, degree_v=3)
