"""The cascade's exact stage solve gives the bisection's joint angles to the last bit."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tendon_hand.core import solver
from tendon_hand.core.anatomy import DIGITS
from tendon_hand.core.spec import default_spec
from tendon_hand.core.tendons import hand_models

MODELS = hand_models(default_spec())


def bisected(model, q, tendon, value, monkeypatch):
    with monkeypatch.context() as m:
        m.setattr(solver, "_stage_crossing", lambda *args: (None, 0.0))
        return solver.cascade(model, q, tendon, value)


@settings(max_examples=300, deadline=None)
@given(digit=st.sampled_from(DIGITS), shares=st.lists(st.floats(0.0, 1.0), min_size=5,
                                                     max_size=5),
       tendon_pick=st.integers(0, 4), value=st.one_of(st.floats(0.0, 1.0),
                                                      st.sampled_from([0.0, 1.0])))
def test_exact_solve_equals_the_bisection(digit, shares, tendon_pick, value):
    model = MODELS[digit]
    q = model.lo + np.array(shares[:len(model.dofs)]) * (model.hi - model.lo)
    tendon = model.tendons[tendon_pick % len(model.tendons)]
    with pytest.MonkeyPatch.context() as monkeypatch:
        expected = bisected(model, q, tendon, value, monkeypatch)
    assert np.array_equal(solver.cascade(model, q, tendon, value), expected)


def test_bisection_result_falls_back_without_a_crossing():
    # short() true below 0.3: the halvings end at the first grid point at or above it.
    def short(s):
        return s < 0.3

    exact = solver._bisection_result(short, 0.3)
    assert exact == solver._bisection_result(short, None)
    assert exact == solver._bisection_result(short, 0.9)  # a wrong hint: halvings run
    assert 0.3 <= exact < 0.3 + 2 * 2.0 ** -solver._BISECTIONS
