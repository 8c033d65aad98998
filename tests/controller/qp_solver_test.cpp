// Tests of the Goldfarb-Idnani dense QP solver (controller/qp_solver.hpp): KKT conditions on
// generated problems, agreement with Ipopt as an independent solver, degenerate and infeasible
// problems, error statuses, re-use of one solver object, and the no-allocation promise.

#include "wardfleet/controller/qp_solver.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

// Ipopt is only the reference solver of these tests; its C header is kept out of our warnings.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <IpStdCInterface.h>
#pragma GCC diagnostic pop

// ---------------------------------------------------------------------------------------------
// Allocation counter. The solver promises no heap allocation in SetHessian / SetConstraints /
// Solve; Eigen allocates through malloc, so malloc itself is interposed (forwarding to glibc's
// __libc_malloc) and counts while a test arms it. Sanitizers replace malloc themselves, so the
// counter (and its test) is compiled out under them.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define WARDFLEET_QP_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
#define WARDFLEET_QP_COUNT_MALLOC 0
#endif
#endif
#if !defined(WARDFLEET_QP_COUNT_MALLOC) && defined(__GLIBC__)
#define WARDFLEET_QP_COUNT_MALLOC 1
#endif
#if !defined(WARDFLEET_QP_COUNT_MALLOC)
#define WARDFLEET_QP_COUNT_MALLOC 0
#endif

#if WARDFLEET_QP_COUNT_MALLOC
namespace {
std::atomic<bool> g_count_mallocs{false};
std::atomic<long> g_mallocs{0};
}  // namespace
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* malloc(std::size_t size) noexcept {
  if (g_count_mallocs.load(std::memory_order_relaxed)) {
    g_mallocs.fetch_add(1, std::memory_order_relaxed);
  }
  return __libc_malloc(size);
}
#endif

namespace wardfleet::controller {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Qp {
  MatrixXd H;
  VectorXd g;
  MatrixXd A;
  VectorXd lbA, ubA, lb, ub;
  int n() const { return static_cast<int>(H.rows()); }
  int m() const { return static_cast<int>(A.rows()); }
};

struct Result {
  QpInfo info;
  VectorXd x, y;
};

Result SolveWith(DenseQpSolver& solver, const Qp& p) {
  Result r;
  if (!solver.SetHessian(p.H)) {
    r.info = solver.Solve(p.g, &r.x, &r.y);
    return r;
  }
  solver.SetConstraints(p.A, p.lbA, p.ubA, p.lb, p.ub);
  r.info = solver.Solve(p.g, &r.x, &r.y);
  return r;
}

Result SolveFresh(const Qp& p, QpSolverSettings settings = {}) {
  DenseQpSolver solver(p.n(), p.m(), settings);
  return SolveWith(solver, p);
}

// ---------------------------------------------------------------------------------------------
// Problem generators (all driven by std::mt19937 with fixed seeds).

double Uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

MatrixXd RandomMatrix(std::mt19937& rng, int rows, int cols) {
  std::normal_distribution<double> normal;
  MatrixXd M(rows, cols);
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) M(i, j) = normal(rng);
  }
  return M;
}

VectorXd RandomVector(std::mt19937& rng, int size, double lo, double hi) {
  VectorXd v(size);
  for (int i = 0; i < size; ++i) v[i] = Uniform(rng, lo, hi);
  return v;
}

MatrixXd RandomSpd(std::mt19937& rng, int n) {
  const MatrixXd M = RandomMatrix(rng, n, n);
  return M * M.transpose() / n + Uniform(rng, 0.05, 1.0) * MatrixXd::Identity(n, n);
}

struct RandomOptions {
  double equality_fraction = 0.0;  // rows made equalities
  double fixed_fraction = 0.0;     // variables with lb == ub
  double push = 1.0;               // size of the unconstrained minimum relative to the box
};

// A feasible problem by construction: the rows and bounds are placed around a point xf.
Qp RandomQp(std::mt19937& rng, int n, int m, const RandomOptions& options) {
  Qp p;
  p.H = RandomSpd(rng, n);
  const VectorXd xf = RandomVector(rng, n, -1.0, 1.0);
  p.A = RandomMatrix(rng, m, n);
  const VectorXd v = p.A * xf;
  p.lbA.resize(m);
  p.ubA.resize(m);
  for (int i = 0; i < m; ++i) {
    const double kind = Uniform(rng, 0.0, 1.0);
    const double lo = v[i] - Uniform(rng, 0.0, 2.0);
    const double hi = v[i] + Uniform(rng, 0.0, 2.0);
    if (Uniform(rng, 0.0, 1.0) < options.equality_fraction) {
      p.lbA[i] = p.ubA[i] = v[i];
    } else if (kind < 0.4) {
      p.lbA[i] = lo;
      p.ubA[i] = hi;
    } else if (kind < 0.65) {
      p.lbA[i] = lo;
      p.ubA[i] = kInf;
    } else if (kind < 0.9) {
      p.lbA[i] = -kInf;
      p.ubA[i] = hi;
    } else {
      p.lbA[i] = -kInf;
      p.ubA[i] = kInf;
    }
  }
  p.lb.resize(n);
  p.ub.resize(n);
  for (int j = 0; j < n; ++j) {
    if (Uniform(rng, 0.0, 1.0) < options.fixed_fraction) {
      p.lb[j] = p.ub[j] = xf[j];
      continue;
    }
    p.lb[j] = Uniform(rng, 0.0, 1.0) < 0.2 ? -kInf : xf[j] - Uniform(rng, 0.0, 1.5);
    p.ub[j] = Uniform(rng, 0.0, 1.0) < 0.2 ? kInf : xf[j] + Uniform(rng, 0.0, 1.5);
  }
  const VectorXd target = RandomVector(rng, n, -options.push, options.push) * 3.0;
  p.g = -p.H * target;
  return p;
}

