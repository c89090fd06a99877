"""What a run writes and prints: metrics.json, the summary, the progress line.

Layer: bottom (beside scenario.py and plots.py).  No physics here.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np


@dataclass
class RunOptions:
    """How `run` was asked to run: set by the CLI, used by every runner."""
    # Output folder; it exists and is writable.
    out_dir: Path
    # A live pydrake.geometry.Meshcat, or None for headless.
    meshcat: Any = None
    # Where to write the self-contained Meshcat replay, or None.
    html: Optional[Path] = None
    # Print a progress line in simulated seconds.
    progress: bool = True


def to_jsonable(value):
    """numpy scalars/arrays and NaN/inf to plain JSON-able Python."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    return value


def write_json(path: Path, data: dict) -> Path:
    """Write data as indented JSON (NaN/inf become null)."""
    path = Path(path)
    path.write_text(json.dumps(to_jsonable(data), indent=2) + "\n")
    return path


def write_metrics(out_dir: Path, metrics: dict) -> Path:
    """Write out_dir/metrics.json."""
    return write_json(Path(out_dir) / "metrics.json", metrics)


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def print_summary(scenario, out_dir: Path, metrics: dict,
                  stream=None) -> None:
    """The last lines of a run: a one-screen summary of its metrics."""
    stream = sys.stdout if stream is None else stream
    print(f"--- {scenario.kind} (seed {scenario.seed}) -> {out_dir}",
          file=stream)
    # The outcome first, and why it failed when the job says (a key some
    # jobs add: failure_reason).
    first = [k for k in ("success", "failure_reason") if k in metrics]
    ordered = {k: metrics[k] for k in first}
    ordered.update(metrics)
    for key, value in ordered.items():
        if isinstance(value, (dict, list)):
            if key == "cases":
                for case in value:
                    short = {k: v for k, v in case.items()
                             if not isinstance(v, (dict, list))}
                    print("  " + ", ".join(f"{k}={_fmt(v)}"
                                           for k, v in short.items()),
                          file=stream)
            continue
        if key == "window_min":
            continue
        if key == "window" and "window_min" in metrics:
            value = f"{value} samples (min {metrics['window_min']})"
        print(f"  {key}: {_fmt(value)}", file=stream)
    stream.flush()


class ProgressLine:
    """A single updating line: simulated seconds of the total, and speed.
    `may_end_early`: the total is a time limit, and the job can be done
    before it (the line says so)."""

    def __init__(self, total_s: float, label: str = "sim", enabled=True,
                 stream=None, min_interval_s: float = 0.5,
                 may_end_early: bool = False):
        stream = sys.stderr if stream is None else stream
        self._total = total_s
        self._limit = may_end_early
        self._label = label
        self._enabled = enabled
        self._stream = stream
        self._start = time.perf_counter()
        self._last = -math.inf
        # Not a terminal (a log, CI): one plain line every few seconds.
        self._tty = bool(getattr(self._stream, "isatty", lambda: False)())
        self._min_interval = min_interval_s if self._tty else max(
            min_interval_s, 5.0)

    def update(self, t: float, extra: str = "") -> None:
        if not self._enabled:
            return
        now = time.perf_counter()
        if now - self._last < self._min_interval and t < self._total:
            return
        self._last = now
        wall = now - self._start
        rate = t / wall if wall > 0 else 0.0
        start, end = ("\r", "   ") if self._tty else ("", "\n")
        if self._limit:
            done = (f"{t:6.2f} s simulated (limit {self._total:.2f} s, may "
                    f"end earlier; {rate:.2f}x real time)")
        else:
            done = (f"{t:6.2f} / {self._total:.2f} s simulated ({rate:.2f}x "
                    "real time)")
        self._stream.write(f"{start}{self._label}: {done} {extra}{end}")
        self._stream.flush()

    def done(self) -> None:
        if self._enabled and self._tty:
            self._stream.write("\n")
            self._stream.flush()
