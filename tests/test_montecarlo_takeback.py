"""montecarlo_takeback: the per-rule row and the table (no simulation)."""

from drake_handover.studies.montecarlo_takeback import (format_takeback_table,
                                                summarize)


def _run(seed, **kw):
    r = dict(seed=seed, success=True, release_delay_s=0.03,
             false_releases=0, dropped=False, exit_delay_s=0.06,
             exit_before_open=False, tug_peak_force_n=30.0,
             tug_pull_down_s=0.1, hesitating=False, release_time_s=2.0,
             person_share_at_release=0.9, wall_time_s=1.0,
             estimator_rms_N=0.5, share_rms=0.03)
    r.update(kw)
    return r


def test_summary_counts_and_medians():
    runs = [_run(0), _run(1, hesitating=True, false_releases=1,
                          success=False, release_delay_s=-1.0),
            _run(2, release_time_s=None, release_delay_s=None,
                 success=False, exit_delay_s=None, tug_peak_force_n=None),
            _run(3, exit_before_open=True, exit_delay_s=-0.01,
                 dropped=True, success=False)]
    row = summarize("timer", runs)
    assert row["seeds"] == 4 and row["hesitating_seeds"] == 1
    assert row["success_rate"] == 0.25
    assert row["false_releases"] == 1 and row["false_releases_hesitating"] == 1
    assert row["no_release"] == 1 and row["dropped"] == 1
    assert row["exits_before_open"] == 1
    assert row["median_release_delay_s"] == 0.03
    assert row["max_tug_peak_force_n"] == 30.0
    table = format_takeback_table([row])
    assert table.splitlines()[0].count("|") == 13
    assert "| timer | 4 (1) | 0.25 | 1 | 1 (1) | 1 | 30 / " in table
