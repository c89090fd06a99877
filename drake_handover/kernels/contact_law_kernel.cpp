// The contact controller's per-step law (control/contact_law.py's
// contact_law, eqs. (19)-(26) and the predicted pad wrenches) as one
// compiled call: the same quantities and the same factorisations
// (Householder QR with LAPACK's signs, the upper-triangular inverse, LU with
// partial pivoting, Cholesky) as loops over the 6 x 6 .. 14 x 14 operands.
// The two-pad layout [G^T | G^+ | Z] comes from Python (its one copy,
// contact_law._TWO_PAD_LAYOUT), as a template and a scatter.
// Built by pip from this file (setup.py); the wrapper and its doc:
// kernels/contact_law_kernel.py.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <vector>

namespace py = pybind11;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Index = py::array_t<long long, py::array::c_style | py::array::forcecast>;

namespace {

Array empty(std::vector<py::ssize_t> shape) { return Array(shape); }

Array zeros(std::vector<py::ssize_t> shape) {
  Array a(shape);
  std::fill(a.mutable_data(), a.mutable_data() + a.size(), 0.0);
  return a;
}

const double* in(const Array& a, py::ssize_t size, const char* name) {
  if (a.size() != size) {
    throw py::value_error(std::string("contact_law_kernel: ") + name +
                          " has the wrong size");
  }
  return a.data();
}

py::tuple contact_law(const Array& M_, const Array& H_, const Array& Jb_,
                      const Array& Jdv_, const Array& r_, const Array& I_,
                      double mass, const Array& v_, const Array& post_,
                      const Array& vd_, const Array& ad_, const Array& xe_,
                      const Array& K_, const Array& D_, const Array& dint_,
                      const Array& tmpl_, const Index& pos_,
                      const Index& src_, double g_z) {
  const py::ssize_t n = M_.shape(0);
  const double* M = in(M_, n * n, "M");
  const double* H = in(H_, n, "H");
  const double* Jb = in(Jb_, 12 * n, "J_blk");
  const double* Jdv = in(Jdv_, 12, "Jdot_v");
  const double* r = in(r_, 3, "r");
  const double* Iw = in(I_, 9, "inertia_W");
  const double* v = in(v_, n, "v");
  const double* post = in(post_, n, "posture");
  const double* vd = in(vd_, 3, "v_d");
  const double* ad = in(ad_, 3, "a_d");
  const double* xe = in(xe_, 6, "x_err");
  const double* K = in(K_, 36, "K");
  const double* D = in(D_, 36, "D");
  const double* dint = in(dint_, 12, "internal_damping");
  const double* tmpl = in(tmpl_, 12 * 18, "template");
  const long long* pos = pos_.data();
  const long long* src = src_.data();
  const py::ssize_t npos = pos_.size();

  // Outputs.
  Array u1u_ = empty({n}), P_ = empty({n, n}), Q_ = zeros({n, 6}),
        B_ = empty({12, n}), c_ = empty({12}), Bred_ = empty({12, 6}),
        tdamp_ = empty({n}), J_ = zeros({6, n});
  double* u1u = u1u_.mutable_data();
  double* P = P_.mutable_data();
  double* Q = Q_.mutable_data();
  double* B = B_.mutable_data();
  double* c = c_.mutable_data();
  double* Bred = Bred_.mutable_data();
  double* tdamp = tdamp_.mutable_data();
  double* J = J_.mutable_data();
  auto fail = [&](int code) {
    return py::make_tuple(py::none(), code);
  };

  // [G^T | G^+ | Z] (12 x 18); G^+ is X[:, 6:12], Z is X[:, 12:].
  double X[12 * 18];
  {
    const double x = r[0], y = r[1], z = r[2];
    const double h = 0.5 / (1.0 + x * x + y * y + z * z);
    double w[30] = {x, y, z, h * (1.0 + x * x), h * x * y, h * x * z,
                    h * (1.0 + y * y), h * y * z, h * (1.0 + z * z), h * x,
                    h * y, h * z, 2.0 * x, 2.0 * y, 2.0 * z};
    for (int i = 0; i < 15; ++i) w[15 + i] = -w[i];
    for (int i = 0; i < 12 * 18; ++i) X[i] = tmpl[i];
    for (py::ssize_t i = 0; i < npos; ++i) X[pos[i]] = w[src[i]];
  }
#define XX(k, j) X[(k) * 18 + (j)]
  // J = (G^+)^T blkdiag(J) (6 x n), Jdot_o = (G^+)^T Jdot_v.
  double Jdo[6] = {0, 0, 0, 0, 0, 0};
  for (int a = 0; a < 6; ++a) {
    for (int k = 0; k < 12; ++k) {
      const double gp = XX(k, 6 + a);
      if (gp != 0.0) {
        Jdo[a] += gp * Jdv[k];
        for (py::ssize_t j = 0; j < n; ++j) J[a * n + j] += gp * Jb[k * n + j];
      }
    }
  }
  // M_o = blkdiag(inertia_W, m I); MoJ = M_o J; b_o = M_o Jdot_o - m g.
  std::vector<double> MoJ(6 * n, 0.0);
  double bo[6] = {0, 0, 0, 0, 0, 0};
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      const double iab = Iw[a * 3 + b];
      bo[a] += iab * Jdo[b];
      for (py::ssize_t j = 0; j < n; ++j) MoJ[a * n + j] += iab * J[b * n + j];
    }
  }
  for (int a = 3; a < 6; ++a) {
    bo[a] = mass * Jdo[a];
    for (py::ssize_t j = 0; j < n; ++j) MoJ[a * n + j] = mass * J[a * n + j];
  }
  bo[5] -= mass * g_z;
  // M_aug = M + J^T MoJ, H_aug = H + J^T b_o.
  std::vector<double> Ma(M, M + n * n), Ha(H, H + n);
  for (py::ssize_t i = 0; i < n; ++i) {
    for (int a = 0; a < 6; ++a) {
      const double jai = J[a * n + i];
      Ha[i] += jai * bo[a];
      for (py::ssize_t j = 0; j < n; ++j) Ma[i * n + j] += jai * MoJ[a * n + j];
    }
  }
  // A^T = (Z^T blkdiag(J))^T (n x 6) = Q R (LAPACK's dgeqr2, dorg2r:
  // beta = -sign(alpha) |x|).
  std::vector<double> QR(n * 6);
  for (py::ssize_t i = 0; i < n; ++i) {
    for (int a = 0; a < 6; ++a) {
      double s = 0.0;
      for (int k = 0; k < 12; ++k) s += XX(k, 12 + a) * Jb[k * n + i];
      QR[i * 6 + a] = s;
    }
  }
  double taus[6];
  for (int col = 0; col < 6; ++col) {
    const double alpha = QR[col * 6 + col];
    double xnorm = 0.0;
    for (py::ssize_t i = col + 1; i < n; ++i)
      xnorm += QR[i * 6 + col] * QR[i * 6 + col];
    xnorm = std::sqrt(xnorm);
    if (xnorm == 0.0) {
      taus[col] = 0.0;
      continue;
    }
    const double beta = -std::copysign(std::hypot(alpha, xnorm), alpha);
    taus[col] = (beta - alpha) / beta;
    const double scale = 1.0 / (alpha - beta);
    for (py::ssize_t i = col + 1; i < n; ++i) QR[i * 6 + col] *= scale;
    QR[col * 6 + col] = beta;
    for (int j = col + 1; j < 6; ++j) {
      double s = QR[col * 6 + j];
      for (py::ssize_t i = col + 1; i < n; ++i)
        s += QR[i * 6 + col] * QR[i * 6 + j];
      s *= taus[col];
      QR[col * 6 + j] -= s;
      for (py::ssize_t i = col + 1; i < n; ++i)
        QR[i * 6 + j] -= s * QR[i * 6 + col];
    }
  }
  for (int col = 0; col < 6; ++col)
    if (QR[col * 6 + col] == 0.0) return fail(1);
  // R^-1 (upper triangular).
  double Ri[36] = {0};
  for (int j = 0; j < 6; ++j) {
    Ri[j * 6 + j] = 1.0 / QR[j * 6 + j];
    for (int i = j - 1; i >= 0; --i) {
      double s = 0.0;
      for (int k = i + 1; k <= j; ++k) s += QR[i * 6 + k] * Ri[k * 6 + j];
      Ri[i * 6 + j] = -s / QR[i * 6 + i];
    }
  }
  // Q (n x 6) from the reflectors, last first.
  for (int i = 0; i < 6; ++i) Q[i * 6 + i] = 1.0;
  for (int col = 5; col >= 0; --col) {
    const double t = taus[col];
    for (int j = col; j < 6; ++j) {
      double s = Q[col * 6 + j];
      for (py::ssize_t i = col + 1; i < n; ++i)
        s += QR[i * 6 + col] * Q[i * 6 + j];
      s *= t;
      Q[col * 6 + j] -= s;
      for (py::ssize_t i = col + 1; i < n; ++i)
        Q[i * 6 + j] -= s * QR[i * 6 + col];
    }
  }
  // QQt = Q Q^T (exactly symmetric), P = I - QQt.
  std::vector<double> QQt(n * n);
  for (py::ssize_t i = 0; i < n; ++i) {
    for (py::ssize_t j = i; j < n; ++j) {
      double s = 0.0;
      for (int a = 0; a < 6; ++a) s += Q[i * 6 + a] * Q[j * 6 + a];
      QQt[i * n + j] = s;
      QQt[j * n + i] = s;
    }
  }
  for (py::ssize_t i = 0; i < n * n; ++i) P[i] = -QQt[i];
  for (py::ssize_t i = 0; i < n; ++i) P[i * n + i] += 1.0;
  // B_reduced = Z R^-1 (12 x 6); B = B_reduced Q^T (12 x n).
  for (int k = 0; k < 12; ++k) {
    for (int b = 0; b < 6; ++b) {
      double s = 0.0;
      for (int a = 0; a <= b; ++a) s += XX(k, 12 + a) * Ri[a * 6 + b];
      Bred[k * 6 + b] = s;
    }
  }
  for (int k = 0; k < 12; ++k) {
    for (py::ssize_t j = 0; j < n; ++j) {
      double s = 0.0;
      for (int a = 0; a < 6; ++a) s += Bred[k * 6 + a] * Q[j * 6 + a];
      B[k * n + j] = s;
    }
  }
  // MinvP = (P M_aug + QQt)^-1 P: LU with partial pivoting.
  std::vector<double> LU(QQt), Mp(P, P + n * n);
  for (py::ssize_t i = 0; i < n; ++i) {
    for (py::ssize_t k = 0; k < n; ++k) {
      const double pik = P[i * n + k];
      if (pik != 0.0)
        for (py::ssize_t j = 0; j < n; ++j) LU[i * n + j] += pik * Ma[k * n + j];
    }
  }
  for (py::ssize_t col = 0; col < n; ++col) {
    py::ssize_t p = col;
    double big = std::fabs(LU[col * n + col]);
    for (py::ssize_t i = col + 1; i < n; ++i) {
      if (std::fabs(LU[i * n + col]) > big) {
        big = std::fabs(LU[i * n + col]);
        p = i;
      }
    }
    if (big == 0.0) return fail(2);
    if (p != col) {
      for (py::ssize_t j = 0; j < n; ++j) {
        std::swap(LU[col * n + j], LU[p * n + j]);
        std::swap(Mp[col * n + j], Mp[p * n + j]);
      }
    }
    const double inv = 1.0 / LU[col * n + col];
    for (py::ssize_t i = col + 1; i < n; ++i) {
      const double f = LU[i * n + col] * inv;
      if (f != 0.0) {
        for (py::ssize_t j = col + 1; j < n; ++j) LU[i * n + j] -= f * LU[col * n + j];
        for (py::ssize_t j = 0; j < n; ++j) Mp[i * n + j] -= f * Mp[col * n + j];
      }
    }
  }
  for (py::ssize_t col = n - 1; col >= 0; --col) {
    for (py::ssize_t j = 0; j < n; ++j) {
      double s = Mp[col * n + j];
      for (py::ssize_t k = col + 1; k < n; ++k) s -= LU[col * n + k] * Mp[k * n + j];
      Mp[col * n + j] = s / LU[col * n + col];
    }
  }
  // JMinvP = J MinvP (6 x n); Jbv = blkdiag(J) v; xd_err.
  std::vector<double> JMp(6 * n, 0.0);
  for (int a = 0; a < 6; ++a) {
    for (py::ssize_t k = 0; k < n; ++k) {
      const double jak = J[a * n + k];
      for (py::ssize_t j = 0; j < n; ++j) JMp[a * n + j] += jak * Mp[k * n + j];
    }
  }
  double Jbv[12];
  for (int k = 0; k < 12; ++k) {
    double s = 0.0;
    for (py::ssize_t j = 0; j < n; ++j) s += Jb[k * n + j] * v[j];
    Jbv[k] = s;
  }
  double xd[6];
  for (int a = 0; a < 6; ++a) {
    double s = 0.0;
    for (int k = 0; k < 12; ++k) s += XX(k, 6 + a) * Jbv[k];
    xd[a] = s;
  }
  for (int a = 0; a < 3; ++a) xd[3 + a] -= vd[a];
  // inner = JMinvP posture - Jdot_o (+ a_d); Lambda_c inner by Cholesky
  // of JMinvP J^T (its upper triangle).
  double inner[6];
  for (int a = 0; a < 6; ++a) {
    double s = 0.0;
    for (py::ssize_t j = 0; j < n; ++j) s += JMp[a * n + j] * post[j];
    inner[a] = s - Jdo[a];
  }
  for (int a = 0; a < 3; ++a) inner[3 + a] += ad[a];
  double L[36] = {0}, U[36] = {0};
  for (int a = 0; a < 6; ++a) {
    for (int b = a; b < 6; ++b) {
      double s = 0.0;
      for (py::ssize_t j = 0; j < n; ++j) s += JMp[a * n + j] * J[b * n + j];
      L[a * 6 + b] = s;
    }
  }
  for (int j = 0; j < 6; ++j) {
    double s = L[j * 6 + j];
    for (int k = 0; k < j; ++k) s -= U[k * 6 + j] * U[k * 6 + j];
    if (!(s > 0.0)) return fail(3);
    U[j * 6 + j] = std::sqrt(s);
    for (int i = j + 1; i < 6; ++i) {
      double t = L[j * 6 + i];
      for (int k = 0; k < j; ++k) t -= U[k * 6 + j] * U[k * 6 + i];
      U[j * 6 + i] = t / U[j * 6 + j];
    }
  }
  for (int i = 0; i < 6; ++i) {
    double s = inner[i];
    for (int k = 0; k < i; ++k) s -= U[k * 6 + i] * inner[k];
    inner[i] = s / U[i * 6 + i];
  }
  for (int i = 5; i >= 0; --i) {
    double s = inner[i];
    for (int k = i + 1; k < 6; ++k) s -= U[i * 6 + k] * inner[k];
    inner[i] = s / U[i * 6 + i];
  }
  // u1u = J^T (L_inner - D xd_err - K x_err) + (H_aug - posture).
  double f[6];
  for (int a = 0; a < 6; ++a) {
    double s = inner[a];
    for (int b = 0; b < 6; ++b) s -= D[a * 6 + b] * xd[b] + K[a * 6 + b] * xe[b];
    f[a] = s;
  }
  for (py::ssize_t i = 0; i < n; ++i) {
    double s = 0.0;
    for (int a = 0; a < 6; ++a) s += J[a * n + i] * f[a];
    u1u[i] = s + (Ha[i] - post[i]);
  }
  // qdd = MinvP (u1u - H_aug); c = G^+ (MoJ qdd + b_o) - B (M_aug qdd +
  // H_aug).
  std::vector<double> e(n), qdd(n), tq(n);
  for (py::ssize_t i = 0; i < n; ++i) e[i] = u1u[i] - Ha[i];
  for (py::ssize_t i = 0; i < n; ++i) {
    double s = 0.0;
    for (py::ssize_t j = 0; j < n; ++j) s += Mp[i * n + j] * e[j];
    qdd[i] = s;
  }
  double ao[6];
  for (int a = 0; a < 6; ++a) {
    double s = bo[a];
    for (py::ssize_t j = 0; j < n; ++j) s += MoJ[a * n + j] * qdd[j];
    ao[a] = s;
  }
  for (py::ssize_t i = 0; i < n; ++i) {
    double s = Ha[i];
    for (py::ssize_t j = 0; j < n; ++j) s += Ma[i * n + j] * qdd[j];
    tq[i] = s;
  }
  for (int k = 0; k < 12; ++k) {
    double s = 0.0;
    for (int a = 0; a < 6; ++a) s += XX(k, 6 + a) * ao[a];
    for (py::ssize_t j = 0; j < n; ++j) s -= B[k * n + j] * tq[j];
    c[k] = s;
  }
  // W_d = G^+ G y - y, y = D_int blkdiag(J) v; tau_damp = blkdiag(J)^T W_d.
  double yv[12], Gy[6], Wd[12];
  for (int k = 0; k < 12; ++k) yv[k] = dint[k] * Jbv[k];
  for (int a = 0; a < 6; ++a) {
    double s = 0.0;
    for (int k = 0; k < 12; ++k) s += XX(k, a) * yv[k];
    Gy[a] = s;
  }
  for (int k = 0; k < 12; ++k) {
    double s = 0.0;
    for (int a = 0; a < 6; ++a) s += XX(k, 6 + a) * Gy[a];
    Wd[k] = s - yv[k];
  }
  for (py::ssize_t j = 0; j < n; ++j) {
    double s = 0.0;
    for (int k = 0; k < 12; ++k) s += Jb[k * n + j] * Wd[k];
    tdamp[j] = s;
  }
#undef XX
  return py::make_tuple(
      py::make_tuple(u1u_, P_, Q_, B_, c_, Bred_, tdamp_, J_), 0);
}

}  // namespace

PYBIND11_MODULE(_contact_law_kernel, m) {
  m.doc() = "The contact law of control/contact_law.py as one compiled call "
            "(see kernels/contact_law_kernel.py).";
  m.def("contact_law", &contact_law);
}
