"""The `drake-handover` command line.

    drake-handover run SCENARIO [--out DIR] [--seed N] [--meshcat]
        [--meshcat_port P] [--exit_when_done] [--html FILE]
        [--scenario_name NAME] [--scenario_text YAML]
    drake-handover montecarlo SCENARIO --seeds N [--rules NAME,...|all]
        [--workers K] [--force_workers] [--out DIR]
        [--scheduler local|tcp://HOST:PORT] [--sweep FILE [--resume]]

SCENARIO is a YAML file or the name of a packaged scenario (`handover`,
`hold`, ...: `drake_handover.resources.scenario_names()`).

The CLI holds no physics: it loads the scenario, prepares the output folder
and Meshcat, and dispatches on `scenario.kind` to the diagram module that
runs it.  With --meshcat the page keeps serving the final state and the
run's recording after the simulation (metrics.json is already written)
until Ctrl-C or the page's Close button; --exit_when_done exits instead.
Any bad input (scenario, output folder, port) exits with status 2
and one line on stderr.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import socket
import sys
from pathlib import Path

from drake_handover import resources
from drake_handover.studies.executors import SchedulerError
from drake_handover.jobs import JOBS
from drake_handover.results import RunOptions, print_summary, write_metrics
from drake_handover.runner import one_line, serve_until_closed
from drake_handover.scenario import ScenarioError, load_scenario

# kind -> "module:function"; each function is run(scenario, options) -> dict.
RUNNERS = {kind: f"{module}:run" for kind, module in JOBS.items()}

# kind -> "module:function"; each is montecarlo(scenario, seeds, workers,
# out_dir, scheduler=None) -> dict.
MONTECARLO = {
    "paper_1d": "drake_handover.studies.montecarlo:montecarlo_1d",
    "handover": "drake_handover.studies.montecarlo_handover:montecarlo_handover",
    "takeback": "drake_handover.studies.montecarlo_takeback:montecarlo_takeback",
}


class UsageError(Exception):
    """Bad command-line input: reported in one line, exit status 2."""


def _resolve(spec: str):
    module, func = spec.split(":")
    return getattr(importlib.import_module(module), func)


def _prepare_out(out: str | None, scenario_path: str | None,
                 name: str | None, sub: str | None = None) -> Path:
    """--out, or results/<scenario>/ (then `sub` inside it: a Monte
    Carlo's montecarlo/), made and checked writable."""
    if out is None:
        stem = name or (Path(scenario_path).stem if scenario_path else "scenario")
        out = os.path.join("results", stem, *([sub] if sub else []))
    path = Path(out)
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write_test"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise UsageError(f"--out {str(path)!r} is not a writable folder "
                         f"({e.strerror or e})") from None
    return path


def _port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind(("localhost", port))
        except OSError:
            return False
    return True


def _start_meshcat(port: int | None):
    from pydrake.geometry import Meshcat, MeshcatParams
    params = MeshcatParams()
    params.host = "localhost"
    if port is not None:
        if not 1 <= port <= 65535:
            raise UsageError(f"--meshcat_port {port} is out of range; "
                             "allowed: [1, 65535]")
        if not _port_free(port):
            raise UsageError(f"--meshcat_port {port} is already in use; "
                             "pick a free port or omit it")
        params.port = port
    try:
        meshcat = Meshcat(params)
    except RuntimeError as e:
        raise UsageError(f"Meshcat could not start: {' '.join(str(e).split())}"
                         ) from None
    print(f"Meshcat is listening at {meshcat.web_url()}", flush=True)
    return meshcat


def _load(args):
    return load_scenario(resources.scenario_path(args.scenario), scenario_name=args.scenario_name,
                         scenario_text=args.scenario_text,
                         seed=getattr(args, "seed", None))


def _check_html(html: str | None) -> Path | None:
    """The --html path, checked before simulating: a file that can be
    written in an existing folder."""
    if html is None:
        return None
    path = Path(html)
    if path.is_dir():
        raise UsageError(f"--html {html!r} is a directory; allowed: a file "
                         "path such as replay.html")
    if not path.parent.exists():
        raise UsageError(f"--html {html!r}: folder {str(path.parent)!r} "
                         "does not exist; allowed: a file in an existing "
                         "folder")
    existed = path.exists()
    try:
        with open(path, "a"):
            pass
    except OSError as e:
        raise UsageError(f"--html {html!r} is not writable "
                         f"({e.strerror or e}); allowed: a writable file"
                         ) from None
    if not existed:
        path.unlink()
    return path


