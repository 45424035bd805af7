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
GRID = 2.0 ** solver._BISECTIONS


def bisected(model, q, tendon, value):
    # solver._cascade, not solver.cascade: the latter remembers its results, and the two
    # calls of a test would compare the memo with itself.
    with pytest.MonkeyPatch.context() as m:
        m.setattr(solver, "_stage_crossing", lambda *args: (None, 0.0))
        return solver._cascade(model, q, tendon, value)


@settings(max_examples=300, deadline=None)
@given(digit=st.sampled_from(DIGITS), shares=st.lists(st.floats(0.0, 1.0), min_size=5,
                                                     max_size=5),
       tendon_pick=st.integers(0, 4), value=st.one_of(st.floats(0.0, 1.0),
                                                      st.sampled_from([0.0, 1.0])))
def test_exact_solve_equals_the_bisection(digit, shares, tendon_pick, value):
    model = MODELS[digit]
    q = model.lo + np.array(shares[:len(model.dofs)]) * (model.hi - model.lo)
    tendon = model.tendons[tendon_pick % len(model.tendons)]
    assert np.array_equal(solver._cascade(model, q, tendon, value),
                          bisected(model, q, tendon, value))


def counted(limit):
    """short(s) = s < limit, and the list its calls are appended to."""
    calls = []

    def short(s):
        calls.append(s)
        return s < limit

    return short, calls


def test_bisection_result_falls_back_without_a_crossing():
    # short() true below 0.3: the halvings end at the first grid point at or above it.
    short, _ = counted(0.3)
    exact = solver._bisection_result(short, 0.3)
    assert exact == solver._bisection_result(short, None)
    assert exact == solver._bisection_result(short, 0.9)  # a wrong hint: halvings run
    assert 0.3 <= exact < 0.3 + 2 * 2.0 ** -solver._BISECTIONS


def test_the_check_is_skipped_only_well_inside_a_grid_step():
    inside = (12345 + 0.5) / GRID  # half a grid step past grid point 12345
    short, calls = counted(inside)
    assert solver._bisection_result(short, inside, 1.0) == 12346 / GRID
    assert calls == []  # rounding (1e-14 / slope) cannot move it out of its step
    # Near a grid point, with a slope too small to vouch for it, or none: checked.
    for crossing, slope in (((12345 + 1e-3) / GRID, 1.0), (inside, 1e-3), (inside, 0.0),
                            (12345 / GRID, 1.0)):
        short, calls = counted(crossing)
        expected = solver._bisection_result(short, None)
        calls.clear()
        assert solver._bisection_result(short, crossing, slope) == expected
        assert calls, (crossing, slope)


def test_a_kink_next_to_the_crossing_takes_the_slope_away():
    # Index FDP from rest: the DIP stage ends at its limit; a value just past that stage's
    # end is crossed right after a kink, with no slope to vouch for the grid points there.
    model = MODELS["index"]
    q = [0.0, 0.0, 0.0, 0.0]
    i = model.tendon_index("FDP")
    step = [0.0, 0.0, float(model.hi[2]), 0.0]
    end = model.length(i, [0.0, 0.0, float(model.hi[2]), 0.0])
    value = 0.5 * (1.0 + end)  # halfway along the stage: a long straight piece
    s, slope = solver._stage_crossing(model, i, q, step, value, 1.0,
                                      (1.0 - value, end - value))
    assert s == pytest.approx(0.5) and slope > 0.0
    s, slope = solver._stage_crossing(model, i, q, step, end + 1e-15, 1.0,
                                      (1.0 - end - 1e-15, -1e-15))
    assert s == pytest.approx(1.0) and slope == 0.0  # two grid steps from the stage's end