// The condensed QP of a linear MPC like the controller's: 5 states (X, Y, theta, v_f, v_r), 4
// inputs (wheel accelerations, steering angles), horizon 10, so 40 variables. Rows: wheel speed
// limits (20), input rate limits (40), a position box (20) and planes_per_step half-planes per step
// (walls and obstacles), 80 + 10 * planes_per_step rows in all. Zero input is feasible by
// construction, and the reference asks for more speed and a turn, so speed limits and walls become
// active.
Qp MpcQp(std::mt19937& rng, int planes_per_step) {
  constexpr int nx = 5, nu = 4, N = 10, n = nu * N;
  constexpr double Ts = 0.1, wheelbase = 0.6;
  const double theta0 = Uniform(rng, -std::numbers::pi, std::numbers::pi);
  const double v0 = Uniform(rng, 0.3, 1.1);
  const double c = std::cos(theta0), s = std::sin(theta0);
  MatrixXd Ad = MatrixXd::Identity(nx, nx);
  Ad(0, 2) = -Ts * v0 * s;
  Ad(1, 2) = Ts * v0 * c;
  Ad(0, 3) = Ad(0, 4) = 0.5 * Ts * c;
  Ad(1, 3) = Ad(1, 4) = 0.5 * Ts * s;
  MatrixXd Bd = MatrixXd::Zero(nx, nu);
  Bd(3, 0) = Ts;
  Bd(4, 1) = Ts;
  Bd(2, 2) = Ts * v0 / wheelbase;
  Bd(2, 3) = -Ts * v0 / wheelbase;
  Bd(0, 2) = Bd(0, 3) = -0.25 * Ts * v0 * s;
  Bd(1, 2) = Bd(1, 3) = 0.25 * Ts * v0 * c;
  VectorXd x0(nx);
  x0 << 0.0, 0.0, theta0, v0 + Uniform(rng, -0.05, 0.05), v0 + Uniform(rng, -0.05, 0.05);

  // X = Phi x0 + Gamma U.
  MatrixXd Phi(N * nx, nx), Gamma = MatrixXd::Zero(N * nx, n);
  MatrixXd Ak = Ad;
  for (int k = 0; k < N; ++k) {
    Phi.block(k * nx, 0, nx, nx) = Ak;
    Ak = Ad * Ak;
    for (int j = 0; j <= k; ++j) {
      MatrixXd Apow = MatrixXd::Identity(nx, nx);
      for (int i = 0; i < k - j; ++i) Apow = Ad * Apow;
      Gamma.block(k * nx, j * nu, nx, nu) = Apow * Bd;
    }
  }
  const VectorXd free_states = Phi * x0;  // the trajectory for U = 0

  const double v_ref = Uniform(rng, 0.9, 1.6);
  const double turn = Uniform(rng, -0.8, 0.8);
  VectorXd ref(N * nx);
  double heading = theta0, px = 0.0, py = 0.0;
  for (int k = 0; k < N; ++k) {
    heading += turn * Ts;
    px += v_ref * Ts * std::cos(heading);
    py += v_ref * Ts * std::sin(heading);
    ref.segment(k * nx, nx) << px, py, heading, v_ref, v_ref;
  }
  VectorXd q_diag(N * nx), r_diag(n), s_diag(n);
  for (int k = 0; k < N; ++k) {
    const double w = k == N - 1 ? 5.0 : 1.0;
    q_diag.segment(k * nx, nx) << 10.0 * w, 10.0 * w, 2.0 * w, 1.0 * w, 1.0 * w;
    r_diag.segment(k * nu, nu) << 0.1, 0.1, 0.5, 0.5;
    s_diag.segment(k * nu, nu) << 0.5, 0.5, 2.0, 2.0;
  }
  VectorXd u_prev(nu), du_max(nu), u_max(nu);
  du_max << 0.3, 0.3, 0.1, 0.1;
  u_max << 1.0, 1.0, 0.5, 0.5;
  for (int i = 0; i < nu; ++i) u_prev[i] = Uniform(rng, -0.5, 0.5) * du_max[i];
  // D U - e0 = input increments, e0 = [u_prev; 0].
  MatrixXd D = MatrixXd::Identity(n, n);
  for (int i = nu; i < n; ++i) D(i, i - nu) = -1.0;
  VectorXd e0 = VectorXd::Zero(n);
  e0.head(nu) = u_prev;

  Qp p;
  p.H = Gamma.transpose() * q_diag.asDiagonal() * Gamma;
  p.H.diagonal() += r_diag;
  p.H += D.transpose() * s_diag.asDiagonal() * D;
  p.g = Gamma.transpose() * (q_diag.asDiagonal() * (free_states - ref)) -
        D.transpose() * (s_diag.asDiagonal() * e0);
  p.lb = -u_max.replicate(N, 1);
  p.ub = u_max.replicate(N, 1);

  const int m = 80 + 10 * planes_per_step;
  p.A.setZero(m, n);
  p.lbA.resize(m);
  p.ubA.resize(m);
  int row = 0;
  for (int k = 0; k < N; ++k) {  // wheel speeds in [0, 1.2]
    for (int state = 3; state < 5; ++state, ++row) {
      p.A.row(row) = Gamma.row(k * nx + state);
      p.lbA[row] = 0.0 - free_states[k * nx + state];
      p.ubA[row] = 1.2 - free_states[k * nx + state];
    }
  }
  for (int i = 0; i < n; ++i, ++row) {  // rates
    p.A.row(row) = D.row(i);
    p.lbA[row] = -du_max[i % nu] + e0[i];
    p.ubA[row] = du_max[i % nu] + e0[i];
  }
  for (int k = 0; k < N; ++k) {  // position box, 5 m around the free trajectory
    for (int state = 0; state < 2; ++state, ++row) {
      p.A.row(row) = Gamma.row(k * nx + state);
      p.lbA[row] = -5.0;
      p.ubA[row] = 5.0;
    }
  }
  // Walls on the side the reference turns to, within 0-0.3 m of the free trajectory.
  const double wall_angle = theta0 + (turn >= 0.0 ? 0.5 : -0.5) * std::numbers::pi;
  for (int k = 0; k < N; ++k) {
    for (int j = 0; j < planes_per_step; ++j, ++row) {
      const double angle = wall_angle + Uniform(rng, -1.0, 1.0);
      const double nxp = std::cos(angle), nyp = std::sin(angle);
      p.A.row(row) = nxp * Gamma.row(k * nx) + nyp * Gamma.row(k * nx + 1);
      p.lbA[row] = -kInf;
      p.ubA[row] = Uniform(rng, 0.0, 0.3);
    }
  }
  return p;
}

// ---------------------------------------------------------------------------------------------
// KKT check, relative to the size of the terms involved.

::testing::AssertionResult CheckKkt(const Qp& p, const Result& r, double tol = 1e-6) {
  const int n = p.n(), m = p.m();
  if (r.info.status != QpStatus::kOptimal) {
    return ::testing::AssertionFailure() << "status " << ToString(r.info.status);
  }
  if (r.x.size() != n || r.y.size() != n + m || !r.x.allFinite() || !r.y.allFinite()) {
    return ::testing::AssertionFailure() << "bad output sizes or non-finite output";
  }
  const VectorXd Hx = p.H * r.x;
  const VectorXd Aty = m > 0 ? VectorXd(p.A.transpose() * r.y.tail(m)) : VectorXd::Zero(n);
  const VectorXd residual = Hx + p.g + r.y.head(n) + Aty;
  const double scale =
      1.0 + std::max({Hx.lpNorm<Eigen::Infinity>(), p.g.lpNorm<Eigen::Infinity>(),
                      r.y.head(n).lpNorm<Eigen::Infinity>(), Aty.lpNorm<Eigen::Infinity>()});
  if (residual.lpNorm<Eigen::Infinity>() > tol * scale) {
    return ::testing::AssertionFailure()
           << "stationarity residual " << residual.lpNorm<Eigen::Infinity>() << " (scale " << scale
           << ")";
  }
  const double y_scale = 1.0 + r.y.lpNorm<Eigen::Infinity>();
  for (int c = 0; c < n + m; ++c) {
    const double v = c < n ? r.x[c] : p.A.row(c - n).dot(r.x);
    const double lo = c < n ? p.lb[c] : p.lbA[c - n];
    const double hi = c < n ? p.ub[c] : p.ubA[c - n];
    const double row_scale =
        c < n ? 1.0 : p.A.row(c - n).lpNorm<1>() * std::max(1.0, r.x.lpNorm<Eigen::Infinity>());
    const double feas_tol = tol * (1.0 + row_scale);
    if (v < lo - feas_tol || v > hi + feas_tol) {
      return ::testing::AssertionFailure()
             << "constraint " << c << " violated: " << lo << " <= " << v << " <= " << hi;
    }
    const double yc = r.y[c];
    // Sign: y > 0 only at the upper side, y < 0 only at the lower side.
    if (yc > tol * y_scale && !(std::isfinite(hi) && std::abs(v - hi) <= feas_tol)) {
      return ::testing::AssertionFailure()
             << "constraint " << c << ": y = " << yc << " > 0 but value " << v << " is not at "
             << "its upper bound " << hi;
    }
    if (yc < -tol * y_scale && !(std::isfinite(lo) && std::abs(v - lo) <= feas_tol)) {
      return ::testing::AssertionFailure()
             << "constraint " << c << ": y = " << yc << " < 0 but value " << v << " is not at "
             << "its lower bound " << lo;
    }
    // Complementarity as a product, so that a small multiplier far from its bound also fails.
    const double gap = yc > 0.0 ? hi - v : (yc < 0.0 ? v - lo : 0.0);
    if (std::abs(yc) * std::abs(gap) > tol * scale * (1.0 + row_scale)) {
      return ::testing::AssertionFailure()
             << "constraint " << c
             << ": complementarity y * gap = " << std::abs(yc) * std::abs(gap);
    }
  }
  const double objective = 0.5 * r.x.dot(Hx) + p.g.dot(r.x);
  if (std::abs(objective - r.info.objective) > 1e-9 * (1.0 + std::abs(objective))) {
    return ::testing::AssertionFailure()
           << "info.objective " << r.info.objective << " != " << objective;
  }
  if (r.info.active_constraints > n) {
    return ::testing::AssertionFailure() << "more active constraints than variables";
  }
  return ::testing::AssertionSuccess();
}

// ---------------------------------------------------------------------------------------------
// Ipopt as the independent reference solver.

struct IpoptResult {
  int status = -1;
  VectorXd x;
  double objective = 0.0;
};

Bool IpEvalF(Index n, Number* x, Bool /*new_x*/, Number* obj, UserDataPtr data) {
  const Qp& p = *static_cast<const Qp*>(data);
  const Eigen::Map<const VectorXd> xv(x, n);
  *obj = 0.5 * xv.dot(p.H * xv) + p.g.dot(xv);
  return TRUE;
}