#: The most --seeds of one Monte Carlo: each seed's metrics are kept in
#: memory and in montecarlo.json.
MAX_SEEDS = 1_000_000


def _worker_count(requested: int, jobs: int, force: bool) -> int:
    """--workers capped at the number of jobs and, unless forced, at the
    number of CPUs."""
    if requested < 1:
        raise UsageError(f"--workers {requested} is out of range; "
                         "allowed: >= 1")
    cpus = os.cpu_count() or 1
    workers = min(requested, jobs) if force else min(requested, jobs, cpus)
    if workers < requested:
        print(f"drake-handover: --workers {requested} capped at {workers} "
              f"({jobs} jobs, {cpus} CPUs"
              + ("" if force else "; --force_workers exceeds the CPUs")
              + ")", file=sys.stderr)
    return workers


def _cmd_run(args) -> int:
    scenario = _load(args)
    out = _prepare_out(args.out, args.scenario, args.scenario_name)
    html = _check_html(args.html)
    meshcat = _start_meshcat(args.meshcat_port) if args.meshcat else None
    options = RunOptions(out_dir=out, meshcat=meshcat, html=html,
                         progress=not args.quiet)
    runner = _resolve(RUNNERS[scenario.kind])
    try:
        metrics = runner(scenario, options)
    except KeyboardInterrupt:
        metrics = {"status": "interrupted", "signal": "SIGINT"}
    except (ScenarioError, UsageError):
        raise
    except Exception as e:  # noqa: BLE001 - reported in metrics.json
        metrics = {"status": one_line(e)}
    # metrics.json also when the run stopped part-way (its "status").
    write_metrics(out, metrics)
    print_summary(scenario, out, metrics)
    status = metrics.get("status", "completed")
    if status.startswith("failed"):
        print(f"drake-handover: run {status}", file=sys.stderr)
    elif status == "interrupted":
        print("drake-handover: interrupted", file=sys.stderr)
    if (meshcat is not None and not args.exit_when_done
            and status != "interrupted"):
        serve_until_closed(meshcat)
    return _exit_code(metrics)


def _exit_code(metrics: dict) -> int:
    """0 for a completed or stopped run, 1 for a failed one, 128 + the
    signal for an interrupted one (130 SIGINT, 143 SIGTERM)."""
    status = metrics.get("status", "completed")
    if status == "interrupted":
        return 143 if metrics.get("signal") == "SIGTERM" else 130
    return 1 if status.startswith("failed") else 0


def _cmd_montecarlo(args) -> int:
    scenario = _load(args)
    if scenario.kind not in MONTECARLO:
        raise UsageError(f"montecarlo is not available for kind "
                         f"{scenario.kind!r}; allowed: "
                         + ", ".join(sorted(MONTECARLO)))
    if not 1 <= args.seeds <= MAX_SEEDS:
        raise UsageError(f"--seeds {args.seeds} is out of range; allowed: "
                         f"[1, {MAX_SEEDS}] (the results are kept in memory)")
    if args.resume and args.sweep is None:
        raise UsageError("--resume needs --sweep FILE (a sweep's journal "
                         "is what it resumes)")
    if args.sweep is not None:
        if args.rules is not None:
            raise UsageError("--rules does not apply with --sweep: a sweep "
                             "names its rules in its file (rules:)")
        return _cmd_sweep(args, scenario)
    from drake_handover.studies.montecarlo import select_rules
    rules = select_rules(scenario, args.rules)
    # A job is one (seed, rule) simulation.
    jobs = args.seeds * len(rules)
    workers = _worker_count(args.workers, jobs, args.force_workers)
    out = _prepare_out(args.out, args.scenario, args.scenario_name,
                       "montecarlo")
    try:
        _resolve(MONTECARLO[scenario.kind])(
            scenario, args.seeds, workers, out, scheduler=args.scheduler)
    except SchedulerError as e:
        raise UsageError(str(e)) from None
    return 0


