"""compare/intake.py: the live node's loss accounting and analyze's account of differing inputs."""

from leaf_lab.compare.intake import Intake, compare_with_bag


def test_sequence_gaps_and_middleware_losses_are_counted_per_topic():
    intake = Intake(["/model/state", "/tracking/leaves"])
    for seq in (1, 2, 3, 7, 8):  # 4, 5, 6 never arrived (an overflowed history, a lost link)
        intake.observe("/model/state", {"publication_sequence_number": seq}, 10 * seq)
    intake.observe("/model/state", {"publication_sequence_number": 9}, 5)  # a late stamp
    for _ in range(3):  # a middleware without sequence numbers: nothing is claimed lost
        intake.observe("/tracking/leaves", {"publication_sequence_number": 0})
    intake.middleware_lost("/tracking/leaves", 2)
    got = intake.as_dict()
    assert got["/model/state"] == dict(
        received=6,
        sequence_gaps=3,
        middleware_lost=0,
        unreadable=0,
        first_stamp_ns=5,
        newest_stamp_ns=80,
    )
    assert got["/tracking/leaves"]["middleware_lost"] == 2 and intake.lost() == 5


def _live(received, gaps=0, first=None, newest=None):
    return dict(
        received=received,
        sequence_gaps=gaps,
        middleware_lost=0,
        unreadable=0,
        first_stamp_ns=first,
        newest_stamp_ns=newest,
    )


def test_analyze_names_every_input_that_differs():
    import numpy as np

    ms = np.arange(1000, dtype=np.int64) * 2_000_000  # a 500 Hz topic
    live = {
        "final": True,
        "inputs": {
            # took 990 of [0, 1998 ms]: 10 lost by sequence
            "/model/state": _live(990, gaps=10, first=0, newest=int(ms[-1])),
            # matched late: the first 8 events reached only the recorder
            "/electrometer/events": _live(16, first=800, newest=2300),
            "/tracking/leaves": _live(500, first=0, newest=499),
            "/model/contacts": _live(0),  # subscribed, never got one
        },
    }
    bag = {
        "/model/state": ms,
        "/electrometer/events": np.arange(24) * 100,  # 8 stamped before 800
        "/tracking/leaves": np.delete(np.arange(500), [3, 4, 5]),  # the recorder lost 3
        "/model/contacts": np.array([5]),
    }
    recorder = {"/tracking/leaves": {"sequence_gaps": 3, "middleware_lost": 0}}
    rows, notes = compare_with_bag(live, bag, recorder)
    assert rows["/model/state"] == dict(
        live_received=990,
        live_lost=10,
        live_unreadable=0,
        bag_messages=1000,
        bag_before_live=0,
        bag_within_live=1000,
        bag_after_live=0,
        recorder_lost=0,
    )
    assert notes == [
        "/electrometer/events: the bag holds 8 message(s) stamped before the first the live "
        "node took (its subscription had not yet matched): the windows over that time and the "
        "whole run were computed live without them",
        "/model/contacts: the bag holds 1 message(s) stamped after the newest the live node took",
        "/model/state: the live node lost 10 message(s) (sequence gaps, middleware)",
        "/model/state: within the stamps the live node took, the bag holds 10 message(s) it "
        "did not take",
        "/tracking/leaves: the recorder lost 3 message(s)",
        "/tracking/leaves: within the stamps the live node took, the bag holds 3 message(s) "
        "fewer than it took",
    ], notes
    # messages both sides drop (the model's before its latest reset) are not a difference
    _, notes = compare_with_bag(live, bag, recorder, {"/electrometer/events": 500})
    assert "holds 3 message(s) stamped before the first" in notes[0], notes
    _, notes = compare_with_bag(live, bag, recorder, {"/electrometer/events": 900})
    assert not any("/electrometer/events" in n for n in notes), notes
    # equal inputs: nothing to say
    same = {"/tracking/leaves": _live(500, first=0, newest=499)}
    rows, notes = compare_with_bag(
        {"final": True, "inputs": same}, {"/tracking/leaves": np.arange(500)}, {}
    )
    assert notes == [] and rows["/tracking/leaves"]["bag_within_live"] == 500
    # counts from before the live node's stop: what came after is not compared, and said
    more = {"/tracking/leaves": np.arange(700)}
    _, notes = compare_with_bag({"final": False, "inputs": same}, more, {})
    assert len(notes) == 1 and "before the live node's stop" in notes[0]
    assert "unknown" in compare_with_bag(None, more, {})[1][0]
