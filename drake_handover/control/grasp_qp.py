"""u1c, the QP of eq. (27): the least constrained torque that keeps each
pad's predicted wrench inside its contact constraints:

  minimise  u1c^T (I - P) u1c            (+ eps |u1c|^2, added: the cost is
                                          rank 6 of 14, eps makes the
                                          minimiser unique; optionally
                                          + w_m sum |m_i|^2 on the pads'
                                          predicted moments, added)
  subject to, at each pad, with the wrench that the PAD exerts on the object
  expressed in the pad frame (+z the pad's outward normal, into the object):
    lambda_z >= f_min                    (unilateral, with a small minimum)
    lambda_z <= f_max                    (added: do not crush the object)
    mu lambda_z >= |(lambda_x, lambda_y)| (friction cone)
    gamma lambda_z >= |lambda_mz|        (torsion)
    dy lambda_z >= |lambda_mx|,  dx lambda_z >= |lambda_my|  (centre of
                                          pressure inside the pad)
  The printed text pairs dx with lambda_mx; a moment about the pad's x axis
  is produced by a pressure centre displaced along y, so we pair the pad's
  y half-size with m_x (the same for a square pad).  mu here is the
  controller's model of friction times a safety margin (GraspConfig).
  The friction cone is either the exact second-order cone (Clarabel) or an
  8-facet inscribed pyramid (OSQP).  The program is built once;
  `GraspQP.solve` updates its coefficients every step.
  Added: an optional LOAD CASE (grip_load.py eq. (3)): the same constraints,
  with their own limits (`load_limits`), on F + offset, the wrenches with
  an observed unmodelled load; u1c holds both cases.  The load case is
  soft: its rows and cones, but f_max, are relaxed by one slack s >= 0 (N)
  at the exact-penalty cost LOAD_SLACK_COST s, so an observed load beyond
  the limits gets the most squeeze f_max allows (in both cases) instead of
  a failed solve that would hold the old u1c.  Each solve leaves out the
  load case's rows that its model-case twins imply (`_LoadCase.update`):
  the same feasible set in fewer rows.

The predicted wrenches F = B u1c + c are `contact_law.WrenchModel`'s (world
frame, [m; f] per pad); each pad's wrench is constrained in its pad frame.

Layer: numerics.  numpy and pydrake.solvers (MathematicalProgram) only.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from pydrake.solvers import (ClarabelSolver, MathematicalProgram,
                             MathematicalProgramResult, OsqpSolver,
                             SolverOptions)

from drake_handover.control import contact_law

CONE_TYPES = ("socp", "pyramid")
#: Clarabel's settings (its defaults otherwise), measured on the 3340 QPs of
#: a hold run (7 unknowns, 33 rows, 4 cones):
#:   * no iterative refinement of the KKT solves: ~30 % of the solve; u1c
#:     moves by < 5e-4 N m, same iterations, no failure;
#:   * no equilibration (the rows are already in newtons and newton metres
#:     of one pad's wrench): -6 % of the instructions of a solve, u1c moves
#:     by < 3.2e-5 N m;
#:   * gap and feasibility tolerances 1e-6 instead of 1e-8 (the wrenches
#:     are ~1-150 N): 12.4 -> 11.1 iterations on average, with the above
#:     -12 % of a solve's instructions, u1c moves by < 2.5e-3 N m (the
#:     predicted wrenches by < 2.5e-3 N); no failure.
CLARABEL_OPTIONS = {"iterative_refinement_enable": 0,
                    "equilibrate_enable": 0,
                    "tol_gap_abs": 1e-6, "tol_gap_rel": 1e-6,
                    "tol_feas": 1e-6}
#: Cost per newton of the load case's slack (exact penalty: far above the
#: multipliers of the torque cost, so s = 0 whenever the case is feasible).
LOAD_SLACK_COST = 1.0e4


@dataclass
class PadLimits:
    """One pad's constraints of eq. (27)."""
    # Friction coefficient used by the QP (already including any margin).
    mu: float
    # Torsional coefficient gamma (m): |m_z| <= gamma f_z.
    gamma: float
    # Half-size of the pad along its x axis (m): |m_y| <= dx f_z.
    dx: float
    # Half-size of the pad along its y axis (m): |m_x| <= dy f_z.
    dy: float
    # Minimum normal force (N).
    f_min: float
    # Maximum normal force (N): the squeeze must not damage the object.
    f_max: float = math.inf


