"""Inference of a whole hand command: the ten shipped networks of the AHNN.

``AHNN.hand_activations`` (two stacked forwards, inputs assembled from the tendon lengths)
and the same ten networks run one forward each, against the least numpy must do for the same
nets, two bare ``dot`` calls per net on arrays of the same shapes, in the same run; then the
gain form's ten networks the same two ways.
Run: ``python bench/bench_ahnn.py``.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402
from _results import record, side_by_side  # noqa: E402

from tendon_hand.core.ahnn import AHNN  # noqa: E402
from tendon_hand.core.anatomy import DIGITS  # noqa: E402
from tendon_hand.core.postures import posture_angles  # noqa: E402
from tendon_hand.core.spec import default_spec  # noqa: E402
from tendon_hand.core.tendons import hand_models  # noqa: E402


def main():
    models = hand_models(default_spec())
    ahnn = AHNN.load(form="thesis")
    now = {d: models[d].lengths(posture_angles(models[d], "OPEN")) for d in DIGITS}
    goal = {d: models[d].lengths(posture_angles(models[d], "CLOSE")) for d in DIGITS}
    columns = {d: [[models[d].tendon_index(t) for t in names]
                   for names in (ahnn.nets[d].flex_tendons, ahnn.nets[d].abd_tendons)]
               for d in DIGITS}

    def separate():
        out = {}
        for d in DIGITS:
            nets = ahnn.nets[d]
            flex, abd = columns[d]
            out[d] = np.concatenate([
                nets.flex.forward(np.concatenate([goal[d][flex], now[d][flex]])),
                nets.abd.forward(np.concatenate([goal[d][abd], now[d][abd]]))])
        return out

    shapes = [(net.V, net.W) for d in DIGITS
              for net in (ahnn.nets[d].flex, ahnn.nets[d].abd)]
    inputs = [(np.ones(V.shape[1]), np.ones(W.shape[1])) for V, W in shapes]

    def bare_dots():
        return [(V.dot(x), W.dot(y)) for (V, W), (x, y) in zip(shapes, inputs, strict=True)]

    def whole_hand():
        return ahnn.hand_activations(now, goal)

    base, cand = side_by_side(bare_dots, whole_hand, number=2000)
    record("ahnn.hand_command", "AHNN.hand_activations of a whole hand command (FIST from "
           "OPEN, tendon lengths in, the ten shipped networks in two stacks) vs 20 bare "
           "ndarray.dot calls of the same shapes", base, cand)
    base, cand = side_by_side(bare_dots, separate, number=2000)
    record("ahnn.hand_command_separate", "the same activations with one forward per network "
           "(ten forwards) vs 20 bare ndarray.dot calls of the same shapes", base, cand)

    # The gain form (the default): two stacked forwards (GainStack, the thumb's input padded
    # beside the fingers'), and the ten forwards one by one (each digit's hidden input
    # shared by its two networks; the memo cleared per call so that every call computes).
    gain = AHNN.load(form="gain")
    gain_shapes = [(net.V[:, :-1], net.W.reshape(-1, net.W.shape[2])[:, :-1]) for d in DIGITS
                   for net in (gain.nets[d].flex, gain.nets[d].abd)]
    gain_inputs = [(np.ones(V.shape[1]), np.ones(W.shape[1])) for V, W in gain_shapes]

    def gain_bare_dots():
        return [(V.dot(x), W.dot(y)) for (V, W), (x, y) in zip(gain_shapes, gain_inputs,
                                                               strict=True)]

    def gain_hand():
        return gain.hand_activations(now, goal)

    def gain_separate():
        gain._memos.clear()
        return {d: gain._digit_activations(d, now[d], goal[d]) for d in DIGITS}

    base, cand = side_by_side(gain_bare_dots, gain_hand, number=2000)
    record("ahnn.hand_command_gain", "AHNN.hand_activations of the same command with the "
           "shipped gain-form networks (80 + 10 hidden; two GainStack forwards) vs 20 bare "
           "ndarray.dot calls of their shapes", base, cand)
    base, cand = side_by_side(gain_bare_dots, gain_separate, number=2000)
    record("ahnn.hand_command_gain_separate", "the same gain-form activations with one "
           "forward per network (ten forwards, memo cleared per call) vs 20 bare "
           "ndarray.dot calls of their shapes", base, cand)


if __name__ == "__main__":
    main()