Bool IpEvalGradF(Index n, Number* x, Bool /*new_x*/, Number* grad, UserDataPtr data) {
  const Qp& p = *static_cast<const Qp*>(data);
  const Eigen::Map<const VectorXd> xv(x, n);
  Eigen::Map<VectorXd>(grad, n) = p.H * xv + p.g;
  return TRUE;
}

Bool IpEvalG(Index n, Number* x, Bool /*new_x*/, Index m, Number* g, UserDataPtr data) {
  const Qp& p = *static_cast<const Qp*>(data);
  if (m > 0) Eigen::Map<VectorXd>(g, m) = p.A * Eigen::Map<const VectorXd>(x, n);
  return TRUE;
}

Bool IpEvalJacG(Index n, Number* /*x*/, Bool /*new_x*/, Index m, Index /*nele_jac*/, Index* iRow,
                Index* jCol, Number* values, UserDataPtr data) {
  const Qp& p = *static_cast<const Qp*>(data);
  int k = 0;
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j, ++k) {
      if (values == nullptr) {
        iRow[k] = i;
        jCol[k] = j;
      } else {
        values[k] = p.A(i, j);
      }
    }
  }
  return TRUE;
}

Bool IpEvalH(Index n, Number* /*x*/, Bool /*new_x*/, Number obj_factor, Index /*m*/,
             Number* /*lambda*/, Bool /*new_lambda*/, Index /*nele_hess*/, Index* iRow, Index* jCol,
             Number* values, UserDataPtr data) {
  const Qp& p = *static_cast<const Qp*>(data);
  int k = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j, ++k) {
      if (values == nullptr) {
        iRow[k] = i;
        jCol[k] = j;
      } else {
        values[k] = obj_factor * p.H(i, j);
      }
    }
  }
  return TRUE;
}

IpoptResult SolveWithIpopt(const Qp& p) {
  const int n = p.n(), m = p.m();
  // Ipopt reads |bound| >= 1e19 as infinite.
  const auto finite_or_big = [](double v) { return std::isinf(v) ? (v > 0 ? 1e20 : -1e20) : v; };
  std::vector<Number> x_l(n), x_u(n), g_l(std::max(m, 1)), g_u(std::max(m, 1));
  for (int j = 0; j < n; ++j) {
    x_l[j] = finite_or_big(p.lb[j]);
    x_u[j] = finite_or_big(p.ub[j]);
  }
  for (int i = 0; i < m; ++i) {
    g_l[i] = finite_or_big(p.lbA[i]);
    g_u[i] = finite_or_big(p.ubA[i]);
  }
  IpoptProblem problem = CreateIpoptProblem(n, x_l.data(), x_u.data(), m, g_l.data(), g_u.data(),
                                            m * n, n * (n + 1) / 2, 0, &IpEvalF, &IpEvalG,
                                            &IpEvalGradF, &IpEvalJacG, &IpEvalH);
  IpoptResult result;
  if (problem == nullptr) return result;
  AddIpoptNumOption(problem, const_cast<char*>("tol"), 1e-10);
  AddIpoptIntOption(problem, const_cast<char*>("print_level"), 0);
  AddIpoptStrOption(problem, const_cast<char*>("sb"), const_cast<char*>("yes"));
  AddIpoptStrOption(problem, const_cast<char*>("hessian_constant"), const_cast<char*>("yes"));
  AddIpoptStrOption(problem, const_cast<char*>("jac_c_constant"), const_cast<char*>("yes"));
  AddIpoptStrOption(problem, const_cast<char*>("jac_d_constant"), const_cast<char*>("yes"));
  AddIpoptIntOption(problem, const_cast<char*>("max_iter"), 3000);
  // By default Ipopt relaxes every bound by 1e-8 (relative), which moves its objective by about
  // 1e-7 on these problems: solve the constraints as given so that the reference is sharp.
  AddIpoptNumOption(problem, const_cast<char*>("bound_relax_factor"), 0.0);
  // Start from the box centre (or 0), clipped into the bounds.
  std::vector<Number> x(n);
  for (int j = 0; j < n; ++j) {
    double start = 0.0;
    if (std::isfinite(p.lb[j]) && std::isfinite(p.ub[j])) start = 0.5 * (p.lb[j] + p.ub[j]);
    x[j] = std::clamp(start, p.lb[j], p.ub[j]);
  }
  Number objective = 0.0;
  const enum ApplicationReturnStatus status = IpoptSolve(
      problem, x.data(), nullptr, &objective, nullptr, nullptr, nullptr, const_cast<Qp*>(&p));
  FreeIpoptProblem(problem);
  result.status = static_cast<int>(status);
  result.x = Eigen::Map<VectorXd>(x.data(), n);
  result.objective = objective;
  return result;
}

bool IpoptConverged(const IpoptResult& r) {
  return r.status == Solve_Succeeded || r.status == Solved_To_Acceptable_Level;
}

::testing::AssertionResult AgreesWithIpopt(const Qp& p, const Result& ours) {
  const IpoptResult ip = SolveWithIpopt(p);
  if (!IpoptConverged(ip)) {
    return ::testing::AssertionFailure() << "Ipopt did not converge, status " << ip.status;
  }
  if (ours.info.status != QpStatus::kOptimal) {
    return ::testing::AssertionFailure() << "status " << ToString(ours.info.status);
  }
  const double f_tol = 1e-6 * std::max(1.0, std::abs(ip.objective));
  if (std::abs(ours.info.objective - ip.objective) > f_tol) {
    return ::testing::AssertionFailure()
           << "objective " << ours.info.objective << " vs Ipopt " << ip.objective;
  }
  const double x_err = (ours.x - ip.x).lpNorm<Eigen::Infinity>();
  if (x_err > 1e-4 * std::max(1.0, ip.x.lpNorm<Eigen::Infinity>())) {
    return ::testing::AssertionFailure() << "|x - x_ipopt|_inf = " << x_err;
  }
  return ::testing::AssertionSuccess();
}

// ---------------------------------------------------------------------------------------------
// Degenerate variants of a problem: extra rows that duplicate, combine or restate others.

void AppendRow(Qp* p, const VectorXd& a, double lo, double hi) {
  const int m = p->m();
  p->A.conservativeResize(m + 1, p->n());
  p->A.row(m) = a.transpose();
  p->lbA.conservativeResize(m + 1);
  p->ubA.conservativeResize(m + 1);
  p->lbA[m] = lo;
  p->ubA[m] = hi;
}

enum class Degeneracy { kDuplicateRows, kDependentRows, kRedundantBounds, kZeroRows, kEqualityDup };

// Adds degenerate rows that are active at the optimum of p (found with the given x).
Qp MakeDegenerate(const Qp& base, const VectorXd& x_opt, Degeneracy kind, std::mt19937& rng) {
  Qp p = base;
  const int n = p.n(), m = p.m();
  const VectorXd v = p.A * x_opt;
  const auto at_lower = [&](int i) { return std::abs(v[i] - p.lbA[i]) < 1e-7; };
  const auto at_upper = [&](int i) { return std::abs(v[i] - p.ubA[i]) < 1e-7; };
  switch (kind) {
    case Degeneracy::kDuplicateRows:
      for (int i = 0; i < m; ++i) {  // every active row twice, one scaled
        if (at_lower(i) || at_upper(i)) {
          AppendRow(&p, p.A.row(i).transpose(), p.lbA[i], p.ubA[i]);
          AppendRow(&p, 2.0 * p.A.row(i).transpose(), 2.0 * p.lbA[i], 2.0 * p.ubA[i]);
        }
      }
      break;
    case Degeneracy::kDependentRows: {
      // a_i + a_j >= lb_i + lb_j for pairs active at their lower side: implied, and active.
      std::vector<int> lower;
      for (int i = 0; i < m; ++i) {
        if (at_lower(i)) lower.push_back(i);
      }
      for (std::size_t k = 0; k + 1 < lower.size(); ++k) {
        const int i = lower[k], j = lower[k + 1];
        AppendRow(&p, (p.A.row(i) + p.A.row(j)).transpose(), p.lbA[i] + p.lbA[j], kInf);
      }
      // And a combination of all active rows, as an equality at its value at the optimum.
      VectorXd sum = VectorXd::Zero(n);
      double value = 0.0;
      for (int i = 0; i < m; ++i) {
        if (at_lower(i) || at_upper(i)) {
          const double w = Uniform(rng, 0.5, 1.5);
          sum += w * p.A.row(i).transpose();
          value += w * v[i];
        }
      }
      AppendRow(&p, sum, value, value);  // an equality the optimum satisfies
      break;
    }
    case Degeneracy::kRedundantBounds:
      // Rows restating every variable bound.
      for (int j = 0; j < n; ++j) {
        AppendRow(&p, VectorXd::Unit(n, j), p.lb[j], p.ub[j]);
      }
      break;
    case Degeneracy::kZeroRows:
      AppendRow(&p, VectorXd::Zero(n), -1.0, 1.0);
      AppendRow(&p, VectorXd::Zero(n), 0.0, kInf);
      AppendRow(&p, VectorXd::Zero(n), -kInf, 0.0);
      break;
    case Degeneracy::kEqualityDup:
      // The first active row becomes an equality, and is repeated as an inequality either side.
      for (int i = 0; i < m; ++i) {
        if (at_lower(i) || at_upper(i)) {
          p.lbA[i] = p.ubA[i] = v[i];
          AppendRow(&p, p.A.row(i).transpose(), -kInf, v[i]);
          AppendRow(&p, p.A.row(i).transpose(), v[i], kInf);
          break;
        }
      }
      break;
  }
  return p;
}

