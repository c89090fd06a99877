"""The QP of eq. (27) at its real size: Clarabel (as the controller runs it)
against the alternatives of issue 25, on the QPs of a hold run.

    python benchmarks/bench_qp.py [--scenario scenarios/hold.yaml]
        [--duration S] [--repeat N]

Records every QP the contact controller solves in the first `--duration`
simulated seconds of the scenario (6 unknowns z and the load case's slack
s; the model's and the load case's rows; two Lorentz cones per case), then
solves each recorded QP again with:
  * the controller's own call (Drake's ClarabelSolver on the
    MathematicalProgram, CLARABEL_OPTIONS): its time in the run;
  * `clarabel`: Clarabel's Python API directly, same settings;
  * `clarabel-1e-10`: the same at tolerances 1e-10 (the reference optimum);
  * `daqp-tangent` / `proxsuite-tangent`: a dense QP on the cones
    linearised by one tangent plane each at the last solution's tangential
    direction, warm-started from the last QP, the planes moved and the QP
    re-solved until every cone holds to 1e-9 N (the tangent plane at the
    optimum gives the cone's optimum);
  * `active-set`: the analytical solve of the last solve's active set
    (min |z|^2 + c s on the active rows: one small linear solve), checked
    for feasibility and sign of the multipliers, with daqp-tangent as the
    fallback.
and prints per solver: microseconds per solve (median, p95), iterations or
fallbacks, and the largest difference of the pads' predicted local wrenches
(B_loc z + c_loc, N and N m) from the controller's Clarabel solution and
from the reference.  Nothing asserts these numbers.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def record(scenario):
    """The QPs solved during the run: dicts of arrays."""
    from drake_handover.control import grasp_qp
    from drake_handover.jobs import hold
    qps = []
    solve = grasp_qp.GraspQP.solve

    def recording(self, P, model, R_WC, basis=None, load_offset=None):
        sol = solve(self, P, model, R_WC, basis, load_offset)
        if not sol.success:
            return sol
        k = self._num_vars
        x = self._result.get_x_val()
        prog = self.prog
        nx = prog.num_vars()
        rows, ubs, cones = [], [], []
        for b in prog.linear_constraints():
            A = b.evaluator().GetDenseA()
            idx = [prog.FindDecisionVariableIndex(v) for v in b.variables()]
            full = np.zeros((A.shape[0], nx))
            full[:, idx] = A
            # Rows left out this step (bound +inf) kept at a huge bound, so
            # that row i is the same row in every QP.
            rows.append(full)
            ubs.append(np.minimum(b.evaluator().upper_bound(), 1e20))
        for b in prog.lorentz_cone_constraints():
            e = b.evaluator()
            idx = [prog.FindDecisionVariableIndex(v) for v in b.variables()]
            A = np.zeros((3, nx))
            A[:, idx] = e.A().toarray() if hasattr(e.A(), "toarray") \
                else e.A()
            cones.append((A, np.array(e.b())))
        B_loc, c_loc = self._views[0], self._views[1]
        qps.append(dict(A=np.vstack(rows), ub=np.concatenate(ubs),
                        cones=cones, k=k, nx=nx, x=x.copy(),
                        B_loc=B_loc.copy(), c_loc=c_loc.copy(),
                        time=sol.solve_time_s,
                        slack_cost=(grasp_qp.LOAD_SLACK_COST
                                    if nx > k else 0.0),
                        qp=self))
        return sol

    grasp_qp.GraspQP.solve = recording
    try:
        hold.simulate(scenario)
    finally:
        grasp_qp.GraspQP.solve = solve
    return qps


def wrenches(q, x):
    return q["B_loc"].dot(x[:q["k"]]) + q["c_loc"]


# -- Clarabel's own API ------------------------------------------------------

def clarabel_solver(tol):
    import clarabel
    from scipy import sparse

    def solve(q, state):
        nx, k = q["nx"], q["k"]
        P = sparse.csc_matrix(np.diag([2.0] * k + [0.0] * (nx - k)))
        c = np.zeros(nx)
        c[k:] = q["slack_cost"]
        # Clarabel: A x + s = b, s in cones.  Rows: linear (<=), slack
        # >= 0, then each Lorentz cone t >= |u|: -(A_c x + b_c) + s = 0.
        A_rows = [q["A"]]
        b_rows = [q["ub"]]
        if nx > k:
            row = np.zeros((1, nx))
            row[0, k] = -1.0
            A_rows.append(row)
            b_rows.append(np.zeros(1))
        for A_c, b_c in q["cones"]:
            A_rows.append(-A_c)
            b_rows.append(b_c)
        A = sparse.csc_matrix(np.vstack(A_rows))
        b = np.concatenate(b_rows)
        cones = [clarabel.NonnegativeConeT(q["A"].shape[0] + (nx > k))] + [
            clarabel.SecondOrderConeT(3) for _ in q["cones"]]
        s = clarabel.DefaultSettings()
        s.verbose = False
        s.iterative_refinement_enable = False
        s.equilibrate_enable = False
        s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = tol
        sol = clarabel.DefaultSolver(P, c, A, b, cones, s).solve()
        return np.array(sol.x), sol.iterations
    return solve


# -- the cones linearised by tangent planes ----------------------------------

def _tangent_rows(q, dirs):
    """One row per cone: d . (A_c[1:] x + b_c[1:]) <= A_c[0] x + b_c[0]."""
    rows, ubs = [], []
    for (A_c, b_c), d in zip(q["cones"], dirs):
        rows.append(d[0] * A_c[1] + d[1] * A_c[2] - A_c[0])
        ubs.append(b_c[0] - d[0] * b_c[1] - d[1] * b_c[2])
    return np.array(rows), np.array(ubs)


def _cone_violation(q, x):
    worst, dirs = 0.0, []
    for A_c, b_c in q["cones"]:
        t = A_c.dot(x) + b_c
        nt = math.hypot(t[1], t[2])
        worst = max(worst, nt - t[0])
        dirs.append((t[1] / nt, t[2] / nt) if nt > 1e-12 else (1.0, 0.0))
    return worst, dirs


def tangent_solver(backend):
    import daqp
    from ctypes import c_double, c_int  # noqa: F401  (daqp's API)

    def qp_daqp(H, f, A, ub):
        n = H.shape[0]
        lb = np.full(A.shape[0], -1e30)
        sense = np.zeros(A.shape[0], dtype=np.int32)
        x, _, exitflag, info = daqp.solve(
            H, f, A, ub, lb, sense)
        return np.array(x), exitflag > 0

    def qp_prox(H, f, A, ub):
        import proxsuite
        n, m = H.shape[0], A.shape[0]
        qp = proxsuite.proxqp.dense.QP(n, 0, m)
        qp.settings.eps_abs = 1e-9
        qp.settings.verbose = False
        qp.init(H, f, None, None, A, np.full(m, -1e30), ub)
        qp.solve()
        return np.array(qp.results.x), True

    inner = qp_daqp if backend == "daqp" else qp_prox

    def solve(q, state):
        nx, k = q["nx"], q["k"]
        # A tiny weight on the slack's square keeps H positive definite
        # (daqp needs it); the slack's cost is linear and 0 when feasible.
        H = np.diag([2.0] * k + [1e-9] * (nx - k))
        f = np.zeros(nx)
        f[k:] = q["slack_cost"]
        A, ub = q["A"], q["ub"]
        extra_A, extra_ub = [], []
        if nx > k:
            row = np.zeros(nx)
            row[k] = -1.0
            extra_A.append(row)
            extra_ub.append(0.0)
        dirs = state.get("dirs") or [(1.0, 0.0)] * len(q["cones"])
        cut_A, cut_ub = [], []
        for it in range(1, 30):
            T, t_ub = _tangent_rows(q, dirs)
            cut_A.append(T)
            cut_ub.append(t_ub)
            AA = np.vstack([A, *([np.array(extra_A)] if extra_A else []),
                            *cut_A])
            uu = np.concatenate([ub, extra_ub, *cut_ub])
            x, ok = inner(H, f, AA, uu)
            if not ok:
                return None, it
            viol, dirs = _cone_violation(q, x)
            if viol <= 1e-9:
                break
        state["dirs"] = dirs
        return x, it
    return solve


def active_set_solver():
    fallback = tangent_solver("daqp")

    def solve(q, state):
        nx, k = q["nx"], q["k"]
        act = state.get("active")
        x = None
        if act is not None and nx == state.get("nx"):
            rows, rhs = [], []
            for kind, i in act:
                if kind == "lin":
                    rows.append(q["A"][i])
                    rhs.append(q["ub"][i])
                else:                           # a cone on its surface
                    A_c, b_c = q["cones"][i]
                    d = state["dirs"][i]
                    rows.append(d[0] * A_c[1] + d[1] * A_c[2] - A_c[0])
                    rhs.append(b_c[0] - d[0] * b_c[1] - d[1] * b_c[2])
            if rows:
                Aa = np.array(rows)[:, :k]
                # min |z|^2 s.t. Aa z = rhs (slack 0): z = Aa^T y,
                # (Aa Aa^T) y = rhs; multipliers -2 y >= 0.
                try:
                    y = np.linalg.solve(Aa.dot(Aa.T), np.array(rhs))
                    z = Aa.T.dot(y)
                    xx = np.concatenate([z, np.zeros(nx - k)])
                    feas = (q["A"].dot(xx) <= q["ub"] + 1e-9).all()
                    viol, dirs = _cone_violation(q, xx)
                    if feas and viol <= 1e-9 and (y <= 1e-12).all():
                        x = xx
                        state["dirs"] = dirs
                except np.linalg.LinAlgError:
                    pass
        if x is None:
            x, it = fallback(q, state)
            state["fallbacks"] = state.get("fallbacks", 0) + 1
            if x is None:
                return None, it
        # The active set at x, for the next QP.
        act = [("lin", int(i)) for i in
               np.flatnonzero(np.abs(q["A"].dot(x) - q["ub"]) < 1e-7)]
        for i, (A_c, b_c) in enumerate(q["cones"]):
            t = A_c.dot(x) + b_c
            if abs(math.hypot(t[1], t[2]) - t[0]) < 1e-7:
                act.append(("cone", i))
        state["active"], state["nx"] = act, nx
        return x, 1
    return solve


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default=str(REPO / "scenarios" /
                                             "hold.yaml"))
    p.add_argument("--duration", type=float, default=3.0)
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    from drake_handover.scenario import load_scenario
    scenario = load_scenario(args.scenario)
    scenario.duration_s = args.duration
    qps = record(scenario)
    print(f"{len(qps)} QPs recorded ({args.duration:g} s of "
          f"{Path(args.scenario).name}); unknowns {qps[0]['nx']}, "
          f"finite rows {qps[0]['A'].shape[0]}-"
          f"{max(q['A'].shape[0] for q in qps)}, cones "
          f"{len(qps[0]['cones'])}")
    ref_solve = clarabel_solver(1e-10)
    ref = [ref_solve(q, {})[0] for q in qps]
    times = [q["time"] for q in qps]
    print(f"the controller's Clarabel (Drake's ClarabelSolver, its solve "
          f"call alone, in the run): median {1e6 * np.median(times):.1f} "
          f"us, p95 {1e6 * np.percentile(times, 95):.1f} us")
    solvers = {"clarabel": clarabel_solver(1e-6),
               "clarabel-1e-10": ref_solve}
    for name, make in (("daqp-tangent", lambda: tangent_solver("daqp")),
                       ("proxsuite-tangent",
                        lambda: tangent_solver("proxsuite")),
                       ("active-set", active_set_solver)):
        try:
            solvers[name] = make()
        except ImportError as e:
            print(f"({name}: not installed: {e})")
    print("| solver | us per solve, median | p95 | iterations (mean) "
          "| max |dF| vs the controller's (N) | vs the 1e-10 optimum (N) "
          "| failures |")
    print("|---|---|---|---|---|---|---|")
    for name, solve in solvers.items():
        best = None
        for _ in range(args.repeat):
            state, times, its, diffs, dref, fails = {}, [], [], [], [], 0
            for q, r in zip(qps, ref):
                t0 = time.perf_counter()
                x, it = solve(q, state)
                times.append(time.perf_counter() - t0)
                if x is None:
                    fails += 1
                    continue
                its.append(it)
                w = wrenches(q, x)
                diffs.append(np.abs(w - wrenches(q, q["x"])).max())
                dref.append(np.abs(w - wrenches(q, r)).max())
            if best is None or np.median(times) < np.median(best[0]):
                best = (times, its, diffs, dref, fails, state)
        times, its, diffs, dref, fails, state = best
        extra = (f" ({state.get('fallbacks', 0)} fallbacks)"
                 if "fallbacks" in state else "")
        print(f"| {name} | {1e6 * np.median(times):.1f} | "
              f"{1e6 * np.percentile(times, 95):.1f} | "
              f"{np.mean(its):.2f}{extra} | {max(diffs):.2e} | "
              f"{max(dref):.2e} | {fails} |")


if __name__ == "__main__":
    main()
