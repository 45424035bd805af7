"""tendon_hand.core.signing and landmarks: fingerspelling as tendon-driven animation."""

import dataclasses
import json
import string

import numpy as np
import pytest
from trained_weights import trained_ahnn

from tendon_hand.core import handshapes as hs
from tendon_hand.core import signing
from tendon_hand.core.ahnn import AHNN, FORMS
from tendon_hand.core.anatomy import DIGITS, FINGERS
from tendon_hand.core.commands import WristPose
from tendon_hand.core.errors import InputError
from tendon_hand.core.fingerspell import spell
from tendon_hand.core.landmarks import (
    NAMES,
    hand_points,
    landmarks,
    timeline_landmarks,
    wrist_point,
)
from tendon_hand.core.rotations import smoothstep
from tendon_hand.core.solver import Hand
from tendon_hand.core.spec import default_spec

START = 1


@pytest.fixture(scope="session")
def ahnn(tmp_path_factory):
    return trained_ahnn(tmp_path_factory)


@pytest.fixture(scope="module")
def left():
    return Hand(default_spec(), "L")


@pytest.fixture(scope="module")
def hello(db, hand, ahnn):
    return signing.plan_signing("HELLO WORLD", db, hand, ahnn=ahnn, start_frame=START)


@pytest.fixture(scope="module")
def hello_left(db, left, ahnn):
    return signing.plan_signing("HELLO WORLD", db, left, ahnn=ahnn, start_frame=START)


def frames_of(timeline, a, b):
    return [timeline.index(f) for f in range(a, b + 1)]


def test_letters_follow_the_fingerspelling_schedule(hello, db):
    timings = spell("HELLO WORLD", db)
    assert [x["char"] for x in hello.letters] == list("HELLOWORLD")
    for letter, t in zip(hello.letters, timings, strict=True):
        assert letter["start"] == t.start_frame + START
        assert letter["hold_start"] == t.hold_start_frame + START
        assert letter["hold_end"] == t.hold_end_frame + START
        assert letter["end"] == t.end_frame + START
        assert letter["double"] == t.double
    assert hello.frames == list(range(START, timings[-1].end_frame + START + 1))
    assert hello.markers == [(x["hold_start"], x["char"]) for x in hello.letters]
    n = len(hello.frames)
    for d in DIGITS:
        assert hello.lengths[d].shape == (n, len(hello.lengths[d][0]))
        assert hello.q[d].shape[0] == n
    assert hello.wrist_rotation.shape == (n, 3, 3) and hello.wrist_offset.shape == (n, 3)
    assert hello.fps == 24.0 and hello.side == "R"


def test_accented_letters_are_shown_as_their_base_letter(db, hand, ahnn):
    timeline = signing.plan_signing("Né", db, hand, ahnn=ahnn)
    assert [x["char"] for x in timeline.letters] == ["N", "E"]


def test_holds_show_the_exact_resolved_pose(hello, db, hand):
    for letter in hello.letters:
        pose = hs.resolve(db.get(letter["char"]), hand)
        for i in frames_of(hello, letter["hold_start"], letter["hold_end"]):
            for d in DIGITS:
                np.testing.assert_allclose(hello.q[d][i], pose.q[d], atol=1e-7)
                np.testing.assert_allclose(hello.lengths[d][i], pose.lengths[d], atol=1e-12)
        if db.get(letter["char"]).path is None and not letter["double"]:
            i = hello.index(letter["hold_start"])
            np.testing.assert_allclose(hello.wrist_rotation[i], pose.wrist, atol=1e-12)


def test_every_frame_is_self_consistent(hello, hand):
    """The keyed tendon values pose the digit exactly as recorded, at every frame."""
    for d in DIGITS:
        model = hand.models[d]
        for lengths, q in zip(hello.lengths[d], hello.q[d], strict=True):
            np.testing.assert_array_equal(model.pose(lengths), q)
            np.testing.assert_allclose(model.lengths(q), lengths, atol=1e-12)
            assert np.all(q >= model.lo - 1e-9) and np.all(q <= model.hi + 1e-9)
    for r in hello.wrist_rotation:
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-9)