// =============================================================================================
// Small problems with known answers: the sign convention of the multipliers.

TEST(DenseQpSolverTest, KnownSolutionUpperRow) {
  // min 1/2 |x|^2 - x1 - x2  s.t.  x1 + x2 <= 1: x = (1/2, 1/2), y = +1/2 (upper side).
  DenseQpSolver solver(2, 1);
  ASSERT_TRUE(solver.SetHessian(MatrixXd::Identity(2, 2)));
  MatrixXd A(1, 2);
  A << 1.0, 1.0;
  solver.SetConstraints(A, VectorXd::Constant(1, -kInf), VectorXd::Constant(1, 1.0),
                        VectorXd::Constant(2, -kInf), VectorXd::Constant(2, kInf));
  VectorXd x, y;
  const QpInfo info = solver.Solve(VectorXd::Constant(2, -1.0), &x, &y);
  ASSERT_EQ(info.status, QpStatus::kOptimal);
  EXPECT_NEAR(x[0], 0.5, 1e-14);
  EXPECT_NEAR(x[1], 0.5, 1e-14);
  ASSERT_EQ(y.size(), 3);
  EXPECT_EQ(y[0], 0.0);
  EXPECT_EQ(y[1], 0.0);
  EXPECT_NEAR(y[2], 0.5, 1e-14);
  EXPECT_EQ(info.active_constraints, 1);
  EXPECT_EQ(info.iterations, 1);
  EXPECT_NEAR(info.objective, 0.25 - 1.0, 1e-14);
  EXPECT_EQ(solver.num_variables(), 2);
  EXPECT_EQ(solver.num_rows(), 1);
}

TEST(DenseQpSolverTest, KnownSolutionLowerBound) {
  // min 1/2 x^2 + 2 x  s.t.  x >= -1: x = -1, and x + 2 + y = 0 gives y = -1 (lower side).
  DenseQpSolver solver(1, 0);
  ASSERT_TRUE(solver.SetHessian(MatrixXd::Identity(1, 1)));
  solver.SetConstraints(MatrixXd(0, 1), VectorXd(0), VectorXd(0), VectorXd::Constant(1, -1.0),
                        VectorXd::Constant(1, 5.0));
  VectorXd x, y;
  const QpInfo info = solver.Solve(VectorXd::Constant(1, 2.0), &x, &y);
  ASSERT_EQ(info.status, QpStatus::kOptimal);
  EXPECT_NEAR(x[0], -1.0, 1e-15);
  EXPECT_NEAR(y[0], -1.0, 1e-15);
}

TEST(DenseQpSolverTest, UnconstrainedBeforeSetConstraints) {
  std::mt19937 rng(7);
  const MatrixXd H = RandomSpd(rng, 6);
  const VectorXd g = RandomVector(rng, 6, -1.0, 1.0);
  DenseQpSolver solver(6, 4);
  ASSERT_TRUE(solver.SetHessian(H));
  VectorXd x;
  const QpInfo info = solver.Solve(g, &x);
  ASSERT_EQ(info.status, QpStatus::kOptimal);
  EXPECT_LT((H * x + g).lpNorm<Eigen::Infinity>(), 1e-12);
  EXPECT_EQ(info.iterations, 0);
  EXPECT_EQ(solver.num_rows(), 0);
}

// =============================================================================================
// KKT conditions on 200 generated problems.

TEST(DenseQpSolverTest, KktOnMpcShapedProblems) {
  std::mt19937 rng(20240611);
  int max_active = 0, total_active = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int planes = 2 + trial % 7;  // 100 to 160 rows
    const Qp p = MpcQp(rng, planes);
    ASSERT_EQ(p.n(), 40);
    const Result r = SolveFresh(p);
    ASSERT_TRUE(CheckKkt(p, r)) << "trial " << trial;
    max_active = std::max(max_active, r.info.active_constraints);
    total_active += r.info.active_constraints;
  }
  // The family must exercise the active-set machinery, not just return -H^-1 g.
  EXPECT_GE(max_active, 8);
  EXPECT_GE(total_active, 60 * 3);
}

TEST(DenseQpSolverTest, KktOnSmallProblems) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 1 + trial % 8;
    const int m = trial % 13;
    const Qp p = RandomQp(rng, n, m, RandomOptions{});
    ASSERT_TRUE(CheckKkt(p, SolveFresh(p))) << "trial " << trial << " n " << n << " m " << m;
  }
}

TEST(DenseQpSolverTest, KktWithManyActiveConstraints) {
  std::mt19937 rng(12);
  int max_active = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 10 + trial % 11;
    RandomOptions options;
    options.push = 20.0;  // unconstrained minimum far outside the feasible set
    const Qp p = RandomQp(rng, n, 3 * n, options);
    const Result r = SolveFresh(p);
    ASSERT_TRUE(CheckKkt(p, r)) << "trial " << trial;
    max_active = std::max(max_active, r.info.active_constraints);
    if (trial % 10 == 0) {
      EXPECT_GE(r.info.active_constraints, n / 2) << "trial " << trial;
    }
  }
  EXPECT_GE(max_active, 15);
}

TEST(DenseQpSolverTest, KktWithEqualities) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 5 + trial % 16;
    RandomOptions options;
    options.equality_fraction = 0.15;
    options.fixed_fraction = 0.1;
    options.push = 5.0;
    const Qp p = RandomQp(rng, n, 2 * n, options);
    const Result r = SolveFresh(p);
    ASSERT_TRUE(CheckKkt(p, r)) << "trial " << trial;
    // Every equality (row or fixed variable) is satisfied tightly.
    for (int i = 0; i < p.m(); ++i) {
      if (p.lbA[i] == p.ubA[i]) {
        EXPECT_NEAR(p.A.row(i).dot(r.x), p.lbA[i], 1e-9);
      }
    }
    for (int j = 0; j < n; ++j) {
      if (p.lb[j] == p.ub[j]) {
        EXPECT_NEAR(r.x[j], p.lb[j], 1e-12);
      }
    }
  }
}

// =============================================================================================
// Against Ipopt.

TEST(DenseQpSolverTest, AgreesWithIpoptOnGeneratedProblems) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 20; ++trial) {
    RandomOptions options;
    options.push = trial % 2 == 0 ? 1.0 : 10.0;
    options.equality_fraction = trial % 4 == 3 ? 0.1 : 0.0;
    const int n = 3 + trial;
    const Qp p = RandomQp(rng, n, 2 * n, options);
    EXPECT_TRUE(AgreesWithIpopt(p, SolveFresh(p))) << "trial " << trial;
  }
  for (int trial = 0; trial < 10; ++trial) {
    const Qp p = MpcQp(rng, 2 + trial % 7);
    EXPECT_TRUE(AgreesWithIpopt(p, SolveFresh(p))) << "MPC trial " << trial;
  }
}

