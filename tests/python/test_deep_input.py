"""Hostile dynamics from Python: nesting 100 000 deep and huge exponents or degrees are a
FunnelError naming the limit (never a crash of the interpreter), and flat chains of 100 000
terms work."""

import pytest

import funnelgen

DEEP = 100_000

DOMAIN = {"theta_r": (-0.5, 0.5), "omega_r": (-1, 1), "u_r": (-1, 1), "theta": (-0.2, 0.2), "omega": (-0.2, 0.2)}


def spec_with(omega):
    """A pendulum-like spec whose `omega` dynamics is the given expression."""
    return f"""
[system]
name = "hostile"
states = ["theta", "omega"]
inputs = ["u"]
disturbances = []
error = "difference"

[system.dynamics]
theta = "omega"
omega = "{omega}"

[system.bounds]
u = [-1, 1]

[reference]
states = ["theta_r", "omega_r"]
inputs = ["u_r"]

[reference.dynamics]
theta_r = "omega_r"
omega_r = "u_r"
"""


def nest(open_, inner, close, n):
    return open_ * n + inner + close * n


@pytest.mark.parametrize(
    "text",
    [
        nest("(", "theta", ")", DEEP),
        nest("sin(", "theta", ")", DEEP),
        nest("-(", "theta", ")", DEEP),
        "-" * DEEP + "theta",
        "(" * DEEP,
    ],
    ids=["parentheses", "sin", "negated-parentheses", "signs", "unclosed"],
)
def test_nesting_100_000_deep_is_a_funnel_error_naming_the_limit(text):
    with pytest.raises(funnelgen.FunnelError, match="MAX_EXPR_DEPTH = 200") as info:
        funnelgen.System.from_toml(spec_with(text))
    assert isinstance(info.value, ValueError)
    message = str(info.value)
    assert "`omega`" in message and len(message) < 1000, message[:300]


def test_the_interpreter_survives_and_valid_specs_still_work():
    for _ in range(3):
        with pytest.raises(funnelgen.FunnelError):
            funnelgen.System.from_toml(spec_with(nest("cos(", "theta", ")", DEEP)))
    s = funnelgen.System.from_toml(spec_with("sin(theta) + u"))
    assert s.f([0.3, 0.0], [0.5]) == pytest.approx([0.0, 0.29552020666133955 + 0.5])
    # Within the limit: 150 levels evaluate correctly.
    s = funnelgen.System.from_toml(spec_with(nest("(1 + ", "theta", ")", 150) + " + u"))
    assert s.f([0.5, 0.0], [1.0])[1] == pytest.approx(151.5)


def test_flat_chains_100_000_long_work():
    s = funnelgen.System.from_toml(spec_with(" + ".join(["theta"] * DEEP) + " + u"))
    assert s.f([0.5, 0.0], [1.0])[1] == pytest.approx(0.5 * DEEP + 1.0)
    # A long product parses, but its error dynamics passes the degree limit.
    s = funnelgen.System.from_toml(spec_with("*".join(["theta"] * DEEP) + " + u"))
    assert s.f([1.0, 0.0], [1.0])[1] == pytest.approx(2.0)
    with pytest.raises(funnelgen.FunnelError, match="MAX_DEGREE = 64"):
        s.error_dynamics(DOMAIN, taylor_degree=3)


@pytest.mark.parametrize("exponent", ["4294967296", "4294967295", "99999999999", "65"])
def test_huge_exponents_are_a_funnel_error_naming_the_limit(exponent):
    with pytest.raises(funnelgen.FunnelError, match="MAX_DEGREE = 64"):
        funnelgen.System.from_toml(spec_with(f"theta^{exponent} + u"))


@pytest.mark.parametrize("text", ["(theta^64)^64 + u", "theta^64*theta + u", "sin(theta)^64 + u"])
def test_degrees_beyond_the_limit_are_a_funnel_error(text):
    s = funnelgen.System.from_toml(spec_with(text))
    with pytest.raises(funnelgen.FunnelError, match="MAX_DEGREE = 64"):
        s.error_dynamics(DOMAIN, taylor_degree=3)


def test_a_huge_taylor_order_is_a_funnel_error():
    p = funnelgen.System.load("pendulum")
    with pytest.raises(funnelgen.FunnelError, match="MAX_DEGREE = 64"):
        p.error_dynamics(DOMAIN, taylor_degree=2**32 - 1)
    assert p.error_dynamics(DOMAIN, taylor_degree=3)["error_vars"] == ["e_theta", "e_omega"]


@pytest.mark.parametrize(
    "text, match",
    [
        ('{"vars":["x"],"terms":[[[4294967295],1.0]]}', "MAX_DEGREE = 64"),
        ('{"vars":["x","y"],"terms":[[[4294967295,4294967295],1.0]]}', "MAX_DEGREE = 64"),
        ('{"vars":["x"],"terms":[[[4294967296],1.0]]}', "u32"),
        ('{"vars":["x","y"],"terms":[[[1],1.0]]}', "1 entries but there are 2 variables"),
        ('{"vars":["x"],"terms":' + "[" * DEEP + "]" * DEEP + "}", None),
    ],
    ids=["u32-max", "sum-overflows-u32", "not-u32", "length-mismatch", "deep-json"],
)
def test_hostile_json_polynomials_are_funnel_errors(text, match):
    with pytest.raises(funnelgen.FunnelError, match=match):
        funnelgen.Polynomial.from_json(text)
    assert funnelgen.Polynomial.from_json('{"vars":["x"],"terms":[[[64],1.0]]}').degree() == 64


def test_repeated_squaring_is_a_funnel_error_not_a_panic():
    p = funnelgen.Polynomial.var("x") * funnelgen.Polynomial.var("x")
    with pytest.raises(funnelgen.FunnelError, match="64"):
        for _ in range(40):
            p = p * p
    # The degree reached before the refusal is within the limit.
    assert p.degree() <= 64