def test_the_animation_starts_and_ends_at_the_hands_pose(hello, hand):
    for d in DIGITS:
        np.testing.assert_allclose(hello.q[d][0], hand.q[d], atol=1e-9)
        np.testing.assert_allclose(hello.q[d][-1], hand.q[d], atol=1e-9)
    np.testing.assert_allclose(hello.wrist_offset[-1], 0.0, atol=1e-12)


def progress(q0, q1, q):
    """Share of the way from q0 to q1 each joint has come (NaN where it does not move)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(np.abs(q1 - q0) > 1e-6, (q - q0) / (q1 - q0), np.nan)


def test_transitions_are_tendon_driven_not_blended(db, hand, ahnn):
    """Open hand (B) to fist (A): the FDP's cascade bends the DIP before the PIP and the MCP.

    A joint-angle blend moves every joint the same share of its way at every frame; here
    some in-between frame has a finger's DIP far ahead of its MCP.
    """
    timeline = signing.plan_signing("BA", db, hand, ahnn=ahnn)
    t = timeline.transitions[1]
    assert (t["from"], t["to"]) == ("B", "A")
    a, b = timeline.index(t["start"]), timeline.index(t["end"])
    assert b - a >= 3
    lead = []
    for finger in FINGERS:
        q0, q1 = timeline.q[finger][a], timeline.q[finger][b]
        for i in range(a + 1, b):
            p = progress(q0, q1, timeline.q[finger][i])
            lead.append(p[2] - p[0])  # DIP minus MCP
    assert max(lead) > 0.25
    # The same measure on a joint-angle blend of the same two poses finds no lead at all.
    q0, q1 = timeline.q["index"][a], timeline.q["index"][b]
    for u in np.linspace(0.1, 0.9, 9):
        p = progress(q0, q1, q0 + u * (q1 - q0))
        assert p[2] - p[0] == pytest.approx(0.0, abs=1e-12)


def test_inbetweens_are_shares_of_the_network_activations(db, hand, ahnn):
    """An in-between is the share of the network step's activations that the frame's logged
    activations say, the share growing with the joints' path, not with time, plus the same
    eased share of the tendon-length change still needed after the step (the further steps'
    and the last resort's correction, run during the movement)."""
    timeline = signing.plan_signing("BA", db, hand, ahnn=ahnn)
    t = timeline.transitions[1]
    a, b = timeline.index(t["start"]), timeline.index(t["end"])
    n = b - a
    corrected = 0
    for digit, report in t["digits"].items():
        model = hand.models[digit]
        q0, goal = timeline.q[digit][a], timeline.q[digit][b]
        acts = ahnn.activations(model, q0, goal)
        full = np.array([acts.get(name, 0.0) for name in model.tendons])
        pulled = timeline.activations[digit][a + 1]
        k = int(np.argmax(full))
        share = pulled[k] / full[k]
        assert 0.0 < share < 1.0
        np.testing.assert_allclose(pulled, full * share, atol=1e-12)
        stepped = signing.network_inbetween(ahnn, model, q0, acts, share)
        end = signing.network_inbetween(ahnn, model, q0, acts, 1.0)
        correction = model.lengths(goal) - model.lengths(end)
        expected = model.pose(model.lengths(stepped) + smoothstep(1 / n) * correction)
        np.testing.assert_allclose(timeline.q[digit][a + 1], expected, atol=1e-7)
        corrected += not report["network"] and np.abs(correction).max() > 1e-3
        # The whole activation is one AHNN step; the last frame is the goal.
        np.testing.assert_allclose(end, ahnn.step(model, q0, goal), atol=1e-12)
        np.testing.assert_allclose(timeline.activations[digit][b], full, atol=1e-12)
    assert len(t["digits"]) >= 3 and corrected >= 1


def test_repeated_transitions_are_planned_once_and_alike(db, ahnn, monkeypatch):
    """A digit's transition is planned once per start, goal, frame count and weights: the
    repeats of ABABAB get the frames and log of their first time, which are what planning
    without the memo gives; other weights are planned anew."""
    planned = []
    real = signing._digit_plan

    def counting(net, model, *args):
        planned.append(model.digit)
        return real(net, model, *args)

    monkeypatch.setattr(signing, "_digit_plan", counting)
    hand = Hand(default_spec())  # its own models: nothing remembered yet
    timeline = signing.plan_signing("ABABAB", db, hand, ahnn=ahnn)
    # rest->A, A->B, B->A, B->rest: four distinct moves of each digit in seven transitions.
    assert len(timeline.transitions) == 7
    assert 0 < max(planned.count(d) for d in DIGITS) <= 4
    pairs = {}
    for t in timeline.transitions:
        a, b = timeline.index(t["start"]), timeline.index(t["end"])
        first, a0, b0 = pairs.setdefault((t["from"], t["to"]), (t, a, b))
        assert t["digits"] == first["digits"]
        for d in DIGITS:
            np.testing.assert_array_equal(timeline.q[d][a:b + 1], timeline.q[d][a0:b0 + 1])
            np.testing.assert_array_equal(timeline.activations[d][a:b + 1],
                                          timeline.activations[d][a0:b0 + 1])
    assert len(pairs) < len(timeline.transitions)

    planned.clear()
    monkeypatch.setattr(signing, "model_memo", lambda model, name: {})
    fresh = signing.plan_signing("ABABAB", db, Hand(default_spec()), ahnn=ahnn)
    assert planned.count("index") == 7
    for d in DIGITS:  # the same computations in one process: the same bits
        np.testing.assert_array_equal(fresh.q[d], timeline.q[d])
        np.testing.assert_array_equal(fresh.activations[d], timeline.activations[d])
    assert [t["digits"] for t in fresh.transitions] == [t["digits"] for t in timeline.transitions]
    monkeypatch.undo()

    # Other weights for the index: its moves are planned again, the other digits' are not.
    nets = dict(ahnn.nets)
    flex = nets["index"].flex.copy()
    flex.W = flex.W * 0.5
    nets["index"] = dataclasses.replace(nets["index"], flex=flex)
    planned.clear()
    monkeypatch.setattr(signing, "_digit_plan", counting)
    signing.plan_signing("ABABAB", db, hand, ahnn=AHNN(nets))
    assert planned == ["index"] * 4


@pytest.mark.parametrize("form", FORMS)
def test_no_frame_snaps_a_digit_across_its_transition(db, hand, form):
    """At 120 fps the network step's in-betweens (its activations times the share each
    frame logs) go evenly along its joint path, in shares of each joint's range: no frame
    moves more than a little over the eased progress's steepest step (1.5 / n of the path),
    whatever the cascade's stages or a slack tendon's swing do. (The frames add to them the
    eased correction, test_inbetweens_are_shares_of_the_network_activations.) The shipped
    networks of both forms (worst 1.03 gain, 1.26 thesis on 2026-12-25): the test session's
    briefly trained ones differ from run to run, and reached 1.34-1.42. A transition paced
    by its own path instead ("range" or "degrees": the step's pace broke the motion
    measures) goes as evenly along that path, measured in its unit."""
    ahnn = AHNN.load(form=form)
    worst, paces = {}, []
    for text in ("CA", "AS", "SA", "CS", "BE", "XO", "MT"):
        timeline = signing.plan_signing(text, db, hand, fps=120, ahnn=ahnn)
        for t in timeline.transitions[1:-1]:
            a, b = timeline.index(t["start"]), timeline.index(t["end"])
            for digit, report in t["digits"].items():
                model = hand.models[digit]
                q0, goal = timeline.q[digit][a], timeline.q[digit][b]
                span = np.where(model.hi > model.lo, model.hi - model.lo, 1.0)
                pace = report["pace"]
                paces.append(pace)
                if pace == "step":
                    acts = ahnn.activations(model, q0, goal)
                    full = np.array([acts.get(name, 0.0) for name in model.tendons])
                    k = int(np.argmax(full))
                    shares = timeline.activations[digit][a:b + 1, k] / full[k]
                    q = np.array([signing.network_inbetween(ahnn, model, q0, acts, share)
                                  for share in shares])
                else:
                    q = timeline.q[digit][a:b + 1]
                    span = span if pace == "range" else np.ones_like(span)
                steps = np.linalg.norm(np.diff(q / span, axis=0), axis=1)
                if steps.sum() > 0.05:
                    share = steps.max() / steps.sum() * (b - a) / 1.5
                    worst[pace] = max(worst.get(pace, 0.0), share)
    assert set(paces) <= {"step", "range", "degrees"} and "step" in paces
    assert 0.5 < worst["step"] < 1.3
    assert all(0.5 < w < 1.3 for w in worst.values()), worst


def test_network_reached_is_reported_per_transition(hello):
    moving = [t for t in hello.transitions if t["network_reached"] is not None]
    assert hello.network_reached == [t["network_reached"] for t in moving]
    assert all(isinstance(r, bool) for r in hello.network_reached)
    for t in moving:
        for report in t["digits"].values():
            assert report["network"] == (report["error_deg"] <= 0.5)
            if not report["network"]:  # more network steps, the last resort, or both
                assert report["drive_steps"] >= 1 or report["set_lengths"]
    share = hello.network_share
    assert share is None or 0.0 <= share <= 1.0
    # The double L needs no handshape change.
    ll = [t for t in hello.transitions if (t["from"], t["to"]) == ("L", "L")]
    assert ll and ll[0]["network_reached"] is None and ll[0]["digits"] == {}


def test_the_log_counts_how_each_digit_move_was_made(hello):
    from tendon_hand.core.timeline import timeline_how

    reports = [r for t in hello.transitions for r in t["digits"].values()]
    counts = hello.phase_counts
    assert sum(counts.values()) == len(reports) > 0
    assert counts["network"] == sum(r["network"] for r in reports)
    assert counts["lengths"] == sum(r["set_lengths"] for r in reports)
    assert counts["drive"] == sum(not r["network"] and not r["set_lengths"] for r in reports)
    line = timeline_how(hello)
    reached = hello.network_reached
    assert f"reached {sum(reached)} of {len(reached)} transitions" in line
    assert f"{counts['lengths']} by the last resort" in line


def test_double_letter_slides_toward_the_dominant_side(hello, hello_left, db):
    first, second = hello.letters[2], hello.letters[3]
    assert (first["char"], second["char"], second["double"]) == ("L", "L", True)
    d = db.timing.double_distance_mm
    for f in range(first["hold_start"], first["hold_end"] + 1):
        np.testing.assert_allclose(hello.wrist_offset[hello.index(f)], 0.0, atol=1e-12)
    for f in range(second["hold_start"], second["hold_end"] + 1):
        # The signer's right is world -X (the signer faces the viewer at -Y).
        np.testing.assert_allclose(hello.wrist_offset[hello.index(f)], [-d, 0.0, 0.0],
                                   atol=1e-9)
        np.testing.assert_allclose(hello_left.wrist_offset[hello_left.index(f)], [d, 0.0, 0.0],
                                   atol=1e-9)
    # ... and back by the next letter's hold.
    np.testing.assert_allclose(hello.wrist_offset[hello.index(hello.letters[4]["hold_start"])],
                               0.0, atol=1e-12)


def angle_between(a, b):
    return np.degrees(np.arccos(np.clip((np.trace(a.T @ b) - 1.0) / 2.0, -1.0, 1.0)))


def test_j_and_z_trace_their_paths_during_the_hold(db, hand, ahnn):
    timeline = signing.plan_signing("JZ", db, hand, ahnn=ahnn)
    j, z = timeline.letters
    a, b = timeline.index(j["hold_start"]), timeline.index(j["hold_end"])
    assert angle_between(timeline.wrist_rotation[a], timeline.wrist_rotation[b]) > 80.0
    assert np.linalg.norm(timeline.wrist_offset[b] - timeline.wrist_offset[a]) > 30.0
    # The J ends with the palm toward the non-dominant side (world +X for a right hand).
    palm = timeline.wrist_rotation[b] @ [0.0, 0.0, -1.0]
    assert palm[0] > 0.8
    a, b = timeline.index(z["hold_start"]), timeline.index(z["hold_end"])
    offsets = timeline.wrist_offset[a:b + 1]
    assert np.ptp(offsets[:, 0]) > 40.0 and np.ptp(offsets[:, 2]) > 40.0  # across and down
    # The digits hold still while the path plays.
    for d in DIGITS:
        assert np.ptp(timeline.q[d][a:b + 1], axis=0).max() < 1e-9


def test_left_hand_mirrors_the_landmarks(hello, hello_left, hand, left):
    right = timeline_landmarks(hello, hand)
    mirrored = timeline_landmarks(hello_left, left)
    assert mirrored["handedness"] == "Left" and right["handedness"] == "Right"
    r = np.array([f["landmarks"] for f in right["frames"]])
    m = np.array([f["landmarks"] for f in mirrored["frames"]])
    np.testing.assert_allclose(m, r * [-1.0, 1.0, 1.0], atol=2e-6)
    for d in DIGITS:
        np.testing.assert_array_equal(hello_left.lengths[d], hello.lengths[d])


def test_j_is_mirrored_for_a_left_hand(db, hand, left, ahnn):
    r = signing.plan_signing("J", db, hand, ahnn=ahnn)
    m = signing.plan_signing("J", db, left, ahnn=ahnn)
    mirror = np.diag([-1.0, 1.0, 1.0])
    np.testing.assert_allclose(m.wrist_offset, r.wrist_offset * [-1.0, 1.0, 1.0], atol=1e-9)
    for a, b in zip(r.wrist_rotation, m.wrist_rotation, strict=True):
        np.testing.assert_allclose(b, mirror @ a @ mirror, atol=1e-9)


class _Untouchable:
    def __getattr__(self, name):
        raise AssertionError(f"the AHNN was used ({name}) before the text was checked")


def test_unsupported_characters_fail_before_any_work(db, hand):
    with pytest.raises(InputError, match="cannot fingerspell"):
        signing.plan_signing("HI 👋", db, hand, ahnn=_Untouchable())


@pytest.mark.parametrize(("options", "field"), [({"rate": 100.0}, "rate:"),
                                                ({"hold": 2.0}, "hold:"),
                                                ({"rate": 8.0, "hold": 0.8}, "rate:"),
                                                ({"fps": 0}, "fps:"),
                                                ({"start_frame": 1.5}, "start_frame:")])
def test_option_errors_pass_through(db, hand, options, field):
    with pytest.raises(InputError, match=field):
        signing.plan_signing("AB", db, hand, ahnn=_Untouchable(), **options)


def test_landmarks_json(hello, hand):
    data = timeline_landmarks(hello, hand, origin=(0.1, 0.2, 1.3))
    text = json.dumps(data)
    assert json.loads(text)["fps"] == 24.0 and data["version"] == 2
    assert data["landmark_names"][0] == "WRIST" and len(NAMES) == 21
    assert len(data["frames"]) == len(hello.frames)
    assert [x["char"] for x in data["letters"]] == list("HELLOWORLD")
    for frame, entry in zip(hello.frames, data["frames"], strict=True):
        points = np.array(entry["landmarks"])
        assert entry["frame"] == frame and points.shape == (21, 3)
        i = hello.index(frame)
        # Wrist first: the wrist joint, at the origin plus the offset plus the wrist's place
        # in the turned hand frame; the hand spans about 0.2 m, in metres.
        wrist = hello.wrist_rotation[i] @ wrist_point(hand.skeleton)
        np.testing.assert_allclose(points[0], np.array([0.1, 0.2, 1.3])
                                   + (hello.wrist_offset[i] + wrist) / 1000.0, atol=1e-6)
        assert 0.05 < np.max(np.linalg.norm(points - points[0], axis=1)) < 0.25
        assert all(round(v, 6) == v for v in entry["landmarks"][5])
    with pytest.raises(InputError):
        timeline_landmarks(hello, Hand(default_spec(), "L"))


def test_landmarks_points_follow_the_bones(hand):
    q = {d: np.zeros(len(hand.models[d].dofs)) for d in DIGITS}
    points = hand_points(hand, q)
    sk = hand.skeleton
    np.testing.assert_allclose(points[1], sk.rest[sk.bone("thumb", "metacarpal"), :3, 3])
    np.testing.assert_allclose(points[5], sk.rest[sk.bone("index", "proximal"), :3, 3])
    # Upright: the middle fingertip is straight above the wrist (world +Z).
    world = landmarks(hand, q, hs.wrist_matrix(), np.zeros(3))
    tip = world[12] - world[0]
    assert tip[2] > 0.14 and abs(tip[0]) < 0.02


def test_plan_command_ends_in_the_exact_pose(db, hand, ahnn):
    timeline = signing.plan_command("FIST", db, hand, frames=6, ahnn=ahnn, start_frame=10)
    assert timeline.frames == list(range(10, 17))
    pose = hs.resolve(db.get("FIST"), hand)
    for d in DIGITS:
        np.testing.assert_allclose(timeline.q[d][-1], pose.q[d], atol=1e-7)
        np.testing.assert_allclose(timeline.q[d][0], hand.q[d], atol=1e-9)
    assert timeline.letters[0]["char"] == "FIST" and len(timeline.transitions) == 1
    z = signing.plan_command("Z", db, hand, frames=4, ahnn=ahnn,
                             start_wrist=hs.wrist_matrix(WristPose("SIDEWAYS")))
    assert len(z.frames) == 4 + 8 + 1  # transition, then the path over duration 2
    np.testing.assert_allclose(z.wrist_rotation[0], hs.wrist_matrix(WristPose("SIDEWAYS")),
                               atol=1e-12)
    with pytest.raises(InputError, match="frames"):
        signing.plan_command("FIST", db, hand, frames=0, ahnn=ahnn)


@pytest.mark.parametrize("style", ["bounce", "none"])
def test_other_double_letter_styles(db, hand, ahnn, style):
    database = dataclasses.replace(db, timing=dataclasses.replace(db.timing,
                                                                  double_letter=style))
    timeline = signing.plan_signing("ALL", database, hand, ahnn=ahnn)
    second = timeline.letters[2]
    assert second["double"]
    window = timeline.wrist_offset[timeline.index(second["start"]):
                                   timeline.index(second["end"]) + 1]
    if style == "none":
        np.testing.assert_allclose(window, 0.0, atol=1e-12)
    else:  # up and back down while the letter re-forms, nothing sideways
        assert window[:, 2].max() > 0.5 * db.timing.double_distance_mm
        np.testing.assert_allclose(window[:, :2], 0.0, atol=1e-12)
        hold = timeline.index(second["hold_start"])
        np.testing.assert_allclose(timeline.wrist_offset[hold], 0.0, atol=1e-12)


def de_bruijn(symbols):
    """A text in which every ordered pair of ``symbols`` (doubles too) follows once."""
    k, seq, a = len(symbols), [], [0] * (2 * len(symbols))

    def db(t, p):
        if t > 2:
            if 2 % p == 0:
                seq.extend(a[1:p + 1])
            return
        a[t] = a[t - p]
        db(t + 1, p)
        for j in range(a[t - p] + 1, k):
            a[t] = j
            db(t + 1, t)

    db(1, 1)
    return "".join(symbols[i] for i in seq) + symbols[seq[0]]


@pytest.fixture(scope="module")
def every_pair(db, hand):
    """Every letter and digit signed after every one (1296 transitions), shipped networks."""
    from tendon_hand.core.ahnn import AHNN

    symbols = string.ascii_uppercase + string.digits
    text = de_bruijn(symbols)
    assert len({text[i:i + 2] for i in range(len(text) - 1)}) == len(symbols) ** 2
    return text, signing.plan_signing(text, db, hand, ahnn=AHNN.load())


def test_every_letter_signs_after_every_letter(every_pair, db, hand):
    text, timeline = every_pair
    assert "".join(letter["char"] for letter in timeline.letters) == text
    poses = {c: hs.resolve(db.get(c), hand) for c in set(text)}
    for letter in timeline.letters:
        for f in range(letter["hold_start"], letter["hold_end"] + 1):
            for d in DIGITS:
                np.testing.assert_allclose(timeline.q[d][timeline.index(f)],
                                           poses[letter["char"]].q[d], atol=1e-9)
    for d in DIGITS:
        model, q, lengths = hand.models[d], timeline.q[d], timeline.lengths[d]
        assert np.isfinite(q).all() and np.isfinite(lengths).all()
        assert lengths.min() >= 0.0 and lengths.max() <= 1.0
        np.testing.assert_array_equal(np.array([model.clamp(x) for x in q]), q)  # in limits
        for i in range(0, len(q), 7):  # the in-betweens are tendon states: pose of lengths
            np.testing.assert_allclose(model.pose(lengths[i]), q[i], atol=1e-6)
    # A transition that needed no change of a digit's shape says so (AA, 00, ...).
    assert all(t["digits"] == {} for t in timeline.transitions if t["from"] == t["to"])


def test_planning_reports_progress_per_letter(db, hand, ahnn):
    shares = []
    timeline = signing.plan_signing("AB C", db, hand, ahnn=ahnn, progress=shares.append)
    # each distinct handshape resolved (A, B, C), each letter planned, then the way back
    assert len(shares) == 3 + len(timeline.letters) + 1
    assert shares == sorted(shares) and shares[-1] == 1.0 and shares[0] > 0.0


def test_an_exception_from_progress_cancels_the_planning(db, hand, ahnn):
    class Stop(Exception):
        pass

    seen = []

    def stop_at_half(share):
        seen.append(share)
        if share >= 0.5:
            raise Stop

    with pytest.raises(Stop):
        signing.plan_signing("HELLO", db, hand, ahnn=ahnn, progress=stop_at_half)
    assert seen[-1] >= 0.5 and seen[-1] < 1.0


def test_a_transition_planned_under_one_noise_floor_is_not_reused_under_another(db, hand):
    # A digit's transitions are remembered per networks; the floor below which an activation
    # pulls nothing (AHNN.noise) changes them too, so it is part of the key.
    from tendon_hand.core.ahnn import THRESHOLD

    ahnn = AHNN.load()
    first = signing.plan_signing("CAB", db, hand, ahnn=ahnn)
    ahnn.noise = THRESHOLD
    floored = signing.plan_signing("CAB", db, hand, ahnn=ahnn)
    ahnn.noise = None  # the form's own floor again
    again = signing.plan_signing("CAB", db, hand, ahnn=ahnn)

    def steps(timeline):
        return [t["digits"]["index"]["drive_steps"] for t in timeline.transitions[1:-1]]

    assert steps(floored) != steps(first)
    assert not np.allclose(floored.q["index"], first.q["index"])
    assert steps(again) == steps(first)
    np.testing.assert_array_equal(again.q["index"], first.q["index"])