def cone_violation(w_local: np.ndarray, lim: PadLimits) -> float:
    """The largest violation (N or N m; <= 0 inside) of the exact
    constraints of eq. (27) for one pad-local wrench [mx, my, mz, fx, fy, fz]."""
    mx, my, mz, fx, fy, fz = w_local
    return max(lim.f_min - fz, fz - lim.f_max,
               math.hypot(fx, fy) - lim.mu * fz,
               abs(mz) - lim.gamma * fz,
               abs(mx) - lim.dy * fz,
               abs(my) - lim.dx * fz)


def _pad_rows(lim: PadLimits, pyramid: bool, facets: int) -> np.ndarray:
    """Rows A (k x 6) with A w_local <= 0, except the first two rows
    -f_z <= -f_min (unilateral) and f_z <= f_max."""
    rows = [[0, 0, 0, 0, 0, -1.0], [0, 0, 0, 0, 0, 1.0]]
    if pyramid:
        mu_in = lim.mu * math.cos(math.pi / facets)   # inscribed polygon
        for k in range(facets):
            th = 2 * math.pi * k / facets
            rows.append([0, 0, 0, math.cos(th), math.sin(th), -mu_in])
    rows += [[0, 0, 1.0, 0, 0, -lim.gamma], [0, 0, -1.0, 0, 0, -lim.gamma],
             [1.0, 0, 0, 0, 0, -lim.dy], [-1.0, 0, 0, 0, 0, -lim.dy],
             [0, 1.0, 0, 0, 0, -lim.dx], [0, -1.0, 0, 0, 0, -lim.dx]]
    return np.array(rows, dtype=float)


@dataclass
class QpSolution:
    """One step of the QP of eq. (27)."""
    u1c: np.ndarray           # (n) the torque used (last feasible on failure)
    success: bool             # the solver reported a feasible optimum
    wrenches_local: np.ndarray  # (12) predicted pad-local wrenches at u1c
    solve_time_s: float       # wall time of the solver call alone