def _cmd_sweep(args, scenario) -> int:
    from drake_handover.studies import sweep
    if scenario.kind != "handover":
        raise UsageError(f"--sweep is available for kind 'handover', not "
                         f"{scenario.kind!r}")
    plan = sweep.plan_sweep(scenario, sweep.load_sweep(args.sweep),
                            args.seeds)
    # A job is one (cell, rule, seed) hand-over; equal cells share theirs.
    workers = _worker_count(args.workers, len(plan.tasks),
                            args.force_workers)
    out = _prepare_out(args.out, args.scenario, args.scenario_name,
                       os.path.join("montecarlo", Path(args.sweep).stem))
    try:
        sweep.run_sweep(plan, workers, out, scheduler=args.scheduler,
                        resume=args.resume)
    except SchedulerError as e:
        raise UsageError(str(e)) from None
    return 0


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        # argparse's own errors also follow the one-line, status-2 rule.
        self.exit(2, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="drake-handover", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def common(sp):
        sp.add_argument("scenario", help="scenario YAML file, or the name "
                        "of a packaged one (e.g. handover)")
        sp.add_argument("--scenario_name", default=None,
                        help="pick a named scenario from a file of several")
        sp.add_argument("--scenario_text", default=None,
                        help="YAML applied on top of the file")
        sp.add_argument("--out", default=None,
                        help="output folder (default results/<scenario>/)")

    r = sub.add_parser("run", help="run one scenario")
    common(r)
    r.add_argument("--seed", type=int, default=None,
                   help="override the scenario's seed")
    r.add_argument("--meshcat", action="store_true",
                   help="live Meshcat view on localhost at real-time rate")
    r.add_argument("--meshcat_port", type=int, default=None,
                   help="Meshcat port (default: Drake's first free one)")
    r.add_argument("--exit_when_done", action="store_true",
                   help="with --meshcat: exit when the simulation ends "
                   "(default: keep serving the final state and the "
                   "recording until Ctrl-C or the page's Close)")
    r.add_argument("--html", default=None,
                   help="write a self-contained Meshcat replay here")
    r.add_argument("--quiet", action="store_true", help="no progress line")
    r.set_defaults(func=_cmd_run)

    m = sub.add_parser("montecarlo", help="many seeds of the scenario's "
                       "rule (--rules: others too); writes montecarlo.json, "
                       "table.md and montecarlo.png into "
                       "results/<scenario>/montecarlo/")
    common(m)
    m.add_argument("--seeds", type=int, required=True, help="number of seeds")
    m.add_argument("--rules", default=None,
                   help="the rules to run: NAME[,NAME...] from the "
                   "scenario's rule and montecarlo_rules, or 'all' "
                   "(default: the scenario's own rule)")
    m.add_argument("--workers", type=int, default=1,
                   help="worker processes (default 1; at most the number of "
                   "jobs and of CPUs); with --scheduler local, the "
                   "LocalCluster's workers")
    m.add_argument("--force_workers", action="store_true",
                   help="allow more --workers than CPUs")
    m.add_argument("--scheduler", default=None,
                   help="run the tasks on Dask: 'local' (a LocalCluster) or "
                   "a scheduler address, e.g. tcp://HOST:8786")
    m.add_argument("--sweep", default=None,
                   help="a fault sweep file (e.g. sweeps/faults.yaml): "
                   "every cell of its axes and grids, its rules, the same "
                   "seeds; writes montecarlo.json, table.md, heatmap.png "
                   "(success and median delay) into "
                   "results/<scenario>/montecarlo/<sweep>/")
    m.add_argument("--resume", action="store_true",
                   help="with --sweep: keep the tasks already in --out's "
                   "journal (montecarlo.runs.jsonl) and run the rest")
    m.set_defaults(func=_cmd_montecarlo)
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    # Drake's INFO chatter (context allocation, Meshcat's own URL line: we
    # print the URL ourselves) stays out of the progress line and summary.
    logging.getLogger("drake").setLevel(logging.WARNING)
    try:
        return args.func(args)
    except (ScenarioError, UsageError) as e:
        print(f"drake-handover: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("drake-handover: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
