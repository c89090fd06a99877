"""The figures of the studies (many runs): success and delay per rule
(`plot_montecarlo`), the fault sweep's heat maps (`plot_success_heatmap`)
and the one-axis cells (`plot_axis_cells`).

Layer: bottom (matplotlib; beside plots.py, whose helpers it uses).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_handover.plots import _pyplot, _save


# ---------------------------------------------------------------------------
# The fault sweep: success rate over a grid of two axes.
# ---------------------------------------------------------------------------

def plot_success_heatmap(row_labels, col_labels, rates: dict, path, *,
                         row_name: str = "", col_name: str = "",
                         seeds: int | dict | None = None,
                         delays: dict | None = None) -> Path:
    """One column per rule: the success rate (0..1) of every cell of a
    grid, rows x columns (`rates`: rule -> [row][column], NaN where not
    run), each cell annotated with its value, and with `delays` (rule ->
    [row][column] median detection delay, s) a second row of panels with
    the median delay in ms; `seeds` per cell, one number or rule -> number
    (then in each panel's title)."""
    plt = _pyplot()
    n = max(1, len(rates))
    metrics = [("success rate", rates, dict(vmin=0.0, vmax=1.0,
                                            cmap="RdYlGn"), "{:.2f}", 1.0)]
    if delays:
        finite = [v for g in delays.values() for v in np.ravel(
            np.asarray(g, float)) if np.isfinite(v)]
        top = 1000.0 * max(finite) if finite else 1.0
        metrics.append(("median delay (ms)", delays, dict(
            vmin=0.0, vmax=top if top > 0 else 1.0, cmap="viridis_r"),
            "{:.0f}", 1000.0))
    fig, axes = plt.subplots(len(metrics), n, figsize=(
        0.9 * len(col_labels) * n + 1.6,
        (0.6 * len(row_labels) + 1.6) * len(metrics)),
        squeeze=False, constrained_layout=True)
    for m, (label, data, style, fmt, scale) in enumerate(metrics):
        image = None
        for k, (ax, rule) in enumerate(zip(axes[m], rates)):
            grid = data.get(rule)
            if grid is None:
                ax.set_axis_off()
                continue
            values = scale * np.asarray(grid, dtype=float).reshape(
                len(row_labels), len(col_labels))
            image = ax.imshow(values, origin="lower", aspect="auto",
                              **style)
            for (i, j), v in np.ndenumerate(values):
                ax.text(j, i, "-" if np.isnan(v) else fmt.format(v),
                        ha="center", va="center", fontsize=8)
            ax.set_xticks(range(len(col_labels)),
                          [str(c) for c in col_labels])
            ax.set_yticks(range(len(row_labels)),
                          [str(r) for r in row_labels] if k == 0 else [])
            ax.set_xlabel(col_name)
            if k == 0:
                ax.set_ylabel(row_name)
            ax.set_title((f"{rule} ({seeds[rule]} seeds)"
                          if isinstance(seeds, dict) and rule in seeds
                          else rule) + f": {label}", fontsize=9)
        if image is not None:
            fig.colorbar(image, ax=list(axes[m]), label=label, shrink=0.8)
    if isinstance(seeds, int):
        fig.suptitle(f"{seeds} seeds per cell", fontsize=10)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------
# A Monte Carlo over seeds: success and delay per rule.
# ---------------------------------------------------------------------------

def plot_montecarlo(per_rule: dict, path, *, success_label: str = "success",
                    delay_label: str = "detection delay",
                    title: str = "") -> Path:
    """Three panels: the success rate per rule (bars, the count of seeds
    on each), the delay per rule (every seed's value over a box plot, ms),
    and a histogram of the delays (one outline per rule).  per_rule: rule
    -> (success rate in [0, 1], delays in s: the finite ones)."""
    plt = _pyplot()
    names = list(per_rule)
    rates = [float(per_rule[n][0]) for n in names]
    delays = [1000.0 * np.asarray(per_rule[n][1], float) for n in names]
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8))
    x = np.arange(len(names))
    ax = axes[0]
    ax.bar(x, rates, color=[f"C{i % 10}" for i in x])
    for i, r in enumerate(rates):
        ax.text(i, r + 0.02, f"{r:.2f}", ha="center", fontsize=8)
    ax.set_ylim(0, 1.12)
    ax.set_ylabel(f"{success_label} (fraction of seeds)")
    ax.set_xticks(x, names, rotation=20, ha="right", fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    ax = axes[1]
    shown = [d if d.size else np.array([np.nan]) for d in delays]
    ax.boxplot(shown, positions=x, widths=0.5, showfliers=False)
    for i, d in enumerate(delays):
        jitter = (np.arange(d.size) % 7 - 3) * 0.03
        ax.plot(i + jitter, d, ".", color=f"C{i % 10}", ms=4, alpha=0.7)
        ax.text(i, ax.get_ylim()[0], f"n={d.size}", ha="center",
                va="bottom", fontsize=7)
    ax.set_xticks(x, names, rotation=20, ha="right", fontsize=8)
    ax.set_ylabel(f"{delay_label} (ms)")
    ax.grid(axis="y", alpha=0.3)
    ax = axes[2]
    every = np.concatenate(delays) if delays else np.array([])
    if every.size:
        lo, hi = float(every.min()), float(every.max())
        bins = np.linspace(lo, hi if hi > lo else lo + 1.0, 21)
        for i, (n, d) in enumerate(zip(names, delays)):
            if d.size:
                ax.hist(d, bins=bins, histtype="step", lw=1.5,
                        color=f"C{i % 10}", label=n)
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, "no delays (no run switched)", ha="center",
                transform=ax.transAxes)
    ax.set_xlabel(f"{delay_label} (ms)")
    ax.set_ylabel("seeds")
    ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=10)
    return _save(plt, fig, path)


