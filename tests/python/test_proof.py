"""Proof-carrying generators from Python: `FunnelGenerator.check` re-verifies a generator's
proof without a solver, an edited file is refused with the field named, and `Plan.check`
re-proves every generator a plan uses."""

import json

import pytest

import funnelgen as fg

from conftest import BICYCLE, ROOT


def test_a_shipped_generator_passes_its_check(gen):
    r = gen.check()
    assert r["passed"] is True
    assert r["programs"] >= 2 and r["conditions"] > 0 and r["min_margin"] > 0


def test_an_edited_generator_is_refused_naming_the_field():
    g = json.loads(BICYCLE.read_text())
    g["beta"] *= 0.5
    with pytest.raises(fg.FunnelError, match="`beta`"):
        fg.FunnelGenerator.from_json(json.dumps(g))


def test_a_generator_without_a_proof_is_not_certified_and_check_says_what_to_do():
    lqr = fg.FunnelGenerator.load(str(ROOT / "tests" / "fixtures" / "double_integrator_lqr.json"))
    assert not lqr.certified
    with pytest.raises(fg.FunnelError, match="funnel prove"):
        lqr.check()


def test_plan_check_re_proves_its_generators(plan1):
    report = plan1.check(trials=5)
    assert report.passed
    assert report.proofs_checked == 1
    assert 0 <= report.reference_drift < 1e-6
