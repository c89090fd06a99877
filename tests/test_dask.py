"""Monte Carlo on Dask (issue 12, item 3) against real processes: a
`dask scheduler` and two `dask worker`s on 127.0.0.1 (random free ports,
bounded start-up and tear-down), the 1-D Monte Carlo and a one-second
hand-over run on them and compared seed for seed with the local results;
a worker killed mid-run has its task rerun elsewhere and nothing is lost."""

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip(
    "distributed", reason="Dask is not installed (pip install '.[dask]')")

from drake_handover.cli import main  # noqa: E402
from drake_handover.studies import executors
from drake_handover.studies.executors import SchedulerError, run_tasks  # noqa: E402
from drake_handover.studies.montecarlo import montecarlo_1d  # noqa: E402
from drake_handover.studies.montecarlo_handover import (  # noqa: E402
    _handover_job)
from drake_handover.scenario import load_scenario, scenario_to_yaml  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
START_TIMEOUT_S = 90
#: Per-run fields that measure the machine, not the simulation.
CLOCK_KEYS = {"wall_time_s", "real_time_factor"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(REPO)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep)
                       if p])
    env["MPLBACKEND"] = "Agg"
    return env


def _start(args, log: Path) -> subprocess.Popen:
    # Own session: the teardown ends the process and any it started.
    return subprocess.Popen([sys.executable, "-m", "dask", *args],
                            stdout=log.open("w"), stderr=subprocess.STDOUT,
                            env=_env(), cwd=log.parent,
                            start_new_session=True)


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is not None:
        return
    os.killpg(proc.pid, signal.SIGTERM)
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=15)


def _worker(address, name, log_dir, nanny=True):
    return _start(["worker", address, "--name", name, "--nthreads", "1",
                   "--host", "127.0.0.1", "--no-dashboard",
                   *([] if nanny else ["--no-nanny"])],
                  log_dir / f"{name}.log")


def _wait_for_workers(address, names, timeout=START_TIMEOUT_S):
    with distributed.Client(address, timeout=f"{timeout}s") as client:
        deadline = time.monotonic() + timeout
        while True:
            workers = client.scheduler_info()["workers"].values()
            if set(names) <= {w["name"] for w in workers}:
                return
            if time.monotonic() > deadline:
                raise TimeoutError(f"Dask workers {names} did not start")
            time.sleep(0.2)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """tcp://127.0.0.1:PORT of a scheduler with workers w0, w1."""
    logs = tmp_path_factory.mktemp("dask")
    address = f"tcp://127.0.0.1:{_free_port()}"
    procs = [_start(["scheduler", "--host", "127.0.0.1",
                     "--port", address.rsplit(":", 1)[1], "--no-dashboard"],
                    logs / "scheduler.log")]
    try:
        procs += [_worker(address, f"w{i}", logs) for i in range(2)]
        _wait_for_workers(address, ["w0", "w1"])
        yield address
    finally:
        for proc in reversed(procs):
            _stop(proc)


def _journal(out: Path) -> list[dict]:
    return [json.loads(line) for line in
            (out / "montecarlo.runs.jsonl").read_text().splitlines()]


def _per_seed_1d(out: Path) -> dict:
    """(rule, seed) -> that seed's numbers, from the results journal."""
    table = {}
    for rec in _journal(out):
        for j, seed in enumerate(rec["seeds"]):
            table[rec["rule"], seed] = tuple(
                rec[k][j] for k in ("switch_count", "false_contacts",
                                    "first_contact_time_s",
                                    "true_contact_time_s"))
    return table


def test_1d_montecarlo_on_the_cluster_equals_local(cluster, tmp_path):
    scenario = load_scenario(REPO / "scenarios" / "paper_1d.yaml")
    local, remote = tmp_path / "local", tmp_path / "dask"
    local.mkdir(), remote.mkdir()
    a = montecarlo_1d(scenario, 200, 1, local, progress=False,
                      chunk_seeds=25)
    b = montecarlo_1d(scenario, 200, 1, remote, progress=False,
                      chunk_seeds=25, scheduler=cluster)
    assert b["rules"] == a["rules"]
    per_seed = _per_seed_1d(remote)
    assert per_seed == _per_seed_1d(local)
    n_rules = len(a["rules"])
    assert len(per_seed) == 200 * n_rules
    # Every chunk was journalled as it arrived: 8 chunks per rule.
    assert len(_journal(remote)) == 8 * n_rules