TEST(DenseQpSolverTest, AgreesWithIpoptOnDegenerateProblems) {
  std::mt19937 rng(22);
  const Degeneracy kinds[] = {Degeneracy::kDuplicateRows, Degeneracy::kDependentRows,
                              Degeneracy::kRedundantBounds, Degeneracy::kZeroRows,
                              Degeneracy::kEqualityDup};
  for (int trial = 0; trial < 20; ++trial) {
    RandomOptions options;
    options.push = 8.0;
    const int n = 4 + trial % 9;
    const Qp base = RandomQp(rng, n, 2 * n, options);
    const Result base_result = SolveFresh(base);
    ASSERT_EQ(base_result.info.status, QpStatus::kOptimal);
    const Degeneracy kind = kinds[trial % 5];
    const Qp p = MakeDegenerate(base, base_result.x, kind, rng);
    const Result r = SolveFresh(p);
    EXPECT_TRUE(CheckKkt(p, r)) << "trial " << trial << " kind " << static_cast<int>(kind);
    EXPECT_TRUE(AgreesWithIpopt(p, r)) << "trial " << trial << " kind " << static_cast<int>(kind);
    // The same minimiser as without the extra rows: they restate constraints already there, or
    // only cut away points other than the optimum.
    EXPECT_LT((r.x - base_result.x).lpNorm<Eigen::Infinity>(), 1e-8) << "trial " << trial;
  }
}

// =============================================================================================
// Degenerate problems checked on their own (KKT), including MPC-sized ones.

TEST(DenseQpSolverTest, DegenerateVariantsSatisfyKkt) {
  std::mt19937 rng(23);
  const Degeneracy kinds[] = {Degeneracy::kDuplicateRows, Degeneracy::kDependentRows,
                              Degeneracy::kRedundantBounds, Degeneracy::kZeroRows,
                              Degeneracy::kEqualityDup};
  for (int trial = 0; trial < 25; ++trial) {
    const Qp base = MpcQp(rng, 4);
    const Result base_result = SolveFresh(base);
    ASSERT_EQ(base_result.info.status, QpStatus::kOptimal);
    const Qp p = MakeDegenerate(base, base_result.x, kinds[trial % 5], rng);
    EXPECT_TRUE(CheckKkt(p, SolveFresh(p))) << "trial " << trial;
  }
}

TEST(DenseQpSolverTest, ZeroRowEqualityAndDuplicateEqualities) {
  // 0 = 0 as an equality row, x1 + x2 = 1 twice (once scaled), and x1 + x2 <= 1 and >= 1.
  DenseQpSolver solver(3, 6);
  ASSERT_TRUE(solver.SetHessian(MatrixXd::Identity(3, 3)));
  MatrixXd A(6, 3);
  A << 0, 0, 0,  //
      1, 1, 0,   //
      2, 2, 0,   //
      1, 1, 0,   //
      1, 1, 0,   //
      0, 0, 1;
  VectorXd lbA(6), ubA(6);
  lbA << 0, 1, 2, -kInf, 1, -kInf;
  ubA << 0, 1, 2, 1, kInf, -0.5;
  Qp p{MatrixXd::Identity(3, 3),     VectorXd::Constant(3, -3.0), A, lbA, ubA,
       VectorXd::Constant(3, -kInf), VectorXd::Constant(3, kInf)};
  const Result r = SolveWith(solver, p);
  ASSERT_TRUE(CheckKkt(p, r));
  EXPECT_NEAR(r.x[0], 0.5, 1e-12);
  EXPECT_NEAR(r.x[1], 0.5, 1e-12);
  EXPECT_NEAR(r.x[2], -0.5, 1e-12);
}

TEST(DenseQpSolverTest, ManyCopiesOfOneActiveRow) {
  // n + 5 copies of the same active row: more than n constraints at the optimum, none independent.
  const int n = 4;
  DenseQpSolver solver(n, n + 5);
  ASSERT_TRUE(solver.SetHessian(MatrixXd::Identity(n, n)));
  const MatrixXd A = MatrixXd::Ones(n + 5, n);
  Qp p{MatrixXd::Identity(n, n),
       VectorXd::Constant(n, -1.0),
       A,
       VectorXd::Constant(n + 5, -kInf),
       VectorXd::Constant(n + 5, 1.0),
       VectorXd::Constant(n, -kInf),
       VectorXd::Constant(n, kInf)};
  const Result r = SolveWith(solver, p);
  ASSERT_TRUE(CheckKkt(p, r));
  for (int j = 0; j < n; ++j) EXPECT_NEAR(r.x[j], 0.25, 1e-12);
  EXPECT_EQ(r.info.active_constraints, 1);
}

// =============================================================================================
// Infeasible problems.

Qp TwoVariableProblem(const MatrixXd& A, const VectorXd& lbA, const VectorXd& ubA) {
  return Qp{MatrixXd::Identity(2, 2),     VectorXd::Constant(2, 0.3), A, lbA, ubA,
            VectorXd::Constant(2, -kInf), VectorXd::Constant(2, kInf)};
}

void ExpectInfeasible(const Qp& p, const std::string& what) {
  const Result r = SolveFresh(p);
  EXPECT_EQ(r.info.status, QpStatus::kInfeasible) << what;
  EXPECT_EQ(r.x.size(), p.n()) << what;
  EXPECT_TRUE(r.x.allFinite()) << what;
  EXPECT_TRUE(r.y.allFinite()) << what;
  EXPECT_TRUE(std::isfinite(r.info.objective)) << what;
  // The last iterate is a minimiser over some of the constraints, so it stays of the size of the
  // data; a far-away x means a dependent constraint was "added" along a rounding-level direction.
  EXPECT_LT(r.x.lpNorm<Eigen::Infinity>(), 1e5) << what;
  // Likewise the multipliers: a dual step through a rounding-level entry of r would make them huge.
  EXPECT_LT(r.y.lpNorm<Eigen::Infinity>(), 1e8) << what;
}

TEST(DenseQpSolverTest, CrossedImpliedBoundsAreInfeasible) {
  MatrixXd A(2, 2);
  A << 1, 0, 1, 0;  // x1 >= 1 and x1 <= 0 through two rows
  VectorXd lbA(2), ubA(2);
  lbA << 1, -kInf;
  ubA << kInf, 0;
  ExpectInfeasible(TwoVariableProblem(A, lbA, ubA), "x1 >= 1, x1 <= 0");
  A << 2, 0, -1, 0;  // the same, scaled and with the second one written as -x1 >= 0
  lbA << 2, 0;
  ubA << kInf, kInf;
  ExpectInfeasible(TwoVariableProblem(A, lbA, ubA), "2 x1 >= 2, -x1 >= 0");
  A << 1, 1, 1, 1;  // two equalities on the same row with different values
  lbA << 1, 2;
  ubA << 1, 2;
  ExpectInfeasible(TwoVariableProblem(A, lbA, ubA), "x1 + x2 = 1 and = 2");
}

TEST(DenseQpSolverTest, EmptyBoxViaRowsIsInfeasible) {
  MatrixXd A(3, 2);
  A << 1, 1, 1, 0, 0, 1;  // x1 + x2 >= 3, x1 <= 1, x2 <= 1
  VectorXd lbA(3), ubA(3);
  lbA << 3, -kInf, -kInf;
  ubA << kInf, 1, 1;
  ExpectInfeasible(TwoVariableProblem(A, lbA, ubA), "x1 + x2 >= 3 in the unit box");
  // The same box given as variable bounds instead of rows.
  Qp p = TwoVariableProblem(A.topRows(1), lbA.head(1), ubA.head(1));
  p.ub << 1, 1;
  ExpectInfeasible(p, "x1 + x2 >= 3 with bounds x <= 1");
}

TEST(DenseQpSolverTest, InfeasibleZeroRow) {
  MatrixXd A = MatrixXd::Zero(2, 2);
  A(0, 0) = 1.0;
  VectorXd lbA(2), ubA(2);
  lbA << -1, 1e-3;  // 0 >= 1e-3
  ubA << 1, kInf;
  ExpectInfeasible(TwoVariableProblem(A, lbA, ubA), "zero row with lbA > 0");
}

