"""compare/intake.py: the live node's loss accounting and analyze's account of differing inputs."""

from leaf_lab.compare.intake import Intake, compare_with_bag


def test_sequence_gaps_and_middleware_losses_are_counted_per_topic():
    intake = Intake(["/model/state", "/tracking/leaves"])
    for seq in (1, 2, 3, 7, 8):  # 4, 5, 6 never arrived (an overflowed history, a lost link)
        intake.observe("/model/state", {"publication_sequence_number": seq})
    for _ in range(3):  # a middleware without sequence numbers: nothing is claimed lost
        intake.observe("/tracking/leaves", {"publication_sequence_number": 0})
    intake.middleware_lost("/tracking/leaves", 2)
    got = intake.as_dict()
    assert got["/model/state"] == dict(
        received=5, sequence_gaps=3, middleware_lost=0, unreadable=0
    )
    assert got["/tracking/leaves"]["middleware_lost"] == 2 and intake.lost() == 5


def test_analyze_names_every_input_that_differs():
    live = {
        "final": True,
        "inputs": {
            "/model/state": dict(received=990, sequence_gaps=10, middleware_lost=0),
            "/tracking/leaves": dict(received=500, sequence_gaps=0, middleware_lost=0),
            "/electrometer/events": dict(received=8, sequence_gaps=0, middleware_lost=0),
        },
    }
    bag = {"/model/state": 1000, "/tracking/leaves": 497, "/electrometer/events": 8}
    recorder = {"/tracking/leaves": {"sequence_gaps": 3, "middleware_lost": 0}}
    rows, notes = compare_with_bag(live, bag, recorder)
    assert rows["/model/state"] == dict(
        live_received=990, live_lost=10, live_unreadable=0, bag_messages=1000, recorder_lost=0
    )
    assert any("/model/state: the live node lost 10" in n for n in notes), notes
    assert any("/model/state: the bag holds 10 message(s) more" in n for n in notes), notes
    assert any("/tracking/leaves: the recorder lost 3" in n for n in notes), notes
    assert not any("/electrometer/events" in n for n in notes), notes  # equal: nothing said
    # equal inputs: nothing to say
    same = {t: dict(received=n, sequence_gaps=0, middleware_lost=0) for t, n in bag.items()}
    assert compare_with_bag({"final": True, "inputs": same}, bag, {}) == (
        {
            t: dict(
                live_received=n, live_lost=0, live_unreadable=0, bag_messages=n, recorder_lost=0
            )
            for t, n in bag.items()
        },
        [],
    )
    # counts from before the live node's stop, or none at all: said, not compared silently
    _, notes = compare_with_bag({"final": False, "inputs": same}, bag, {})
    assert len(notes) == 1 and "before the live node's stop" in notes[0]
    assert "unknown" in compare_with_bag(None, bag, {})[1][0]
