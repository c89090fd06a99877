"""The public Python API (drake_handover/__init__.py, issue 21 item 2), the
examples/ scripts and the README's Python snippets, run as a user would."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

import drake_handover as dh
from drake_handover.scenario import ScenarioError

REPO = Path(__file__).resolve().parents[1]


def test_load_scenario_by_name_path_text_and_overrides():
    by_name = dh.load_scenario("handover")
    by_path = dh.load_scenario(REPO / "scenarios" / "handover.yaml")
    assert by_name.kind == by_path.kind == "handover"
    assert by_name.rule.name == by_path.rule.name
    sc = dh.load_scenario("handover", scenario_text="{duration_s: 2.0}",
                          overrides={"world": {"box_mass": 2.0}}, seed=7)
    assert (sc.duration_s, sc.world.box_mass, sc.seed) == (2.0, 2.0, 7)
    assert "takeback" in dh.scenario_names()
    with pytest.raises(ScenarioError, match="did you mean 'box_mass'"):
        dh.load_scenario("handover", overrides={"world": {"box_mas": 2.0}})
    with pytest.raises(ScenarioError, match="did you mean 'handover'"):
        dh.load_scenario("handovr")


def test_station_simulates_seeded_in_steps_and_names_its_parts():
    scenario = dh.load_scenario("handover", overrides={"duration_s": 0.3})
    station = dh.build(scenario)
    assert station.system("selector") is station.parts.selector
    assert station.port("mode").size() == 1
    with pytest.raises(KeyError, match="allowed: .*box_state"):
        station.port("no_such_port")
    simulator = dh.make_simulator(station)
    first = dh.simulate(station, simulator, duration_s=0.1)
    assert first["sim_time_s"] == pytest.approx(0.1)
    rest = dh.simulate(station, simulator)        # on to the scenario's end
    assert rest["sim_time_s"] == pytest.approx(0.3)
    t, p = station.log("probability", simulator)
    assert t[-1] == pytest.approx(0.3, abs=0.02) and p.shape[0] == 1
    # The same seed, the same numbers: the mocap's noise is seeded.
    again = dh.build(scenario)
    sim2 = dh.make_simulator(again)
    dh.simulate(again, sim2)
    _, q = again.log("grab_points", sim2)
    _, q1 = station.log("grab_points", simulator)
    assert (q == q1).all()
    other = dh.build(scenario)
    sim3 = dh.make_simulator(other, seed=scenario.seed + 1)
    dh.simulate(other, sim3)
    _, q3 = other.log("grab_points", sim3)
    assert not (q3 == q1).all()


@pytest.mark.parametrize("name", ["takeback", "hold"])
def test_the_other_stations_simulate_too(name):
    station = dh.build(dh.load_scenario(name, overrides={"duration_s": 0.4}))
    metrics = dh.simulate(station)
    assert metrics["sim_time_s"] == pytest.approx(0.4)
    assert "success" in metrics or "slip_m" in metrics


def test_build_names_the_kinds_it_makes():
    with pytest.raises(ScenarioError, match="allowed: kind handover"):
        dh.build(dh.load_scenario("world"))
    with pytest.raises(ScenarioError, match="selector for kind handover"):
        dh.build(dh.load_scenario("takeback"), selector=object())


def _python(*args, cwd):
    proc = subprocess.run([sys.executable, *args], capture_output=True,
                          text=True, cwd=cwd, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout


def test_example_run_and_plot(tmp_path):
    out = _python(str(REPO / "examples" / "run_and_plot.py"),
                  "--duration_s", "0.3", "--out", "p.png", cwd=tmp_path)
    assert "success: False" in out and "sim_time_s: 0.3" in out
    assert (tmp_path / "p.png").stat().st_size > 10_000


def test_example_own_selector_is_the_diagrams_selector(tmp_path):
    sys.path.insert(0, str(REPO / "examples"))
    try:
        from own_selector import PersistenceSelector
    finally:
        sys.path.pop(0)
    scenario = dh.load_scenario("handover", overrides={"duration_s": 0.2})
    mine = PersistenceSelector(14, 1.0 / scenario.mocap.rate_hz)
    station = dh.build(scenario, selector=mine)
    assert station.system("selector") is mine
    metrics = dh.simulate(station)
    assert metrics["transition_count"] == 0      # the person is still away
    out = _python(str(REPO / "examples" / "own_selector.py"),
                  "--duration_s", "0.2", cwd=tmp_path)
    assert out.startswith("own rule: success False")


def test_example_one_block():
    out = _python(str(REPO / "examples" / "one_block.py"), cwd=REPO)
    near, far = [float(x) for x in re.findall(r"P = ([0-9.]+)", out)]
    assert near > 0.9 and far < 0.01


def _readme_snippets():
    text = (REPO / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_the_readme_has_python_snippets():
    assert _readme_snippets()


@pytest.mark.parametrize("index", range(len(_readme_snippets())))
def test_readme_python_snippet_runs_verbatim(index, tmp_path):
    code = _readme_snippets()[index]
    (tmp_path / "snippet.py").write_text(code)
    out = _python("snippet.py", cwd=tmp_path)
    assert out.strip(), "a snippet prints what it shows"