class GraspQP:
    """The QP of eq. (27), built once; `solve` updates its coefficients.

    Args:
      n: number of joints (14).
      limits: one PadLimits per pad.
      cone: "socp" (exact Lorentz cone, Clarabel) or "pyramid" (8-facet
        inscribed pyramid, OSQP).
      regularization: eps of the added eps |u1c|^2 (> 0 makes it unique).
      moment_weight: w_m of an added w_m sum_i |m_i|^2 on the predicted pad
        moments (0: the paper's cost).  The least-torque optimum puts the
        centre of pressure on the edge of its allowed region; a small w_m
        centres it, which keeps the pads flat on the faces.
      reduced: if > 0, solve for z in R^reduced with u1c = Q z, Q an
        orthonormal basis of range(I - P) passed to `solve` (6 for two
        pads).  Only (I - P) u1c enters tau (25) and the wrenches, and
        u1c^T (I - P) u1c = |z|^2, so it is the same QP in 6 instead of 14
        unknowns (no eps needed).
      load_limits: one PadLimits per pad for the load case (None: none);
        `solve`'s `load_offset` then gives its wrenches' offset.
    """

    def __init__(self, n: int, limits: list, cone: str = "socp",
                 regularization: float = 1e-6, pyramid_facets: int = 8,
                 moment_weight: float = 0.0, reduced: int = 0,
                 load_limits: list | None = None):
        if cone not in CONE_TYPES:
            raise ValueError(f"cone = {cone!r}; allowed: {CONE_TYPES}")
        self.n = n
        self.limits = list(limits)
        self.cone = cone
        self._eps = regularization
        self._w_m = float(moment_weight)
        self._pyramid = cone == "pyramid"
        self._rows = [_pad_rows(lim, self._pyramid, pyramid_facets)
                      for lim in self.limits]
        self._reduced = int(reduced)
        k = self._reduced if self._reduced > 0 else n
        self.prog = MathematicalProgram()
        self._u = self.prog.NewContinuousVariables(k, "u1c")
        # Reduced without the moment cost, the cost |z|^2 = 0.5 z^T (2 I) z
        # is constant: set here, never updated.
        self._constant_cost = self._reduced > 0 and self._w_m <= 0
        self._cost = self.prog.AddQuadraticCost(
            2.0 * np.eye(k) if self._constant_cost else np.eye(k),
            np.zeros(k), 0.0, self._u, is_convex=True)
        m = sum(r.shape[0] for r in self._rows)
        self._lin = self.prog.AddLinearConstraint(
            np.zeros((m, k)), np.full(m, -np.inf), np.zeros(m), self._u)
        self._lorentz = []
        if not self._pyramid:
            for _ in self.limits:
                self._lorentz.append(self.prog.AddLorentzConeConstraint(
                    np.zeros((3, k)), np.array([1.0, 0.0, 0.0]), self._u))
            self.solver = ClarabelSolver()
        else:
            self.solver = OsqpSolver()
        # The bindings' evaluators, fetched once (one pybind call each).
        self._cost_eval = self._cost.evaluator()
        self._lin_eval = self._lin.evaluator()
        self._lorentz_evals = [c.evaluator() for c in self._lorentz]
        self._options = SolverOptions()
        if not self._pyramid:
            for key, value in CLARABEL_OPTIONS.items():
                self._options.SetOption(self.solver.solver_id(), key, value)
        if self._pyramid:
            for key, value in (("eps_abs", 1e-6), ("eps_rel", 1e-6),
                               ("polishing", 1), ("verbose", 0)):
                self._options.SetOption(self.solver.solver_id(), key, value)
        self._result = MathematicalProgramResult()
        self._last = np.zeros(n)
        self.failures = 0
        # Constant pieces of the per-step update, for all pads at once.
        npad = len(self.limits)
        self._T = np.zeros((6 * npad, 6 * npad))
        self._rows_all = np.zeros((m, 6 * npad))
        self._ub_offset = np.zeros(m)
        self._lb = np.full(m, -np.inf)
        r0 = 0
        self._f_min_rows = []
        for i, (rows, lim) in enumerate(zip(self._rows, self.limits)):
            self._rows_all[r0:r0 + rows.shape[0], 6 * i:6 * i + 6] = rows
            self._f_min_rows.append(r0)
            self._ub_offset[r0] = -lim.f_min
            self._ub_offset[r0 + 1] = (lim.f_max if math.isfinite(lim.f_max)
                                       else 1e9)
            r0 += rows.shape[0]
        self._moment_rows = np.concatenate(
            [np.arange(6 * i, 6 * i + 3) for i in range(npad)])
        self._lorentz_sel = []
        if not self._pyramid:
            for i, lim in enumerate(self.limits):
                L = np.zeros((3, 6 * npad))
                L[0, 6 * i + 5] = lim.mu
                L[1, 6 * i + 3] = 1.0
                L[2, 6 * i + 4] = 1.0
                self._lorentz_sel.append(L)
        # Every row the update needs, stacked: the linear constraints, the
        # Lorentz cones' affine maps, the pads' moments; one product per
        # step, S [B_loc, c_loc], then views.
        self._sel = np.vstack([self._rows_all, *self._lorentz_sel,
                               np.eye(6 * npad)[self._moment_rows]])
        self._m = m
        self._num_vars = k
        self._two_eye_k = 2.0 * np.eye(k)
        self._zeros_k = np.zeros(k)
        self._BC = np.zeros((6 * npad, k + 1))
        # The products' buffers T [B, c] and S = sel T [B, c], and their
        # views: B_loc, c_loc, the linear rows' A and c, the moments', the
        # cones' (A, b).
        self._BC_loc = np.zeros((6 * npad, k + 1))
        self._S = S = np.zeros((self._sel.shape[0], k + 1))
        moments = m + 3 * len(self._lorentz_sel)
        self._views = (self._BC_loc[:, :k], self._BC_loc[:, k], S[:m, :k],
                       S[:m, k], S[moments:, :k], S[moments:, k],
                       [(S[r:r + 3, :k], S[r:r + 3, k])
                        for r in range(m, moments, 3)])
        # The 3 x 3 diagonal blocks of T (2 per pad), as one strided view.
        st = self._T.strides
        self._T_blocks = np.lib.stride_tricks.as_strided(
            self._T, shape=(2 * npad, 3, 3),
            strides=(3 * (st[0] + st[1]), st[0], st[1]), writeable=True)
        # Pad i's moment block is 2 i, its force block 2 i + 1: as
        # (pad, block, 3, 3), both written with one broadcast copy.
        self._T_pad_blocks = self._T_blocks.reshape(npad, 2, 3, 3)
        self._load = (None if load_limits is None else
                      _LoadCase(self, list(load_limits), pyramid_facets))

    def reset(self, u1c: np.ndarray | None = None) -> None:
        self._last = np.zeros(self.n) if u1c is None else np.array(u1c)
        self.failures = 0

    @property
    def last_u1c(self) -> np.ndarray:
        """The u1c `hold` keeps (the last feasible one; do not modify)."""
        return self._last

    def hold(self, model: contact_law.WrenchModel, R_WC: list) -> QpSolution:
        """No solve: the last u1c and the pad-local wrenches the model
        predicts at it (success: no new failure)."""
        return self.hold_at(model(self._last), R_WC)

    def hold_at(self, F_last: np.ndarray, R_WC: list) -> QpSolution:
        """`hold` given the model's world wrenches at the last u1c, F_last
        = model(last_u1c) (12), e.g. computed once for another use too."""
        return QpSolution(u1c=self._last.copy(), success=True,
                          wrenches_local=contact_law.to_pad_frames(F_last, R_WC),
                          solve_time_s=0.0)

    def set_min_normal_force(self, f_min: float) -> None:
        """Every pad's f_min of the model case from now on, N (the
        constructor's PadLimits' otherwise; at most each pad's f_max)."""
        for r0, lim in zip(self._f_min_rows, self.limits):
            self._ub_offset[r0] = -min(max(f_min, lim.f_min), lim.f_max)

    def solve(self, P: np.ndarray, model: contact_law.WrenchModel, R_WC: list,
              basis: np.ndarray | None = None,
              load_offset: np.ndarray | None = None) -> QpSolution:
        """One step: the cost from P, the constraints from the predicted
        wrench model F = B u1c + c and the pads' orientations R_WC
        (`basis`: range(I - P), n x reduced, when reduced; `load_offset`:
        the load case's F + offset (12, world), None: offset 0).  A
        model's `B_reduced` (B basis), when given, must be for `basis`."""
        n = self.n
        k = self._num_vars
        # The cost is 0.5 u^T Q2 u + lin2^T u with Q2 = 2 (I - P + eps I)
        # (reduced: 2 I) [+ 2 w_m Bm^T Bm], lin2 = [2 w_m Bm^T c_m]:
        # u^T (I-P) u + eps |u|^2 (+ w_m sum |m_i|^2, without its constant).
        if self._reduced > 0:
            if basis is None or basis.shape != (n, self._reduced):
                raise ValueError("GraspQP(reduced): pass the basis of "
                                 f"range(I - P), {n} x {self._reduced}")
            B_model = (model.B.dot(basis) if model.B_reduced is None
                       else model.B_reduced)
            Q2 = self._two_eye_k
        else:
            B_model = model.B
            Q2 = 2.0 * (np.eye(n) - P + self._eps * np.eye(n))
        # Local (pad-frame) wrenches: w = T F = (T B) u + T c, as one
        # product T [B, c].
        T = self._T
        # Each pad's R^T twice (moment and force blocks).
        self._T_pad_blocks[:] = np.asarray(
            R_WC, dtype=float).transpose(0, 2, 1)[:, None]
        BC = self._BC
        BC[:, :k] = B_model
        BC[:, k] = model.c
        # Into fixed buffers, whose views (self._views) were made once.
        BC_loc = np.dot(T, BC, out=self._BC_loc)
        B_loc, c_loc, A_model, c_rows, Sm_B, Sm_c, cones = self._views
        # All constraint rows (and the moments) at once.
        np.dot(self._sel, BC_loc, out=self._S)
        if self._w_m > 0:
            # w_m sum |m_i|^2 with m = S_m (B_loc u + c_loc): centre the CoP.
            Bm2 = (2.0 * self._w_m) * Sm_B.T
            Q2 = Q2 + Bm2.dot(Sm_B)
            lin2 = Bm2.dot(Sm_c)
        else:
            lin2 = self._zeros_k
        if not self._constant_cost:
            self._cost_eval.UpdateCoefficients(Q2, lin2, 0.0,
                                                      is_convex=True)
        ub_model = self._ub_offset - c_rows
        if self._load is not None:
            # Before the model's rows: it drops the redundant ones.
            self._load.update(BC_loc, load_offset, A_model, ub_model)
        self._lin_eval.UpdateCoefficients(A_model, self._lb, ub_model)
        for lorentz, (A_cone, b_cone) in zip(self._lorentz_evals, cones):
            # z = [mu f_z, f_x, f_y] in the Lorentz cone.
            lorentz.UpdateCoefficients(A_cone, b_cone)
        start = time.perf_counter()
        try:
            self.solver.Solve(self.prog, None, self._options, self._result)
            ok = self._result.is_success()
        except RuntimeError:
            ok = False
        elapsed = time.perf_counter() - start
        if ok:
            # _u are the program's first decision variables, in order
            # (the load case's slack, if any, comes after them).
            z = self._result.get_x_val()[:k]
            u = basis.dot(z) if self._reduced > 0 else z
            ok = math.isfinite(float(u.sum()))          # no NaN or inf
        if ok:
            self._last = u
            local = B_loc.dot(z) + c_loc
        else:
            self.failures += 1
            local = T.dot(model(self._last))
        return QpSolution(u1c=self._last.copy(), success=ok,
                          wrenches_local=local, solve_time_s=elapsed)