TEST(DenseQpSolverTest, EqualityWithConflictingInequalityIsInfeasible) {
  MatrixXd A(2, 2);
  A << 1, 2, 1, 2;
  VectorXd lbA(2), ubA(2);
  lbA << 1, -kInf;  // x1 + 2 x2 = 1 and x1 + 2 x2 <= 0.5
  ubA << 1, 0.5;
  ExpectInfeasible(TwoVariableProblem(A, lbA, ubA), "equality vs inequality");
}

TEST(DenseQpSolverTest, GeneratedInfeasibleProblems) {
  // A feasible problem plus rows a_i >= 1 + t, a_j >= 1 + t and a_i + a_j <= 2 (t > 0): the
  // contradiction needs three constraints and a dual step that drops nothing.
  std::mt19937 rng(31);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 3 + trial % 20;
    Qp p = RandomQp(rng, n, n, RandomOptions{});
    const VectorXd a1 = RandomMatrix(rng, n, 1), a2 = RandomMatrix(rng, n, 1);
    const double t = trial % 3 == 0 ? 1e-6 : Uniform(rng, 0.01, 1.0);
    AppendRow(&p, a1, 1.0 + t, kInf);
    AppendRow(&p, a2, 1.0 + t, kInf);
    AppendRow(&p, a1 + a2, -kInf, 2.0);
    ExpectInfeasible(p, "trial " + std::to_string(trial));
  }
}

// =============================================================================================
// Error statuses.

TEST(DenseQpSolverTest, NotPositiveDefiniteHessian) {
  DenseQpSolver solver(2, 0);
  VectorXd x, y;
  MatrixXd H(2, 2);
  H << 1, 0, 0, -1;  // indefinite
  EXPECT_FALSE(solver.SetHessian(H));
  QpInfo info = solver.Solve(VectorXd::Ones(2), &x, &y);
  EXPECT_EQ(info.status, QpStatus::kNotConvex);
  EXPECT_TRUE(x.allFinite());
  EXPECT_EQ(x.size(), 2);
  H << 1, 1, 1, 1;  // singular positive semidefinite
  EXPECT_FALSE(solver.SetHessian(H));
  EXPECT_EQ(solver.Solve(VectorXd::Ones(2), &x).status, QpStatus::kNotConvex);
  H.setZero();
  EXPECT_FALSE(solver.SetHessian(H));
  H << 1, 0, std::nan(""), 1;  // NaN in the lower triangle
  EXPECT_FALSE(solver.SetHessian(H));
  EXPECT_EQ(solver.Solve(VectorXd::Ones(2), &x).status, QpStatus::kNotConvex);
  // Rank-deficient positive semidefinite matrices: the factorisation may run to the end with a
  // rounding-level pivot, which must still count as singular.
  std::mt19937 rng(5);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 2 + trial % 12;
    const MatrixXd M = RandomMatrix(rng, n, n - 1 - trial % 2 * (n > 2 ? 1 : 0));
    DenseQpSolver singular(n, 0);
    EXPECT_FALSE(singular.SetHessian(M * M.transpose())) << "trial " << trial;
    EXPECT_EQ(singular.Solve(VectorXd::Ones(n), &x).status, QpStatus::kNotConvex);
    EXPECT_TRUE(x.allFinite());
  }
  // Badly scaled or ill-conditioned but regular: accepted, and solved accurately.
  {
    DenseQpSolver regular(3, 0);
    MatrixXd D = VectorXd(Eigen::Vector3d(1e6, 1.0, 1e-6)).asDiagonal();
    EXPECT_TRUE(regular.SetHessian(D));
    const VectorXd g3 = Eigen::Vector3d(1.0, -2.0, 3e-6);
    EXPECT_EQ(regular.Solve(g3, &x).status, QpStatus::kOptimal);
    EXPECT_LT((D * x + g3).lpNorm<Eigen::Infinity>(), 1e-12);
    const MatrixXd Q = Eigen::HouseholderQR<MatrixXd>(RandomMatrix(rng, 3, 3)).householderQ();
    D = Q * VectorXd(Eigen::Vector3d(1.0, 1e-4, 1e-8)).asDiagonal() * Q.transpose();  // cond 1e8
    EXPECT_TRUE(regular.SetHessian(D));
    EXPECT_EQ(regular.Solve(g3, &x).status, QpStatus::kOptimal);
    EXPECT_LT((D * x + g3).lpNorm<Eigen::Infinity>(), 1e-8);
  }
  // The upper triangle is not read.
  H << 2, std::nan(""), 0.5, 1;
  EXPECT_TRUE(solver.SetHessian(H));
  info = solver.Solve(VectorXd::Ones(2), &x);
  EXPECT_EQ(info.status, QpStatus::kOptimal);
  MatrixXd H_sym(2, 2);
  H_sym << 2, 0.5, 0.5, 1;
  EXPECT_LT((H_sym * x + VectorXd::Ones(2)).norm(), 1e-14);
}

TEST(DenseQpSolverTest, InvalidInput) {
  DenseQpSolver solver(2, 2);
  VectorXd x, y;
  const VectorXd g = VectorXd::Ones(2);
  EXPECT_EQ(solver.Solve(g, &x).status, QpStatus::kInvalidInput);  // no SetHessian yet
  EXPECT_FALSE(solver.SetHessian(MatrixXd::Identity(3, 3)));       // wrong size
  EXPECT_EQ(solver.Solve(g, &x).status, QpStatus::kInvalidInput);
  ASSERT_TRUE(solver.SetHessian(MatrixXd::Identity(2, 2)));
  const MatrixXd A = MatrixXd::Ones(2, 2);
  const VectorXd lo = VectorXd::Constant(2, -1.0), hi = VectorXd::Constant(2, 1.0);
  solver.SetConstraints(A, lo, hi, lo, hi);
  ASSERT_EQ(solver.Solve(g, &x, &y).status, QpStatus::kOptimal);

  VectorXd g_nan = g;
  g_nan[1] = std::nan("");
  EXPECT_EQ(solver.Solve(g_nan, &x, &y).status, QpStatus::kInvalidInput);
  EXPECT_TRUE(x.allFinite());
  EXPECT_TRUE(y.allFinite());
  g_nan[1] = kInf;
  EXPECT_EQ(solver.Solve(g_nan, &x).status, QpStatus::kInvalidInput);
  EXPECT_EQ(solver.Solve(VectorXd::Ones(3), &x).status, QpStatus::kInvalidInput);
  EXPECT_EQ(solver.Solve(g, nullptr).status, QpStatus::kInvalidInput);

  MatrixXd A_nan = A;
  A_nan(1, 0) = std::nan("");
  solver.SetConstraints(A_nan, lo, hi, lo, hi);
  EXPECT_EQ(solver.Solve(g, &x).status, QpStatus::kInvalidInput);
  VectorXd crossed = hi;
  crossed[0] = -2.0;
  solver.SetConstraints(A, lo, hi, lo, crossed);  // lb > ub
  EXPECT_EQ(solver.Solve(g, &x).status, QpStatus::kInvalidInput);
  solver.SetConstraints(A, lo, crossed, lo, hi);  // lbA > ubA
  EXPECT_EQ(solver.Solve(g, &x).status, QpStatus::kInvalidInput);
  VectorXd lo_nan = lo;
  lo_nan[0] = std::nan("");
  solver.SetConstraints(A, lo, hi, lo_nan, hi);
  EXPECT_EQ(solver.Solve(g, &x).status, QpStatus::kInvalidInput);
  solver.SetConstraints(A, VectorXd::Constant(2, kInf), VectorXd::Constant(2, kInf), lo, hi);
  EXPECT_EQ(solver.Solve(g, &x).status, QpStatus::kInvalidInput);  // lbA = +inf

  // Valid data again: the solver recovers.
  solver.SetConstraints(A, lo, hi, lo, hi);
  EXPECT_EQ(solver.Solve(g, &x).status, QpStatus::kOptimal);

  // Sizes that do not match throw.
  EXPECT_THROW(
      solver.SetConstraints(MatrixXd::Ones(3, 2), VectorXd::Zero(3), VectorXd::Zero(3), lo, hi),
      std::invalid_argument);  // more rows than max_rows
  EXPECT_THROW(solver.SetConstraints(MatrixXd::Ones(2, 3), lo, hi, lo, hi), std::invalid_argument);
  EXPECT_THROW(solver.SetConstraints(A, VectorXd::Zero(1), hi, lo, hi), std::invalid_argument);
  EXPECT_THROW(solver.SetConstraints(A, lo, hi, VectorXd::Zero(3), hi), std::invalid_argument);
  EXPECT_THROW(DenseQpSolver(0, 3), std::invalid_argument);
  EXPECT_THROW(DenseQpSolver(2, -1), std::invalid_argument);
  EXPECT_THROW(DenseQpSolver(2, 1, QpSolverSettings{0, 1e-9}), std::invalid_argument);
  EXPECT_THROW(DenseQpSolver(2, 1, QpSolverSettings{10, 0.0}), std::invalid_argument);
  EXPECT_THROW(DenseQpSolver(2, 1, QpSolverSettings{10, 1e-2}), std::invalid_argument);
  EXPECT_STREQ(ToString(QpStatus::kInfeasible), "infeasible");
}

