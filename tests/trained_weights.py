"""Small AHNN weights for tests, trained once per test session (shared by test modules).

The shipped weights may not exist yet, and the tests check plumbing, not accuracy, so a few
seconds of Adam training into a temporary folder is enough: a fixed number of cycles, so
that every machine trains the same weights (up to its floats' last bits; a time limit gave
a slow machine other weights than a fast one). Set TENDON_HAND_TEST_WEIGHTS to a
folder of already trained weights to skip the training (e.g. while iterating on the tests).
"""

import os
from pathlib import Path

from tendon_hand.core.ahnn import AHNN
from tendon_hand.core.spec import default_spec
from tendon_hand.core.tendons import hand_models
from tendon_hand.core.training import train_all

TRAIN_CYCLES = 2000  # per network (about 0.5 s here); the networks only need to exist
_CACHE = {}


def trained_ahnn(tmp_path_factory):
    """AHNN with weights trained (once per session) into a pytest temporary folder."""
    if "ahnn" not in _CACHE:
        given = os.environ.get("TENDON_HAND_TEST_WEIGHTS")
        if given:
            directory = Path(given)
        else:
            root = tmp_path_factory.mktemp("ahnn")
            directory = root / "weights"
            train_all(hand_models(default_spec()), mode="adam", max_cycles=TRAIN_CYCLES,
                      weights_dir=directory, patterns_dir=root / "patterns",
                      log=lambda *args: None)
        _CACHE["ahnn"] = AHNN.load(directory)
    return _CACHE["ahnn"]