class _LoadCase:
    """The load case of `GraspQP` (its constraints on F + offset with its
    own limits, relaxed by the slack): rows S_L [B_loc, c_loc + T offset]
    and -s; without an offset
    (None or not finite) the offset is zero: the model's wrenches at the
    load limits (implied by the first case's when they are looser)."""

    def __init__(self, qp: GraspQP, limits: list, facets: int):
        k, npad = qp._num_vars, len(limits)
        rows = [_pad_rows(lim, qp._pyramid, facets) for lim in limits]
        self._m = m = sum(r.shape[0] for r in rows)
        sel = np.zeros((m, 6 * npad))
        self._ub_offset = np.zeros(m)
        r0 = 0
        for i, (r, lim) in enumerate(zip(rows, limits)):
            sel[r0:r0 + r.shape[0], 6 * i:6 * i + 6] = r
            self._ub_offset[r0] = -lim.f_min
            self._ub_offset[r0 + 1] = (lim.f_max if math.isfinite(lim.f_max)
                                       else 1e9)
            r0 += r.shape[0]
        cones = []
        if not qp._pyramid:
            for i, lim in enumerate(limits):
                L = np.zeros((3, 6 * npad))
                L[0, 6 * i + 5] = lim.mu
                L[1, 6 * i + 3] = 1.0
                L[2, 6 * i + 4] = 1.0
                cones.append(L)
        self._sel = np.vstack([sel, *cones])
        self._T = qp._T
        self._lb = np.full(m, -np.inf)
        slack = qp.prog.NewContinuousVariables(1, "load_slack")
        qp.prog.AddBoundingBoxConstraint(0.0, np.inf, slack)
        qp.prog.AddLinearCost([LOAD_SLACK_COST], 0.0, slack)
        xs = np.concatenate([qp._u, slack])
        # Each row relaxed by s: A u - s <= ub; each cone's mu f_z + s;
        # except f_z <= f_max (the load case's f_z is the observed squeeze:
        # the box's limit holds for it, not only for the model's).
        self._A = np.zeros((m, k + 1))
        self._A[:, k] = -1.0
        r0 = 0
        for r in rows:
            self._A[r0 + 1, k] = 0.0
            r0 += r.shape[0]
        self._AL = np.zeros((3, k + 1))
        self._AL[0, k] = 1.0
        # The rows with the model's coefficients and bound (module doc of
        # `update`), and those of them without the slack.
        self._same = np.all(sel == qp._rows_all, axis=1) & (
            self._ub_offset == qp._ub_offset)
        self._all_same = bool(self._same.all())
        self._same_unrelaxed = self._same & (self._A[:, k] == 0.0)
        self._lin = qp.prog.AddLinearConstraint(
            self._A, self._lb, np.full(m, 1e9), xs)
        self._lorentz = [qp.prog.AddLorentzConeConstraint(
            self._AL, np.array([1.0, 0.0, 0.0]), xs) for _ in cones]
        self._lin_eval = self._lin.evaluator()
        self._lorentz_evals = [c.evaluator() for c in self._lorentz]
        self._k = k
        self._BC = np.zeros((6 * npad, k + 1))
        # S = sel [B_loc, c_loc + T offset] into one buffer, and its views
        # (made once): the rows' A and c, each cone's A and b.
        self._S = S = np.zeros((self._sel.shape[0], k + 1))
        self._S_rows, self._S_c = S[:m, :k], S[:m, k]
        self._S_cones = [(S[r:r + 3, :k], S[r:r + 3, k])
                         for r in range(m, S.shape[0], 3)]

    def update(self, BC_loc: np.ndarray, offset, A_model: np.ndarray,
               ub_model: np.ndarray) -> None:
        """The load case's coefficients from the model's local wrenches
        [B_loc, c_loc] and the offset; the rows that cannot be active are
        dropped (bound +inf: not passed to the solver), here and in the
        model's rows (A_model u <= ub_model, ub_model updated in place).
        Where a load row has the model row's coefficients (`_same`: all
        but the friction rows of a pyramid with its own mu): a relaxed row
        A u - s <= ub_L with ub_L >= ub_model is implied by the model's
        (s >= 0); of an unrelaxed pair (f_max), the looser is implied by
        the tighter.  The feasible set, hence the solution, is unchanged."""
        k = self._k
        BC = self._BC
        BC[:] = BC_loc
        if offset is not None:
            offset = np.asarray(offset, dtype=float)
            if math.isfinite(float(offset.sum())):
                BC[:, k] += self._T.dot(offset)
        np.dot(self._sel, BC, out=self._S)
        A, AL = self._A, self._AL
        # The same rows with the model's coefficients (equal up to rounding
        # of the two products), so that the implication is exact.
        ub = self._ub_offset - self._S_c
        looser = ub >= ub_model
        if self._all_same:                     # the cone: no pyramid row
            A[:, :k] = A_model
            ub[looser] = np.inf
        else:
            same = self._same
            A[:, :k] = self._S_rows
            A[same, :k] = A_model[same]
            ub[same & looser] = np.inf
        ub_model[self._same_unrelaxed & ~looser] = np.inf
        self._lin_eval.UpdateCoefficients(A, self._lb, ub)
        for lorentz, (A_cone, b_cone) in zip(self._lorentz_evals,
                                             self._S_cones):
            AL[:, :k] = A_cone
            lorentz.UpdateCoefficients(AL, b_cone)
