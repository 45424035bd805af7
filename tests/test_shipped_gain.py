"""The shipped gain-form networks (docs/networks.md, "The gain form") against the thesis form."""

import pytest

from tendon_hand.core import generalisation as gen
from tendon_hand.core import signing
from tendon_hand.core.ahnn import AHNN, KINDS, THRESHOLD, weights_dir, weights_path
from tendon_hand.core.anatomy import DIGITS
from tendon_hand.core.commands import load_database
from tendon_hand.core.gainnet import GainNetwork
from tendon_hand.core.gaintraining import RESTARTS, ROUNDS
from tendon_hand.core.solver import Hand
from tendon_hand.core.spec import default_spec
from tendon_hand.core.weights import load_weights

HAND = Hand(default_spec())
DB, _ = load_database()
GAIN, THESIS = AHNN.load(), AHNN.load(form="thesis")
# Letter pairs reached of those that move the digit (docs/networks.md: 81.3, 94.1, 93.1,
# 95.8, 99.4 %), less a margin for another CPU's last bits.
FLOOR = {"thumb": 0.79, "index": 0.92, "middle": 0.91, "ring": 0.93, "pinky": 0.97}
# The hand's letter pairs under the gain form's noise floor against the thesis form's
# (docs/networks.md: 4743 against 4567, the pinky 865 against 743)
NOISE_GAIN = 1.02


@pytest.fixture(scope="module")
def transitions():
    poses = gen.resolved_poses(DB, HAND)
    return {form: gen.letter_transitions(ahnn, HAND, poses)
            for form, ahnn in (("gain", GAIN), ("thesis", THESIS))}


def test_the_default_networks_are_the_gain_form():
    assert GAIN.form == "gain" and THESIS.form == "thesis"
    for digit in DIGITS:
        for kind in KINDS:
            net, meta = load_weights(weights_path(digit, kind, weights_dir("gain")))
            assert isinstance(net, GainNetwork)
            assert meta["digit"] == digit and meta["kind"] == kind
            assert meta["training_mode"] == "gain-varpro-dagger"
            assert 0 <= meta["kept_round"] <= meta["rounds"] == ROUNDS[digit]
            reached = [run["heldout_pairs_reached"] for run in meta["runs"]]
            assert reached[meta["kept_round"]] == max(reached)  # the best round was kept
            # and the best of the restarts, each seed once
            restarts = meta["restarts"]
            assert [r["seed"] for r in restarts] == list(range(RESTARTS))
            assert meta["seed"][1] in range(RESTARTS)
            assert meta["heldout_pairs_reached"] == max(reached) == max(
                r["heldout_pairs_reached"] for r in restarts)


@pytest.mark.parametrize("digit", DIGITS)
def test_the_gain_form_reaches_more_letter_transitions(transitions, digit):
    gain, thesis = transitions["gain"][digit], transitions["thesis"][digit]
    assert gain["moved"] == thesis["moved"]
    assert gain["reached"] >= FLOOR[digit] * gain["moved"]
    assert gain["reached"] > 1.5 * thesis["reached"]
    assert gain["fingertip_mm_p50"] < thesis["fingertip_mm_p50"]


def test_signing_moves_fewer_digits_by_the_last_resort_with_the_gain_form():
    counts = {form: signing.plan_signing("HELLO WORLD", DB, HAND, ahnn=ahnn).phase_counts
              for form, ahnn in (("gain", GAIN), ("thesis", THESIS))}
    assert sum(counts["gain"].values()) == sum(counts["thesis"].values())
    assert counts["gain"]["lengths"] < 0.6 * counts["thesis"]["lengths"]


def test_the_gain_forms_own_noise_floor_reaches_more_letter_transitions(transitions):
    # Under the thesis form's floor (THRESHOLD: the FDP's pull for 0.45 degrees of DIP) the
    # last feedback pulls are dropped and transitions stall just outside REACHED_DEG.
    floored = AHNN.load()
    floored.noise = THRESHOLD
    poses = gen.resolved_poses(DB, HAND)
    stalled = gen.letter_transitions(floored, HAND, poses)
    gain = transitions["gain"]
    assert all(stalled[d]["moved"] == gain[d]["moved"] for d in DIGITS)
    assert sum(gain[d]["reached"] for d in DIGITS) >= \
        NOISE_GAIN * sum(stalled[d]["reached"] for d in DIGITS)
    assert gain["pinky"]["reached"] > 1.1 * stalled["pinky"]["reached"]
