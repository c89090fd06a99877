"""Figures.  Layer: bottom (matplotlib only; takes plain arrays/results).

Each figure is one self-contained function; others append theirs below.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib
    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(plt, fig, path, rect=None) -> Path:
    """Lay out, write `path` (PNG, 110 dpi), close the figure."""
    fig.tight_layout(**({} if rect is None else {"rect": rect}))
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------
# Fig. 2: the 1-D example.
# ---------------------------------------------------------------------------

def plot_fig2(cases, path, delta: float | None = None) -> Path:
    """Fig. 2 of the paper: one column per case (e.g. noiseless/noisy under
    eq. (2) and under eq. (9)); rows: x and x^e (true lines, measurements as
    dots), the control input u, the mode with the estimator's P, and a zoom
    on the contact moment: the true and measured distance |x - x^e| against
    delta, with the mode.

    `cases`: objects with name, rule, noise_std, t, x, xe, x_measured,
    xe_measured, control, mode, probability, metrics (jobs.paper_1d.CaseResult).
    """
    plt = _pyplot()
    n = len(cases)
    fig, axes = plt.subplots(4, n, figsize=(3.6 * n + 0.6, 9.0),
                             squeeze=False)
    for j, c in enumerate(cases):
        ax_x, ax_u, ax_m, ax_z = axes[:, j]
        m = c.metrics
        title = f"{c.name}\nrule {c.rule}, sigma = {c.noise_std:g}"
        ax_x.set_title(title, fontsize=9)
        if c.noise_std > 0:
            ax_x.plot(c.t, c.x_measured, ".", ms=1.0, color="tab:blue",
                      alpha=0.25, rasterized=True)
            ax_x.plot(c.t, c.xe_measured, ".", ms=1.0, color="tab:orange",
                      alpha=0.25, rasterized=True)
        ax_x.plot(c.t, c.x, color="tab:blue", lw=1.5, label="x (true)")
        ax_x.plot(c.t, c.xe, color="tab:orange", lw=1.5, label="x^e (true)")
        ax_u.plot(c.t, c.control, color="tab:green", lw=0.8)
        ax_m.step(c.t, c.mode, where="post", color="tab:red", lw=0.8,
                  label="mode (1 = contact, u1)")
        ax_m.plot(c.t, c.probability, color="k", lw=0.9, ls="--",
                  label="P(|x - x^e| <= delta)")
        t_true = m.get("true_contact_time_s")
        for ax in (ax_x, ax_u, ax_m, ax_z):
            if t_true is not None:
                ax.axvline(t_true, color="0.5", ls=":", lw=1.0)
            ax.grid(alpha=0.3)
        ax_m.set_ylim(-0.05, 1.45)
        # Zoom on the contact moment.
        lo = 0.0 if t_true is None else max(0.0, t_true - 0.2)
        hi = lo + 0.4
        sel = (c.t >= lo) & (c.t <= hi)
        true_d = np.abs(c.x - c.xe)
        if c.noise_std > 0:
            ax_z.plot(c.t[sel], np.abs(c.x_measured - c.xe_measured)[sel], ".",
                      ms=1.5, color="tab:purple", alpha=0.4,
                      label="measured |x - x^e|")
        ax_z.plot(c.t[sel], true_d[sel], color="tab:purple", lw=1.5,
                  label="true |x - x^e|")
        if delta is not None:
            ax_z.axhline(delta, color="k", lw=0.8, label="delta")
        top = max(float(np.nanmax(true_d[sel])) if sel.any() else 0.05, 0.05)
        ax_z.step(c.t[sel], 0.25 * top * c.mode[sel], where="post",
                  color="tab:red", lw=0.8, label="mode (scaled)")
        ax_z.set_xlim(lo, hi)
        ax_z.set_ylim(0.0, 1.05 * top)
        ax_z.set_xlabel("t (s)")
        delay = m.get("detection_delay_s")
        delay_s = "-" if delay is None else f"{1000 * delay:.0f} ms"
        ax_m.text(0.98, 0.45, f"switches: {m['switch_count']}\n"
                  f"false contacts: {m['false_contacts']}\n"
                  f"delay: {delay_s}", transform=ax_m.transAxes,
                  ha="right", va="center", fontsize=8,
                  bbox=dict(facecolor="white", alpha=0.8, lw=0))
        if j == 0:
            ax_x.set_ylabel("state")
            ax_u.set_ylabel("control u")
            ax_m.set_ylabel("mode / P")
            ax_z.set_ylabel("distance (zoom)")
        for ax in (ax_x, ax_u, ax_m):
            ax.set_xlim(c.t[0], c.t[-1])
    axes[0, 0].legend(loc="upper right", fontsize=7)
    axes[2, 0].legend(loc="upper center", ncol=2, fontsize=7)
    axes[3, -1].legend(loc="upper right", fontsize=7)
    note = ("dotted: first time the true distance <= delta"
            + (f" (delta = {delta:g})" if delta is not None else ""))
    fig.suptitle("Fig. 2: the 1-D example (eqs. 10-11) under eq. (2) and "
                 "eq. (9); " + note, fontsize=10)
    return _save(plt, fig, path, rect=(0, 0, 1, 0.95))


# ---------------------------------------------------------------------------
# The reach job: pad errors, arm-arm distance, gamma.
# ---------------------------------------------------------------------------

def plot_reach_distances(t, pad_errors, arm_arm, gamma, path,
                         standoff_tol: float = 0.01, safety: float = 0.03,
                         arrival=None, box_stop=None) -> Path:
    """Distances over time in the reach job: each pad's distance to its
    standoff point (log scale, with the 1 cm arrival tolerance), the smallest
    arm-arm distance (with the IK's safety distance) and gamma."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax = axes[0]
    for i, name in enumerate(("left", "right")):
        ax.semilogy(t, np.maximum(pad_errors[:, i], 1e-5),
                    label=f"{name} pad to standoff point")
        if arrival is not None and np.isfinite(arrival[i]):
            ax.axvline(arrival[i], ls=":", color=f"C{i}")
    ax.axhline(standoff_tol, color="k", ls="--", lw=0.8, label="1 cm")
    if box_stop is not None:
        for a in axes:
            a.axvline(box_stop, color="grey", ls="-.", lw=0.8)
    ax.set_ylabel("distance (m)")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title("reach: pads to their grab points (grey: the box stops)")
    axes[1].plot(t, arm_arm, color="C2", label="min arm-arm distance")
    axes[1].axhline(safety, color="r", ls="--", lw=0.8, label="IK safety")
    axes[1].set_ylabel("distance (m)")
    axes[1].legend(loc="upper right", fontsize=8)
    axes[2].plot(t, gamma, color="C3")
    axes[2].set_ylabel("gamma")
    axes[2].set_xlabel("time (s)")
    axes[2].set_ylim(0, 1.05)
    return _save(plt, fig, path)


# ---------------------------------------------------------------------------
# The hold job (contact phase, eqs. 19-27).
# ---------------------------------------------------------------------------

def _hold_marks(ax, events: dict) -> None:
    """Vertical marks: switch (red), release (purple), pushes (shaded),
    carry start (green)."""
    if events.get("switch") is not None:
        ax.axvline(events["switch"], color="C3", lw=0.8, ls=":")
    if events.get("release") is not None:
        ax.axvline(events["release"], color="C4", lw=0.8, ls=":")
    for t0, t1 in events.get("pushes", []):
        ax.axvspan(t0, t1, color="C3", alpha=0.15)
    if events.get("carry") is not None:
        ax.axvline(events["carry"], color="C2", lw=0.8, ls=":")


def plot_hold_contact_forces(t, pred, true, events: dict, path) -> Path:
    """Per pad, the normal and tangential force on the box: the QP model's
    prediction (eq. 27, no force sensor) against the truth from the plant's
    contact results.  pred, true: (12, T) pad-local [m; f] per pad."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for i, name in enumerate(("left", "right")):
        ax = axes[i]
        ax.plot(t, true[6 * i + 5], "k-", lw=1.2,
                label="true normal (contact results)")
        ax.plot(t, pred[6 * i + 5], "C1--", lw=1.0,
                label="predicted normal (QP model)")
        ax.plot(t, np.hypot(true[6 * i + 3], true[6 * i + 4]), "C0-",
                lw=0.8, label="true tangential")
        ax.plot(t, np.hypot(pred[6 * i + 3], pred[6 * i + 4]), "C2--",
                lw=0.8, label="predicted tangential")
        ax.set_ylabel(f"{name} pad force (N)")
        ax.grid(alpha=0.3)
        _hold_marks(ax, events)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[1].set_xlabel("time (s)")
    fig.suptitle("Pad forces on the box: predicted (eq. 27 model) vs true")
    return _save(plt, fig, path)


def plot_hold_box_height(t, z, z_desired, events: dict, path) -> Path:
    """The box centre's height and the desired object height."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(t, z, "k-", label="box centre z")
    ax.plot(t, z_desired, "C1--", label="desired object z")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("height (m)")
    ax.grid(alpha=0.3)
    _hold_marks(ax, events)
    ax.legend(fontsize=8)
    return _save(plt, fig, path)


def plot_hold_internal_force(t, fz_pred, fz_true, events: dict, path) -> Path:
    """The internal (squeeze) force: the smaller of the two pads' normal
    forces, predicted and true.  fz_*: (2, T)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 3.5))
    ax.plot(t, np.min(fz_true, axis=0), "k-",
            label="true squeeze min(f_z,L, f_z,R)")
    ax.plot(t, np.min(fz_pred, axis=0), "C1--", label="predicted squeeze")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("internal force (N)")
    ax.grid(alpha=0.3)
    _hold_marks(ax, events)
    ax.legend(fontsize=8)
    return _save(plt, fig, path)


# ---------------------------------------------------------------------------
# Fig. 5: the hand-over (jobs/handover.py).
# ---------------------------------------------------------------------------

def _mode_panel(ax, t, series: dict) -> None:
    """The bottom panel of the Fig. 5 plots: the selector's mode and the
    true contact of both pads (series["mode"], series["touching"])."""
    ax.step(t, series["mode"], "C1-", where="post", label="mode (1 contact)")
    ax.step(t, 0.9 * np.asarray(series["touching"], float), "k--",
            where="post", lw=1, label="true contact, both pads (x0.9)")
    ax.set_ylim(-0.1, 1.1)
    ax.set_ylabel("mode")
    ax.set_xlabel("time (s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")


def plot_fig5(series: dict, path, entry_threshold: float | None = None,
              title: str = "") -> Path:
    """Fig. 5 of the paper for one hand-over: the object's (true box centre,
    true grab points, mocap grab points) and the end effectors' (pads)
    positions over time, per axis; the probability of contact P of eq. (8)
    with delta_p; the selector's mode and the true contact (both pads
    touching, from the plant's contact results).  series: t (T,), box_xyz
    (3, T), pads/grabs (T, 2, 3), mocap_grabs (6, T), probability, mode,
    touching (T,), and the event times t_touch, t_switch, t_release."""
    plt = _pyplot()
    t = np.asarray(series["t"])
    fig, axes = plt.subplots(5, 1, figsize=(10, 11), sharex=True,
                             gridspec_kw={"height_ratios": [2, 2, 2, 1.3, 1]})
    pads, grabs = np.asarray(series["pads"]), np.asarray(series["grabs"])
    mocap = np.asarray(series["mocap_grabs"])
    box = np.asarray(series["box_xyz"])
    for a, ax in enumerate(axes[:3]):
        ax.plot(t, box[a], "k-", lw=1.2, label="object centre (true)")
        for i, (side, c) in enumerate((("left", "C0"), ("right", "C3"))):
            ax.plot(t, grabs[:, i, a], "--", color=c, lw=1.0,
                    label=f"grab point {side} (true)")
            ax.plot(t, pads[:, i, a], "-", color=c, lw=1.4,
                    label=f"end effector {side}")
            # The mocap's samples on top of the lines, hollow, so that
            # both show.
            ax.plot(t, mocap[3 * i + a], "o", color=c, ms=2.5, mfc="none",
                    mew=0.6, alpha=0.8, zorder=3, ls="none",
                    markevery=max(1, len(t) // 150),
                    label=f"grab point {side} (mocap, every "
                          f"{max(1, len(t) // 150)}th sample)")
        ax.set_ylabel(f"{'xyz'[a]} (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=3, loc="best")
    ax = axes[3]
    ax.plot(t, series["probability"], "C2-", label="P of eq. (8)")
    if entry_threshold is not None:
        ax.axhline(entry_threshold, color="C2", ls=":", lw=1,
                   label=f"delta_p = {entry_threshold:g}")
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("P")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    _mode_panel(axes[4], t, series)
    # The events, labelled on the P panel and in the mode panel's legend.
    for row, (name, colour, text) in enumerate((
            ("t_touch", "k", "touch (true, both pads)"),
            ("t_switch", "C1", "switch to contact"),
            ("t_release", "m", "person lets go"))):
        value = series.get(name)
        if value is None:
            continue
        for k, ax in enumerate(axes):
            ax.axvline(value, color=colour, ls=":", lw=1.0,
                       label=text if k == 4 else None)
        # On the P panel (empty below P = 1 after the switch), staggered:
        # the touch and the switch are often close.
        axes[3].annotate(text, (value, 0.8 - 0.22 * row),
                         xycoords=("data", "axes fraction"), xytext=(3, 0),
                         textcoords="offset points", va="top", fontsize=7,
                         color=colour, bbox=dict(fc="white", ec="none",
                                                 alpha=0.8, pad=0.5))
    axes[4].legend(fontsize=7, loc="upper left")
    if title:
        axes[0].set_title(title)
    return _save(plt, fig, path)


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


def plot_takeback(series: dict, path, title: str = "") -> Path:
    """Fig. 5 for the reverse direction, one take-back: the box
    centre and the pads (z, and y: the opening), the person's hand; the
    robots' share of the weight estimated (fused; the observer's and the
    mocap's) and true (from the plant's contact results) with the fraction
    f; P(share <= f) of support.py eq. (2) with delta_p, and each pad's P of
    eq. (8) with the exit threshold; the selector's mode, the phase and the
    true contact (both pads).  series: from jobs/takeback_metrics.compute_metrics."""
    plt = _pyplot()
    t = np.asarray(series["t"])
    fig, axes = plt.subplots(5, 1, figsize=(10, 11), sharex=True,
                             gridspec_kw={"height_ratios": [2, 2, 2, 2, 1]})
    box, pads = np.asarray(series["box_xyz"]), np.asarray(series["pads"])
    hand = np.asarray(series["hand"])
    for ax, a in ((axes[0], 2), (axes[1], 1)):
        ax.plot(t, box[a], "k-", lw=1.2, label="box centre (true)")
        ax.plot(t, hand[a], "-", color="tab:brown", lw=0.8, alpha=0.7,
                label="person's hand target")
        for i, (side, c) in enumerate((("left", "C0"), ("right", "C3"))):
            ax.plot(t, pads[3 * i + a], "-", color=c, lw=1.2,
                    label=f"pad {side}")
        ax.set_ylabel(f"{'xyz'[a]} (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2, loc="best")
    ax = axes[2]
    ax.plot(t, series["share_observer"], "C0-", lw=0.6, alpha=0.5,
            label="momentum observer")
    ax.plot(t, series["share_mocap"], "C1.", ms=0.8, alpha=0.3,
            label="mocap (box height vs eq. 26)")
    ax.plot(t, series["share"], "C2-", lw=1.2, label="fused estimate")
    ax.plot(t, series["robot_share_true"], "k--", lw=1.0,
            label="true (contact results)")
    ax.axhline(series["fraction"], color="m", ls=":", lw=1,
               label=f"f = {series['fraction']:g}")
    ax.set_ylim(-1.0, 1.6)
    ax.set_ylabel("robots' share of the weight")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=3, loc="lower left")
    ax = axes[3]
    ax.plot(t, series["support_probability"], "C2-",
            label="P(share <= f), eq. (2)")
    pp = np.asarray(series["pad_probabilities"])
    ax.plot(t, pp[0], "C0-", lw=0.9, label="P contact, left pad (eq. 8)")
    ax.plot(t, pp[1], "C3-", lw=0.9, label="P contact, right pad")
    ax.axhline(series["entry_threshold"], color="C2", ls=":", lw=1,
               label=f"delta_p = {series['entry_threshold']:g}")
    ax.axhline(series["exit_threshold"], color="C3", ls=":", lw=1,
               label=f"exit = {series['exit_threshold']:g}")
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("P")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="center left")
    axes[4].step(t, np.asarray(series["phase"]) / 3.0, "C4-", where="post",
                 lw=0.9, label="phase / 3 (hold, release, retreat)")
    _mode_panel(axes[4], t, series)
    for name, colour in (("t_carry", "k"), ("t_release", "m"),
                         ("t_lost", "C3"), ("t_exit", "C1")):
        value = series.get(name)
        if value is not None:
            for ax in axes:
                ax.axvline(value, color=colour, ls=":", lw=0.8)
    if title:
        axes[0].set_title(title + "  (dotted: person carries 70 %, release,"
                          " pads lose contact, exit)")
    return _save(plt, fig, path)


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