def _runs(out: Path) -> dict:
    data = json.loads((out / "montecarlo.json").read_text())
    return {name: [{k: v for k, v in run.items() if k not in CLOCK_KEYS}
                   for run in runs] for name, runs in data["runs"].items()}


def test_one_second_handover_via_the_cli_on_the_cluster_equals_local(
        cluster, tmp_path, capsys):
    args = ["montecarlo", str(REPO / "scenarios" / "handover.yaml"),
            "--seeds", "1", "--scenario_text", "{duration_s: 1.0}"]
    assert main(args + ["--out", str(tmp_path / "local")]) == 0
    assert main(args + ["--out", str(tmp_path / "dask"),
                        "--scheduler", cluster]) == 0
    local, remote = _runs(tmp_path / "local"), _runs(tmp_path / "dask")
    assert remote == local
    assert all(len(runs) == 1 for runs in remote.values())
    journal = _journal(tmp_path / "dask")
    assert sorted(r["rule"] for r in journal) == sorted(remote)


def test_a_worker_killed_mid_run_has_its_task_rerun(cluster, tmp_path):
    scenario = load_scenario(REPO / "scenarios" / "handover.yaml",
                             scenario_text="{duration_s: 1.0}")
    text = scenario_to_yaml(scenario)
    tasks = [(text, 0, seed) for seed in range(3)]
    expected = {seed: _handover_job(task)[2]
                for seed, task in enumerate(tasks)}
    journal = tmp_path / "runs.jsonl"
    results, errors = {}, []

    def consume():
        try:
            for _, (_, seed, metrics) in run_tasks(
                    _handover_job, tasks, scheduler=cluster,
                    journal=journal, record=lambda i, r: {"seed": r[1]}):
                results[seed] = metrics
        except Exception as e:  # reported by the assertions below
            errors.append(e)

    victim = _worker(cluster, "victim", tmp_path, nanny=False)
    try:
        _wait_for_workers(cluster, ["victim"])
        with distributed.Client(cluster) as client:
            target = next(a for a, w in client.scheduler_info()[
                "workers"].items() if w["name"] == "victim")
            thread = threading.Thread(target=consume, daemon=True)
            thread.start()
            # Kill the victim while it runs a task (bounded wait).
            deadline = time.monotonic() + START_TIMEOUT_S
            while not client.processing().get(target):
                assert time.monotonic() < deadline and thread.is_alive(), \
                    "the victim worker never got a task"
                time.sleep(0.02)
            os.killpg(victim.pid, signal.SIGKILL)
            thread.join(timeout=3 * START_TIMEOUT_S)
            assert not thread.is_alive(), "the run did not finish"
    finally:
        _stop(victim)
    assert errors == []
    assert sorted(results) == [0, 1, 2]
    for seed, metrics in results.items():
        assert {k: v for k, v in metrics.items() if k not in CLOCK_KEYS} == \
            {k: v for k, v in expected[seed].items() if k not in CLOCK_KEYS}
    journalled = [json.loads(line)["seed"]
                  for line in journal.read_text().splitlines()]
    assert sorted(journalled) == [0, 1, 2]


def test_an_unreachable_scheduler_is_one_line(monkeypatch, tmp_path,
                                             capsys):
    monkeypatch.setattr(executors, "CONNECT_TIMEOUT", "1s")
    address = f"tcp://127.0.0.1:{_free_port()}"
    with pytest.raises(SchedulerError, match="no Dask scheduler reachable"):
        list(run_tasks(abs, [1], scheduler=address))
    capsys.readouterr()
    assert main(["montecarlo", str(REPO / "scenarios" / "paper_1d.yaml"),
                 "--seeds", "2", "--scheduler", address,
                 "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and address in err[0]
