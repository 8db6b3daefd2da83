"""Systems, error dynamics and verification from Python."""

import json
import math

import pytest

import funnelgen


def test_builtins_and_exact_dynamics():
    assert set(funnelgen.System.builtins()) >= {"pendulum", "bicycle", "double_integrator"}
    p = funnelgen.System.load("pendulum")
    assert p.states == ["theta", "omega"] and p.inputs == ["u"]
    th, om, u = 0.3, -0.2, 0.5
    assert p.f([th, om], [u]) == pytest.approx([om - 0.2 * math.sin(th), math.sin(th) + u])
    assert p.error([0.3, 0.1], [0.1, 0.0]) == pytest.approx([0.2, 0.1])
    with pytest.raises(funnelgen.FunnelError, match="x has 1 entries"):
        p.f([0.0], [0.0])


def test_error_dynamics_of_the_pendulum():
    p = funnelgen.System.load("pendulum")
    dom = {"theta_r": (-0.5, 0.5), "omega_r": (-1, 1), "u_r": (-1, 1), "theta": (-0.2, 0.2), "omega": (-0.2, 0.2)}
    f = p.error_dynamics(dom, taylor_degree=3)
    assert f["error_vars"] == ["e_theta", "e_omega"]
    (w,) = f["remainders"]
    # |x^5/5!| on |theta_r + e_theta| <= 0.7.
    assert w["bounds"][1] == pytest.approx(0.7**5 / 120, rel=1e-2)
    e_omega = funnelgen.Polynomial.from_json(json.dumps(f["dynamics"][1]))
    point = {"e_theta": 0.1, "theta_r": 0.2, "u": 0.3, "u_r": 0.1, w["name"]: 0.0}
    # sin(0.3) to third order, plus u - u_r.
    assert e_omega(point) == pytest.approx(0.3 - 0.3**3 / 6 + 0.2)
    with pytest.raises(funnelgen.FunnelError, match="zeta"):
        p.error_dynamics({**dom, "zeta": (0, 1)})
    with pytest.raises(funnelgen.FunnelError, match="theta_r"):
        p.error_dynamics({**dom, "theta_r": (1.0, -1.0)})


def test_bad_spec_is_a_funnel_error():
    with pytest.raises(funnelgen.FunnelError, match="TOML|spec"):
        funnelgen.System.from_toml("[system\nname = 1")


def lqr_generator(v_terms, beta):
    r3 = math.sqrt(3.0)
    return {
        "format": "funnelgen.generator/1",
        "name": "di-lqr",
        "system": {"name": "double_integrator", "spec": ""},
        "error": "difference",
        "state_vars": ["x", "v"], "input_vars": ["u"],
        "ref_state_vars": ["x_r", "v_r"], "ref_input_vars": ["u_r"],
        "error_vars": ["e_x", "e_v"],
        "time_varying": False, "horizon": None,
        "V": {"vars": ["e_x", "e_v"], "terms": v_terms},
        "beta": beta,
        "K": [{"vars": ["u_r", "e_x", "e_v"], "terms": [[[1, 0, 0], 1.0], [[0, 1, 0], -1.0], [[0, 0, 1], -r3]]}],
        "region": {"bounds": [{"name": "v_r", "lower": [-1.0], "upper": [1.0]},
                              {"name": "u_r", "lower": [-0.5], "upper": [0.5]}], "horizon": None},
        "input_bounds": [[-1.0, 1.0]], "disturbance_bounds": [],
        "tracking_bounds": [[-0.4, 0.4], [-0.4, 0.4]],
    }


def test_verify_passes_a_true_funnel_and_catches_a_wrong_one():
    r3 = math.sqrt(3.0)
    good = funnelgen.FunnelGenerator.from_json(json.dumps(lqr_generator([[[2, 0], r3], [[1, 1], 2.0], [[0, 2], r3]], 0.14)))
    r = good.verify(trials=50, seed=2, duration=2.0)
    assert r["funnel_escapes"] == 0 and r["tracking_escapes"] == 0
    assert r["max_level"] == pytest.approx(1.0, abs=1e-3)
    bad = funnelgen.FunnelGenerator.from_json(json.dumps(lqr_generator([[[2, 0], 1.0], [[0, 2], 0.1]], 0.02)))
    assert bad.verify(trials=50, seed=2, duration=2.0)["funnel_escapes"] > 0