def plot_axis_cells(names, rates: dict, delays: dict, path, *,
                    seeds: int | None = None) -> Path:
    """The cells of one-axis sweeps, one row each: the success rate and
    the median detection delay (ms) side by side, one pair of panels per
    rule (`rates`, `delays`: rule -> [[value]] per cell, NaN where not
    run)."""
    plt = _pyplot()
    rules = list(rates)
    fig, axes = plt.subplots(1, 2 * len(rules), figsize=(
        3.2 + 2.2 * len(rules), 0.32 * len(names) + 1.4), squeeze=False,
        constrained_layout=True)
    finite = [v for g in delays.values() for v in np.ravel(
        np.asarray(g, float)) if np.isfinite(v)]
    top = 1000.0 * max(finite) if finite else 1.0
    for k, rule in enumerate(rules):
        for m, (data, scale, style, fmt, label) in enumerate((
                (rates, 1.0, dict(vmin=0.0, vmax=1.0, cmap="RdYlGn"),
                 "{:.2f}", "success"),
                (delays, 1000.0, dict(vmin=0.0, vmax=max(top, 1.0),
                                      cmap="viridis_r"),
                 "{:.0f}", "median delay (ms)"))):
            ax = axes[0][2 * k + m]
            values = scale * np.asarray(data.get(rule, [[np.nan]] * len(
                names)), float).reshape(len(names), 1)
            ax.imshow(values, aspect="auto", **style)
            for i, v in enumerate(values[:, 0]):
                ax.text(0, i, "-" if np.isnan(v) else fmt.format(v),
                        ha="center", va="center", fontsize=8)
            ax.set_xticks([])
            ax.set_yticks(range(len(names)),
                          names if k == 0 and m == 0 else [])
            ax.set_title(f"{rule}\n{label}" if len(rules) > 1 else label,
                         fontsize=9)
    if seeds:
        fig.suptitle(f"{seeds} seeds per cell", fontsize=10)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
