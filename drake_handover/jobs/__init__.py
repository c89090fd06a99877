"""The jobs: one module per scenario `kind:`, each a top-level diagram that
composes the chains (drake_handover/chains/) and systems and runs with
runner.py.  A job module never imports another job module; only
montecarlo.py and cli.py know the jobs.

Each job module has `run(scenario, options) -> metrics` (the CLI's entry:
writes its plots into options.out_dir) and `simulate(scenario, ...)`.
"""

from __future__ import annotations

import importlib

#: kind -> job module.
JOBS = {
    "paper_1d": "drake_handover.jobs.paper_1d",
    "world": "drake_handover.jobs.world",
    "reach": "drake_handover.jobs.reach",
    "hold": "drake_handover.jobs.hold",
    "handover": "drake_handover.jobs.handover",
    "takeback": "drake_handover.jobs.takeback",
}


def job(kind: str):
    """The job module of `kind` (imported on first use)."""
    return importlib.import_module(JOBS[kind])
