"""The `drake-handover` command line on the 1-D example: the commands a user
types, and bad input answered by exit status 2 and one line on stderr."""

import json
import subprocess
import sys

import pytest

from drake_handover import cli

from conftest import SCENARIOS

SCENARIO = str(SCENARIOS / "paper_1d.yaml")


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "drake_handover.cli", *args],
                          capture_output=True, text=True, cwd=cwd,
                          timeout=120)


@pytest.fixture
def unknown_key_file(tmp_path):
    path = tmp_path / "typo.yaml"
    path.write_text((SCENARIOS / "paper_1d.yaml").read_text().replace(
        "  sample_period_s: 0.001", "  sample_period: 0.001"))
    return str(path)


@pytest.mark.parametrize("args_of, expect", [
    (lambda f, tmp: ["run", f, "--out", tmp],
     "example_1d.sample_period is not a known field"),
    (lambda f, tmp: ["run", SCENARIO, "--out", tmp, "--scenario_text",
                     "{example_1d: {noise_std: -0.007}}"],
     "example_1d.noise_std = -0.007 is out of range; allowed: [0, inf]"),
    (lambda f, tmp: ["run", SCENARIO, "--out", tmp, "--scenario_text",
                     "{rule: {entry_threshold: 1.5}}"],
     "rule.entry_threshold = 1.5 is out of range; allowed: (0, 1)"),
    (lambda f, tmp: ["montecarlo", SCENARIO, "--seeds", "3", "--out", tmp,
                     "--scenario_text", "{confidence: {window: 1}}"],
     "confidence.window = 1 is out of range; allowed: [2, inf]"),
    (lambda f, tmp: ["run", f + ".missing", "--out", tmp],
     "does not exist"),
], ids=["unknown_key", "negative_sigma", "delta_p_1.5", "T_k_1",
        "missing_file"])
def test_bad_input_exits_2_with_one_line(args_of, expect, unknown_key_file,
                                         tmp_path):
    proc = _cli(*args_of(unknown_key_file, str(tmp_path / "out")))
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert expect in lines[0]
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "out" / "metrics.json").exists()


def test_run_command_writes_metrics_and_fig2(tmp_path):
    out = tmp_path / "run"
    proc = _cli("run", SCENARIO, "--out", str(out), "--quiet",
                "--scenario_text", "{duration_s: 0.7}")
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert len(metrics["cases"]) == 4
    assert (out / "fig2.png").stat().st_size > 20_000
    assert "name=noisy_eq9" in proc.stdout


def test_montecarlo_command_writes_table_and_json(tmp_path, capsys):
    out = tmp_path / "mc"
    # Seven of paper_1d.yaml's rules (its full table is slow for a test):
    # the baselines, eq. (9) with hysteresis, and the two trend models.
    rules = ("[{name: threshold, selector: threshold}, "
             "{name: debounce, selector: debounce}, "
             "{name: moving_average, selector: moving_average}, "
             "{name: paper_normal, model: paper_normal, "
             "exit_threshold: 0.99}, "
             "{name: posterior_hysteresis}, "
             "{name: trend_120_hysteresis, model: trend, trend_window: 120}, "
             "{name: trend_250_p9999, model: trend, trend_window: 250, "
             "entry_threshold: 0.9999}]")
    status = cli.main(["montecarlo", SCENARIO, "--seeds", "6", "--out",
                       str(out), "--rules", "all", "--scenario_text",
                       "{duration_s: 0.8, montecarlo_rules: " + rules + "}"])
    assert status == 0
    data = json.loads((out / "montecarlo.json").read_text())
    assert data["seeds"] == 6
    assert len(data["rules"]) == 7
    captured = capsys.readouterr()
    assert "| posterior_hysteresis | 6 |" in captured.out
    assert "montecarlo:" in captured.err    # the progress line
    assert "last: rule " in captured.err
    assert (out / "table.md").read_text().startswith("| rule |")
    assert (out / "montecarlo.png").stat().st_size > 10_000