TEST(DenseQpSolverTest, IterationLimit) {
  // Two bounds must become active: one active-set change is not enough.
  const Qp p{MatrixXd::Identity(2, 2),
             VectorXd::Constant(2, -10.0),
             MatrixXd(0, 2),
             VectorXd(0),
             VectorXd(0),
             VectorXd::Constant(2, -1.0),
             VectorXd::Constant(2, 1.0)};
  const Result limited = SolveFresh(p, QpSolverSettings{1, 1e-9});
  EXPECT_EQ(limited.info.status, QpStatus::kIterationLimit);
  EXPECT_EQ(limited.info.iterations, 1);
  EXPECT_TRUE(limited.x.allFinite());
  const Result two = SolveFresh(p, QpSolverSettings{2, 1e-9});
  EXPECT_EQ(two.info.status, QpStatus::kOptimal);
  EXPECT_EQ(two.info.iterations, 2);

  // On an MPC-sized problem that needs many changes.
  std::mt19937 rng(41);
  Qp mpc = MpcQp(rng, 8);
  const Result full = SolveFresh(mpc);
  ASSERT_EQ(full.info.status, QpStatus::kOptimal);
  ASSERT_GE(full.info.iterations, 2);
  const Result cut = SolveFresh(mpc, QpSolverSettings{full.info.iterations - 1, 1e-9});
  EXPECT_EQ(cut.info.status, QpStatus::kIterationLimit);
  EXPECT_TRUE(cut.x.allFinite());
  const Result enough = SolveFresh(mpc, QpSolverSettings{full.info.iterations, 1e-9});
  EXPECT_EQ(enough.info.status, QpStatus::kOptimal);
}

// =============================================================================================
// Re-use of one solver object.

TEST(DenseQpSolverTest, ReuseMatchesFreshSolvers) {
  std::mt19937 rng(51);
  constexpr int n = 40, max_rows = 170;
  DenseQpSolver reused(n, max_rows);
  for (int trial = 0; trial < 40; ++trial) {
    Qp p;
    switch (trial % 5) {
      case 0:
      case 1:
        p = MpcQp(rng, 2 + trial % 7);
        break;
      case 2: {
        RandomOptions options;
        options.push = 10.0;
        options.equality_fraction = 0.1;
        p = RandomQp(rng, n, trial % 3 == 0 ? 0 : 7 + trial, options);
        break;
      }
      case 3: {  // infeasible, to leave the solver in the middle of a failed solve
        p = RandomQp(rng, n, 20, RandomOptions{});
        const VectorXd a = RandomMatrix(rng, n, 1);
        AppendRow(&p, a, 1.0, kInf);
        AppendRow(&p, a, -kInf, 0.5);
        break;
      }
      default: {  // degenerate
        p = MpcQp(rng, 3);
        p.A.conservativeResize(p.m() + 10, n);
        p.lbA.conservativeResize(p.m());
        p.ubA.conservativeResize(p.m());
        for (int i = 0; i < 10; ++i) {
          p.A.row(p.m() - 10 + i) = p.A.row(i);
          p.lbA[p.m() - 10 + i] = p.lbA[i];
          p.ubA[p.m() - 10 + i] = p.ubA[i];
        }
        break;
      }
    }
    DenseQpSolver fresh(n, max_rows);
    const Result a = SolveWith(reused, p);
    const Result b = SolveWith(fresh, p);
    ASSERT_EQ(a.info.status, b.info.status) << "trial " << trial;
    EXPECT_EQ(a.info.iterations, b.info.iterations) << "trial " << trial;
    EXPECT_EQ(a.info.active_constraints, b.info.active_constraints) << "trial " << trial;
    EXPECT_EQ(reused.num_rows(), p.m());
    // Same arithmetic on the same data: the answers agree to the last bit, in practice; a looser
    // bound keeps the test about state leaking between solves, not about rounding.
    EXPECT_LE((a.x - b.x).lpNorm<Eigen::Infinity>(), 1e-12) << "trial " << trial;
    ASSERT_EQ(a.y.size(), b.y.size());
    EXPECT_LE((a.y - b.y).lpNorm<Eigen::Infinity>(), 1e-12) << "trial " << trial;
    if (trial % 5 != 3) {
      EXPECT_TRUE(CheckKkt(p, a)) << "trial " << trial;
    }
  }
}

TEST(DenseQpSolverTest, CandidatesShareOneFactorisation) {
  // Several Solve(g) calls after one SetHessian / SetConstraints, as the MPC does per step.
  std::mt19937 rng(52);
  for (int trial = 0; trial < 10; ++trial) {
    const Qp p = MpcQp(rng, 4);
    DenseQpSolver shared(p.n(), p.m());
    ASSERT_TRUE(shared.SetHessian(p.H));
    shared.SetConstraints(p.A, p.lbA, p.ubA, p.lb, p.ub);
    for (int candidate = 0; candidate < 3; ++candidate) {
      Qp q = p;
      q.g = p.g + RandomVector(rng, p.n(), -2.0, 2.0);
      Result a;
      a.info = shared.Solve(q.g, &a.x, &a.y);
      const Result b = SolveFresh(q);
      ASSERT_EQ(a.info.status, b.info.status);
      EXPECT_LE((a.x - b.x).lpNorm<Eigen::Infinity>(), 1e-12);
      EXPECT_TRUE(CheckKkt(q, a)) << "trial " << trial << " candidate " << candidate;
    }
  }
}

// =============================================================================================
// Hot start (SolveWithHotStart, active_set()).

TEST(DenseQpSolverTest, ActiveSetEncoding) {
  // x1 + x2 <= 1 active at its upper side (row 0 -> constraint index n + 0 = 2), x1 >= 0.6 active
  // at its lower side (bound 0).
  DenseQpSolver solver(2, 1);
  ASSERT_TRUE(solver.SetHessian(MatrixXd::Identity(2, 2)));
  MatrixXd A(1, 2);
  A << 1.0, 1.0;
  VectorXd lb(2), ub(2);
  lb << 0.6, -kInf;
  ub << kInf, kInf;
  solver.SetConstraints(A, VectorXd::Constant(1, -kInf), VectorXd::Constant(1, 1.0), lb, ub);
  EXPECT_TRUE(solver.active_set().empty());
  VectorXd x;
  ASSERT_EQ(solver.Solve(VectorXd::Constant(2, -1.0), &x).status, QpStatus::kOptimal);
  std::vector<int> active(solver.active_set().begin(), solver.active_set().end());
  std::sort(active.begin(), active.end());
  EXPECT_EQ(active, (std::vector<int>{-3, 1}));
  EXPECT_NEAR(x[0], 0.6, 1e-14);
  EXPECT_NEAR(x[1], 0.4, 1e-14);
  // A failed solve leaves it empty.
  EXPECT_EQ(solver.Solve(VectorXd::Constant(3, 0.0), &x).status, QpStatus::kInvalidInput);
  EXPECT_TRUE(solver.active_set().empty());
}

