"""failure_reason (outcome.py): the first failure, in the order of events."""

from drake_handover.scene.outcome import RunFacts, failure_kind, failure_reason


def test_a_success_has_no_reason():
    assert failure_reason(RunFacts(switched=True)) is None


def test_the_earliest_failure_explains_the_run():
    r = failure_reason(RunFacts(switched=False, out_of_reach=True,
                                person_released=False, dropped=True))
    assert "out of reach" in r
    r = failure_reason(RunFacts(switched=False, close_started=False,
                                closest_gap_m=0.031))
    assert "never closed" in r and "31 mm" in r
    r = failure_reason(RunFacts(switched=False, max_probability=0.42,
                                entry_threshold=0.99))
    assert "confidence stayed below delta_p" in r and "0.42" in r
    r = failure_reason(RunFacts(switched=True, person_released=False,
                                measured_load_n=14.7, weight_n=44.1))
    assert r.startswith("the person never let go") and "44 N" in r
    assert failure_reason(RunFacts(switched=True, dropped=True,
                                   drop_time_s=6.2)) == "dropped at 6.20 s"
    r = failure_reason(RunFacts(switched=True, place_error_m=0.21,
                                place_tolerance_m=0.02))
    assert "placed 210 mm" in r


def test_kinds_count_runs_without_their_numbers():
    assert failure_kind(None) == "success"
    assert failure_kind("dropped at 6.20 s") == failure_kind(
        "dropped at 2.51 s") == "dropped"
    assert failure_kind("touched the person's hand at 2.21 s") == \
        "touched the person's hand"
    assert failure_kind("never switched: confidence stayed below delta_p "
                        "(max P = 0.3, delta_p = 0.99)") == \
        "never switched: confidence stayed below delta_p"


def test_the_monte_carlo_counts_failed_runs_by_kind():
    from drake_handover.studies.montecarlo_handover import (failure_counts,
                                                            format_failures)
    runs = [{"success": True, "failure_reason": None},
            {"success": False, "failure_reason": "dropped at 6.20 s"},
            {"success": False, "failure_reason": "dropped at 2.51 s"},
            {"success": False, "failure_reason": "the person never let go "
             "(the arms carried 14 N of the box's 44 N)"}]
    counts = failure_counts(runs)
    assert counts == {"dropped": 2, "the person never let go": 1}
    assert format_failures(counts) == "2 dropped; 1 the person never let go"
    assert format_failures({}) == "-"


def test_a_takeback_says_why_it_failed():
    from drake_handover.scene.outcome import takeback_failure_reason as why
    assert why(True, 0, False, 0.05) is None
    assert why(True, 1, False, 0.05).startswith("let go while the person")
    assert why(False, 0, False, None).startswith("never let go")
    assert why(True, 0, False, -0.01) == "left contact before the pads opened"
    assert why(True, 0, False, 0.05, hand_contacts=1,
               hand_contact_time_s=1.5) == "touched the person's hand at 1.50 s"
