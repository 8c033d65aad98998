// Benchmarks of the dense QP solver on MPC-shaped problems: 40 variables (4 inputs x horizon 10)
// with bounds and 100-160 two-sided rows, as the controller solves per robot every 100 ms.
//
//   BM_QpSolve/<rows>            SetHessian + SetConstraints + Solve: one MPC step, first candidate
//   BM_QpSolveCandidate/<rows>   one more Solve(g) on the same factorisation (the other candidates)
//   BM_QpSetHessian              the Cholesky factor and J = L^-T alone
//   BM_QpSolveHard/<rows>        as BM_QpSolve with a reference that drives 20-40 constraints active
//
// Each benchmark cycles through a pool of generated problems (fixed seeds) so that the figure is
// an average over active sets, not one lucky case; the counters report the mean active-set size
// and the mean number of active-set changes per solve.

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <benchmark/benchmark.h>

#include "wardfleet/controller/qp_solver.hpp"

namespace wardfleet::controller {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kPoolSize = 32;

struct Qp {
  MatrixXd H;
  VectorXd g;
  MatrixXd A;
  VectorXd lbA, ubA, lb, ub;
};

double Uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

// The condensed MPC QP (same construction as the tests' MpcQp): linearised robot model with 5 states
// and 4 inputs, horizon 10, tracking cost plus input and input-rate weights. Rows: wheel speed
// limits (20), input rate limits (40), a position box (20) and (rows - 80) / 10 half-planes per
// step. `hard` asks for more speed and puts the walls closer, so that many rows become active.
Qp MpcQp(std::mt19937& rng, int rows, bool hard) {
  constexpr int nx = 5, nu = 4, N = 10, n = nu * N;
  constexpr double Ts = 0.1, wheelbase = 0.6;
  const int planes_per_step = (rows - 80) / 10;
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

  MatrixXd Phi(N * nx, nx), Gamma = MatrixXd::Zero(N * nx, n);
  MatrixXd Ak = Ad;
  for (int k = 0; k < N; ++k) {
    Phi.block(k * nx, 0, nx, nx) = Ak;
    Ak = Ad * Ak;
    MatrixXd Apow = MatrixXd::Identity(nx, nx);
    for (int j = k; j >= 0; --j) {
      Gamma.block(k * nx, j * nu, nx, nu) = Apow * Bd;
      Apow = Ad * Apow;
    }
  }
  const VectorXd free_states = Phi * x0;

  const double v_ref = hard ? Uniform(rng, 0.9, 1.6) : Uniform(rng, 0.6, 1.3);
  const double turn = hard ? Uniform(rng, -0.8, 0.8) : Uniform(rng, -0.4, 0.4);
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
  for (int k = 0; k < N; ++k) {
    for (int state = 3; state < 5; ++state, ++row) {
      p.A.row(row) = Gamma.row(k * nx + state);
      p.lbA[row] = 0.0 - free_states[k * nx + state];
      p.ubA[row] = 1.2 - free_states[k * nx + state];
    }
  }
  for (int i = 0; i < n; ++i, ++row) {
    p.A.row(row) = D.row(i);
    p.lbA[row] = -du_max[i % nu] + e0[i];
    p.ubA[row] = du_max[i % nu] + e0[i];
  }
  for (int k = 0; k < N; ++k) {
    for (int state = 0; state < 2; ++state, ++row) {
      p.A.row(row) = Gamma.row(k * nx + state);
      p.lbA[row] = -5.0;
      p.ubA[row] = 5.0;
    }
  }
  const double wall_angle = theta0 + (turn >= 0.0 ? 0.5 : -0.5) * std::numbers::pi;
  for (int k = 0; k < N; ++k) {
    for (int j = 0; j < planes_per_step; ++j, ++row) {
      const double angle = wall_angle + Uniform(rng, -1.0, 1.0);
      p.A.row(row) = std::cos(angle) * Gamma.row(k * nx) + std::sin(angle) * Gamma.row(k * nx + 1);
      p.lbA[row] = -kInf;
      p.ubA[row] = hard ? Uniform(rng, 0.0, 0.3) : Uniform(rng, 0.05, 0.8);
    }
  }
  return p;
}

// The QP as controller/src/mpc.cpp builds it, with its default settings: the variables are the
// input increments du over N_c = 10 steps (40), the horizon is N_p = 20 steps, the cost is tracking
// (Q = diag(2, 2, 6, 10, 10)) plus R = diag(300, 300, 400, 400) on du, with bounds on du (Eq. 23).
// Rows: input levels u_prev + sum du within u_min..u_max (40, Eq. 24), wheel speeds within
// [-0.1, 1.4] m/s (40, Eq. 25), the linearised wheel-speed difference |v_f cos d_f - v_r cos d_r|
// <= 0.1 (40, Eq. 26) and (rows - 120) / 20 wall rows (footprint corners) per horizon step.
Qp ControllerQp(std::mt19937& rng, int rows) {
  constexpr int nx = 5, nu = 4, Np = 20, Nc = 10, n = nu * Nc;
  constexpr double Ts = 0.1, wheelbase = 0.6;
  const int wall_rows_per_step = (rows - 120) / 20;
  const double theta0 = Uniform(rng, -std::numbers::pi, std::numbers::pi);
  const double v0 = Uniform(rng, 0.3, 1.0);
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
  VectorXd u_prev(nu);
  u_prev << Uniform(rng, -0.2, 0.2), Uniform(rng, -0.2, 0.2), Uniform(rng, -0.1, 0.1),
      Uniform(rng, -0.1, 0.1);
  VectorXd x(nx);
  x << 0.0, 0.0, theta0, v0 + Uniform(rng, -0.02, 0.02), v0 + Uniform(rng, -0.02, 0.02);

  // Free response (du = 0, u held at u_prev) and the sensitivities S of the states to du:
  // u(j) = u_prev + sum_{l <= min(j, Nc - 1)} du(l), x(i + 1) = Ad x(i) + Bd u(i).
  VectorXd free_states(Np * nx);
  MatrixXd S = MatrixXd::Zero(Np * nx, n);
  MatrixXd Ak_B_sum = MatrixXd::Zero(nx, n);  // d x(i) / d du, advanced step by step
  for (int i = 0; i < Np; ++i) {
    x = Ad * x + Bd * u_prev;
    free_states.segment(i * nx, nx) = x;
    Ak_B_sum = Ad * Ak_B_sum;
    for (int l = 0; l <= std::min(i, Nc - 1); ++l) Ak_B_sum.middleCols(l * nu, nu) += Bd;
    S.middleRows(i * nx, nx) = Ak_B_sum;
  }
  const double v_ref = Uniform(rng, 0.6, 1.3);
  const double turn = Uniform(rng, -0.6, 0.6);
  VectorXd ref(Np * nx);
  double heading = theta0, px = 0.0, py = 0.0;
  for (int i = 0; i < Np; ++i) {
    heading += turn * Ts;
    px += v_ref * Ts * std::cos(heading);
    py += v_ref * Ts * std::sin(heading);
    ref.segment(i * nx, nx) << px, py, heading, v_ref, v_ref;
  }
  VectorXd q(nx), r(nu);
  q << 2.0, 2.0, 6.0, 10.0, 10.0;
  r << 300.0, 300.0, 400.0, 400.0;
  const VectorXd q_all = q.replicate(Np, 1);
  Qp p;
  p.H = 2.0 * S.transpose() * q_all.asDiagonal() * S;
  p.H.diagonal() += 2.0 * r.replicate(Nc, 1);
  p.g = 2.0 * S.transpose() * (q_all.asDiagonal() * (free_states - ref));
  VectorXd du_max(nu), u_max(nu);
  du_max << 0.8, 0.8, 0.2617993877991494, 0.2617993877991494;
  u_max << 1.0, 1.0, 1.5707963267948966, 1.5707963267948966;
  p.lb = -du_max.replicate(Nc, 1);
  p.ub = du_max.replicate(Nc, 1);

  const int m = 120 + 20 * wall_rows_per_step;
  p.A.setZero(m, n);
  p.lbA.resize(m);
  p.ubA.resize(m);
  int row = 0;
  for (int j = 0; j < Nc; ++j) {  // Eq. (24)
    for (int k = 0; k < nu; ++k, ++row) {
      for (int l = 0; l <= j; ++l) p.A(row, nu * l + k) = 1.0;
      p.lbA[row] = -u_max[k] - u_prev[k];
      p.ubA[row] = u_max[k] - u_prev[k];
    }
  }
  for (int i = 0; i < Np; ++i) {  // Eq. (25)
    for (int k = 3; k < 5; ++k, ++row) {
      p.A.row(row) = S.row(i * nx + k);
      p.lbA[row] = -0.1 - free_states[i * nx + k];
      p.ubA[row] = 1.4 - free_states[i * nx + k];
    }
  }
  const double df0 = u_prev[2], dr0 = u_prev[3];
  for (int i = 0; i < Np; ++i) {  // Eq. (26), linearised about the free response
    for (int end = 0; end < 2; ++end, ++row) {
      const int state = i + end;  // 0 is the measured state: no du dependence through speeds
      const double vf0 = state == 0 ? v0 : free_states[(state - 1) * nx + 3];
      const double vr0 = state == 0 ? v0 : free_states[(state - 1) * nx + 4];
      const double g0 = vf0 * std::cos(df0) - vr0 * std::cos(dr0);
      if (state > 0) {
        p.A.row(row) = std::cos(df0) * S.row((state - 1) * nx + 3) -
                       std::cos(dr0) * S.row((state - 1) * nx + 4);
      }
      for (int l = 0; l <= std::min(i, Nc - 1); ++l) {
        p.A(row, nu * l + 2) += -vf0 * std::sin(df0);
        p.A(row, nu * l + 3) += vr0 * std::sin(dr0);
      }
      const double bound = std::max(0.1, std::abs(g0) + 1e-3);
      p.lbA[row] = -bound - g0;
      p.ubA[row] = bound - g0;
    }
  }
  // Walls beside the path, the nearer one on the side the reference turns to: corner rows
  // n' (c - p_w) >= margin with c linearised in (X, Y, theta), 0.05-0.6 m of slack at du = 0.
  const double side = turn >= 0.0 ? 1.0 : -1.0;
  for (int i = 0; i < Np; ++i) {
    const double h = theta0 + side * 0.5 * std::numbers::pi;  // wall normal points away from it
    for (int k = 0; k < wall_rows_per_step; ++k, ++row) {  // two corner rows per wall
      const int w = k / 2;
      const double normal_angle = (w % 2 == 0 ? h + std::numbers::pi : h) + Uniform(rng, -0.2, 0.2);
      const double lever = Uniform(rng, -0.4, 0.4);
      p.A.row(row) = std::cos(normal_angle) * S.row(i * nx) +
                     std::sin(normal_angle) * S.row(i * nx + 1) + lever * S.row(i * nx + 2);
      p.lbA[row] = -(w % 2 == 0 ? Uniform(rng, 0.05, 0.4) : Uniform(rng, 0.3, 0.8));
      p.ubA[row] = kInf;
    }
  }
  return p;
}

std::vector<Qp> MakePool(int rows, bool hard) {
  std::mt19937 rng(hard ? 4242 + rows : 1234 + rows);
  std::vector<Qp> pool;
  for (int i = 0; i < kPoolSize; ++i) {
    pool.push_back(hard ? MpcQp(rng, rows, true) : ControllerQp(rng, rows));
  }
  return pool;
}

void SetCounters(benchmark::State& state, double active, double iterations, double solves) {
  state.counters["active"] = benchmark::Counter(active / solves);
  state.counters["changes"] = benchmark::Counter(iterations / solves);
}

// One MPC step: new H, new constraints, first candidate.
void RunFullSolve(benchmark::State& state, bool hard) {
  const int rows = static_cast<int>(state.range(0));
  const std::vector<Qp> pool = MakePool(rows, hard);
  DenseQpSolver solver(40, rows);
  VectorXd x = VectorXd::Zero(40), y = VectorXd::Zero(40 + rows);
  double active = 0.0, iterations = 0.0, solves = 0.0;
  std::size_t i = 0;
  for (auto _ : state) {
    const Qp& p = pool[i++ % pool.size()];
    solver.SetHessian(p.H);
    solver.SetConstraints(p.A, p.lbA, p.ubA, p.lb, p.ub);
    const QpInfo info = solver.Solve(p.g, &x, &y);
    benchmark::DoNotOptimize(x.data());
    if (info.status != QpStatus::kOptimal) state.SkipWithError("solve failed");
    active += info.active_constraints;
    iterations += info.iterations;
    solves += 1.0;
  }
  SetCounters(state, active, iterations, solves);
}

void BM_QpSolve(benchmark::State& state) { RunFullSolve(state, false); }
void BM_QpSolveHard(benchmark::State& state) { RunFullSolve(state, true); }

// A further candidate: g changes (another warm-start guess of the MPC), the factorisation stays.
void BM_QpSolveCandidate(benchmark::State& state) {
  const int rows = static_cast<int>(state.range(0));
  const std::vector<Qp> pool = MakePool(rows, false);
  std::vector<DenseQpSolver> solvers;
  std::vector<VectorXd> candidates;
  std::mt19937 rng(99);
  for (const Qp& p : pool) {
    solvers.emplace_back(40, rows);
    solvers.back().SetHessian(p.H);
    solvers.back().SetConstraints(p.A, p.lbA, p.ubA, p.lb, p.ub);
    VectorXd g = p.g;
    for (int j = 0; j < g.size(); ++j) g[j] *= Uniform(rng, 0.8, 1.2);
    candidates.push_back(g);
  }
  VectorXd x = VectorXd::Zero(40), y = VectorXd::Zero(40 + rows);
  double active = 0.0, iterations = 0.0, solves = 0.0;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % pool.size();
    const QpInfo info = solvers[k].Solve(candidates[k], &x, &y);
    benchmark::DoNotOptimize(x.data());
    if (info.status != QpStatus::kOptimal) state.SkipWithError("solve failed");
    active += info.active_constraints;
    iterations += info.iterations;
    solves += 1.0;
  }
  SetCounters(state, active, iterations, solves);
}

void BM_QpSetHessian(benchmark::State& state) {
  const std::vector<Qp> pool = MakePool(120, false);
  DenseQpSolver solver(40, 120);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(solver.SetHessian(pool[i++ % pool.size()].H));
  }
}

BENCHMARK(BM_QpSolve)->Arg(120)->Arg(140)->Arg(160);
BENCHMARK(BM_QpSolveCandidate)->Arg(120)->Arg(140)->Arg(160);
BENCHMARK(BM_QpSolveHard)->Arg(120)->Arg(160);
BENCHMARK(BM_QpSetHessian);

}  // namespace
}  // namespace wardfleet::controller