TEST(DenseQpSolverTest, HotStartGivesTheColdMinimiser) {
  std::mt19937 rng(71);
  int total_cold = 0, total_hot = 0;
  for (int trial = 0; trial < 60; ++trial) {
    Qp p;
    if (trial % 3 == 0) {
      p = MpcQp(rng, 2 + trial % 7);
    } else {
      RandomOptions options;
      options.push = 10.0;
      options.equality_fraction = trial % 3 == 2 ? 0.1 : 0.0;
      p = RandomQp(rng, 5 + trial % 20, 2 * (5 + trial % 20), options);
    }
    const int total = p.n() + p.m();
    DenseQpSolver solver(p.n(), p.m());
    ASSERT_TRUE(solver.SetHessian(p.H));
    solver.SetConstraints(p.A, p.lbA, p.ubA, p.lb, p.ub);
    Result cold;
    cold.info = solver.Solve(p.g, &cold.x, &cold.y);
    ASSERT_TRUE(CheckKkt(p, cold)) << "trial " << trial;
    const std::vector<int> exact(solver.active_set().begin(), solver.active_set().end());
    ASSERT_EQ(static_cast<int>(exact.size()), cold.info.active_constraints);

    // Guesses: the exact active set, the same reversed, a random one, and one with garbage.
    std::vector<std::vector<int>> guesses;
    guesses.push_back(exact);
    guesses.emplace_back(exact.rbegin(), exact.rend());
    std::vector<int> random_guess;
    for (int c = 0; c < total; ++c) {
      if (Uniform(rng, 0.0, 1.0) < 0.15)
        random_guess.push_back(Uniform(rng, 0.0, 1.0) < 0.5 ? c + 1 : -(c + 1));
    }
    guesses.push_back(random_guess);
    std::vector<int> garbage = exact;
    garbage.insert(garbage.end(), {0, total + 5, -(total + 1), 1, 1, -1});
    guesses.push_back(garbage);
    for (std::size_t k = 0; k < guesses.size(); ++k) {
      Result hot;
      hot.info = solver.SolveWithHotStart(p.g, guesses[k], &hot.x, &hot.y);
      ASSERT_TRUE(CheckKkt(p, hot)) << "trial " << trial << " guess " << k;
      EXPECT_LE((hot.x - cold.x).lpNorm<Eigen::Infinity>(),
                1e-8 * (1.0 + cold.x.lpNorm<Eigen::Infinity>()))
          << "trial " << trial << " guess " << k;
      if (k == 0) {
        // The exact active set needs no search: one change per constraint, equalities included.
        EXPECT_EQ(hot.info.iterations, cold.info.active_constraints) << "trial " << trial;
        total_cold += cold.info.iterations;
        total_hot += hot.info.iterations;
      }
    }
    // Its own active_set() as the guess (the span aliases the solver's storage).
    Result self;
    self.info = solver.SolveWithHotStart(p.g, solver.active_set(), &self.x, &self.y);
    ASSERT_TRUE(CheckKkt(p, self)) << "trial " << trial;
    EXPECT_LE((self.x - cold.x).lpNorm<Eigen::Infinity>(),
              1e-8 * (1.0 + cold.x.lpNorm<Eigen::Infinity>()));
  }
  EXPECT_LT(total_hot, total_cold);
}

TEST(DenseQpSolverTest, HotStartFromThePreviousProblem) {
  // As the MPC would: the next step's problem, started from the last step's active set, and
  // the candidates of one step started from the first candidate's.
  std::mt19937 rng(72);
  DenseQpSolver solver(40, 160);
  std::vector<int> previous;
  for (int step = 0; step < 30; ++step) {
    const Qp p = MpcQp(rng, 2 + step % 7);
    ASSERT_TRUE(solver.SetHessian(p.H));
    solver.SetConstraints(p.A, p.lbA, p.ubA, p.lb, p.ub);
    for (int candidate = 0; candidate < 3; ++candidate) {
      Qp q = p;
      q.g = p.g + RandomVector(rng, p.n(), -1.0, 1.0);
      Result hot;
      hot.info = solver.SolveWithHotStart(q.g, previous, &hot.x, &hot.y);
      previous.assign(solver.active_set().begin(), solver.active_set().end());
      ASSERT_TRUE(CheckKkt(q, hot)) << "step " << step << " candidate " << candidate;
      const Result cold = SolveFresh(q);
      EXPECT_LE((hot.x - cold.x).lpNorm<Eigen::Infinity>(), 1e-8) << "step " << step;
    }
  }
}

TEST(DenseQpSolverTest, HotStartOnInfeasibleAndDegenerateProblems) {
  std::mt19937 rng(73);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 3 + trial % 10;
    Qp p = RandomQp(rng, n, n, RandomOptions{});
    const VectorXd a = RandomMatrix(rng, n, 1);
    AppendRow(&p, a, 1.0, kInf);
    AppendRow(&p, a, -kInf, 0.5);
    DenseQpSolver solver(p.n(), p.m());
    ASSERT_TRUE(solver.SetHessian(p.H));
    solver.SetConstraints(p.A, p.lbA, p.ubA, p.lb, p.ub);
    // Both crossed rows guessed active, each at its own side.
    const std::vector<int> guess = {p.n() + p.m() - 1, -(p.n() + p.m())};
    VectorXd x, y;
    EXPECT_EQ(solver.SolveWithHotStart(p.g, guess, &x, &y).status, QpStatus::kInfeasible);
    EXPECT_TRUE(x.allFinite());
    EXPECT_TRUE(y.allFinite());
  }
  for (int trial = 0; trial < 10; ++trial) {
    const Qp base = MpcQp(rng, 4);
    const Result base_result = SolveFresh(base);
    const Qp p = MakeDegenerate(base, base_result.x, Degeneracy::kDuplicateRows, rng);
    DenseQpSolver solver(p.n(), p.m());
    ASSERT_TRUE(solver.SetHessian(p.H));
    solver.SetConstraints(p.A, p.lbA, p.ubA, p.lb, p.ub);
    // Guess every row at both of its sides and every bound: most are dependent or wrong.
    std::vector<int> guess;
    for (int c = 0; c < p.n() + p.m(); ++c) {
      guess.push_back(c + 1);
      guess.push_back(-(c + 1));
    }
    Result hot;
    hot.info = solver.SolveWithHotStart(p.g, guess, &hot.x, &hot.y);
    ASSERT_TRUE(CheckKkt(p, hot)) << "trial " << trial;
    EXPECT_LE((hot.x - base_result.x).lpNorm<Eigen::Infinity>(), 1e-8) << "trial " << trial;
  }
}

// =============================================================================================
// No heap allocation after construction.

TEST(DenseQpSolverTest, NoAllocationInSetHessianSetConstraintsSolve) {
#if WARDFLEET_QP_COUNT_MALLOC
  std::mt19937 rng(61);
  std::vector<Qp> problems;
  for (int i = 0; i < 6; ++i) problems.push_back(MpcQp(rng, 2 + i));
  {  // an infeasible one and a degenerate one too
    Qp p = MpcQp(rng, 4);
    AppendRow(&p, p.A.row(0).transpose(), -kInf, p.lbA[0] - 1.0);
    problems.push_back(p);
    problems.push_back(
        MakeDegenerate(problems[0], SolveFresh(problems[0]).x, Degeneracy::kDuplicateRows, rng));
  }
  int max_rows = 0;
  for (const Qp& p : problems) max_rows = std::max(max_rows, p.m());
  DenseQpSolver solver(40, max_rows);
  VectorXd x = VectorXd::Zero(40), y;
  int solved = 0;
  for (const Qp& p : problems) {
    y.setZero(p.n() + p.m());  // presized, as the header asks
    g_mallocs = 0;
    g_count_mallocs = true;
    const bool ok = solver.SetHessian(p.H);
    solver.SetConstraints(p.A, p.lbA, p.ubA, p.lb, p.ub);
    const QpInfo info = solver.Solve(p.g, &x, &y);
    const QpInfo again = solver.SolveWithHotStart(p.g, solver.active_set(), &x, &y);
    g_count_mallocs = false;
    EXPECT_TRUE(ok);
    EXPECT_EQ(g_mallocs.load(), 0) << "problem with " << p.m() << " rows";
    EXPECT_EQ(info.status, again.status);
    if (info.status == QpStatus::kOptimal) ++solved;
  }
  EXPECT_GE(solved, 6);
  // The counter itself works.
  g_mallocs = 0;
  g_count_mallocs = true;
  VectorXd probe(1000);
  g_count_mallocs = false;
  EXPECT_GE(g_mallocs.load(), 1);
  EXPECT_EQ(probe.size(), 1000);
#else
  GTEST_SKIP() << "malloc is owned by the sanitizer runtime in this build";
#endif
}

}  // namespace
}  // namespace wardfleet::controller
