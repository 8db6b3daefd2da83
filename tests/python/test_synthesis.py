"""Synthesis from Python: `funnelgen.synthesize` on a system with a known answer."""

import pickle

import pytest

import funnelgen

SCALAR = """
[system]
name = "scalar"
states = ["x"]
inputs = ["u"]
disturbances = ["d"]
error = "difference"
[system.dynamics]
x = "u + d"
[system.bounds]
u = [-1, 1]
d = [-{delta}, {delta}]
[reference]
states = ["x_r"]
inputs = ["u_r"]
[reference.dynamics]
x_r = "u_r"
[synthesis]
tracking = {{ x = [-0.2, 0.2] }}
region_max = {{ x_r = [-5, 5], u_r = [-1, 1] }}
region_expand = {{ u_r = [-1, 1] }}
degree_k = 1
"""


def test_scalar_synthesis_matches_the_analytic_bound_and_verifies():
    # dx/dt = u + d, |u| <= 1, |d| <= 0.3: every |u_r| < 1 - 0.3 is trackable, none above.
    system = funnelgen.System.from_toml(SCALAR.format(delta=0.3))
    r = funnelgen.synthesize(system)
    g = r.generator
    assert isinstance(g, funnelgen.FunnelGenerator) and g.certified
    lo, hi = r.region["u_r"]
    assert lo == pytest.approx(-hi)
    assert 0.7 - 0.015 < hi < 0.7, hi
    assert r.p_failed is not None and r.p_failed - r.p_certified <= 0.005 + 1e-12
    assert r.gamma < 0 and len(r.sdps) > 0 and r.certified
    assert all(m > 0 for m in r.margins.values())
    # The spec leaves degree_input_multiplier out: chosen from degree_k = 1, with the reason.
    assert any(c.startswith("degree_input_multiplier = 0") and "degree 1" in c for c in r.chosen), r.chosen
    check = g.verify(trials=200)
    assert check.funnel_escapes == 0 and check.tracking_escapes == 0 and check.passed


def test_no_certificate_is_a_result_not_an_error():
    # |d| <= 1.2 > |u|: no funnel exists at any p.
    r = funnelgen.synthesize(funnelgen.System.from_toml(SCALAR.format(delta=1.2)))
    assert r.generator is None and r.p_certified is None and r.region == {}
    # It says how the easiest region scale failed; pickling keeps it.
    assert r.why_uncertified and "γ" in r.why_uncertified, r.why_uncertified
    assert pickle.loads(pickle.dumps(r)).why_uncertified == r.why_uncertified


def test_a_system_without_a_synthesis_table_is_refused():
    with pytest.raises(funnelgen.FunnelError, match="synthesis"):
        funnelgen.synthesize(funnelgen.System.load("double_integrator"))
