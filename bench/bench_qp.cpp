// Benchmarks of the dense QP solver on MPC-shaped problems: 40 variables (4 inputs x 10 control
// steps) with bounds and 120-160 two-sided rows, as the controller solves per robot every 100 ms.
//
//   BM_QpSolve              SetHessian + SetConstraints + Solve: one MPC step, first candidate
//   BM_QpSolveHot           the same with SolveWithHotStart from the last step's active set
//   BM_QpSolveCandidate     one more Solve(g') right after the first (the other candidates)
//   BM_QpSolveCandidateHot  the same, hot-started from the first candidate's active_set()
//   BM_QpSetHessian, BM_QpSetConstraints   the set-up calls alone
//
// Two problem families (argument "hard"): 0 is the QP of controller/src/mpc.cpp with its default
// settings (du variables, horizon 20, heavy input weights; 0-3 constraints active), 1 a stiffer
// tuning and tighter walls that keep about 20 constraints active, the top of the expected range.
// Each benchmark cycles through 32 generated problems (fixed seeds), so a figure is an average
// over active sets; the counters give the mean active-set size and active-set changes per solve.
// As in the controller, H and A have just been written when the solver reads them (in cache), and
// the candidate follows the first solve on the same solver.
//
// Build (standalone): g++ -std=c++20 -O2 -I controller/include -I /usr/include/eigen3
//   bench/bench_qp.cpp controller/src/qp_solver.cpp -lbenchmark_main -lbenchmark -pthread

#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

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

// The bed's kinematics linearised at heading theta0 and speed v0 with the wheels straight:
// x_{k+1} = Ad x_k + Bd u_k for x = [X, Y, theta, v_f, v_r], u = [a_f, a_r, d_f, d_r].
void LinearisedBed(double theta0, double v0, double Ts, double wheelbase, MatrixXd* Ad,
                   MatrixXd* Bd) {
  const double c = std::cos(theta0), s = std::sin(theta0);
  *Ad = MatrixXd::Identity(5, 5);
  (*Ad)(0, 2) = -Ts * v0 * s;
  (*Ad)(1, 2) = Ts * v0 * c;
  (*Ad)(0, 3) = (*Ad)(0, 4) = 0.5 * Ts * c;
  (*Ad)(1, 3) = (*Ad)(1, 4) = 0.5 * Ts * s;
  *Bd = MatrixXd::Zero(5, 4);
  (*Bd)(3, 0) = Ts;
  (*Bd)(4, 1) = Ts;
  (*Bd)(2, 2) = Ts * v0 / wheelbase;
  (*Bd)(2, 3) = -Ts * v0 / wheelbase;
  (*Bd)(0, 2) = (*Bd)(0, 3) = -0.25 * Ts * v0 * s;
  (*Bd)(1, 2) = (*Bd)(1, 3) = 0.25 * Ts * v0 * c;
}

// The condensed MPC QP (same construction as the tests' MpcQp): linearised robot model with 5
// states and 4 inputs, horizon 10, tracking cost plus input and input-rate weights. Rows: wheel
// speed limits (20), input rate limits (40), a position box (20) and (rows - 80) / 10 half-planes
// per step. `hard` asks for more speed and puts the walls closer, so that many rows become active.
Qp MpcQp(std::mt19937& rng, int rows, bool hard) {
  constexpr int nx = 5, nu = 4, N = 10, n = nu * N;
  constexpr double Ts = 0.1, wheelbase = 0.6;
  const int planes_per_step = (rows - 80) / 10;
  const double theta0 = Uniform(rng, -std::numbers::pi, std::numbers::pi);
  const double v0 = Uniform(rng, 0.3, 1.1);
  MatrixXd Ad, Bd;
  LinearisedBed(theta0, v0, Ts, wheelbase, &Ad, &Bd);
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
  MatrixXd Ad, Bd;
  LinearisedBed(theta0, v0, Ts, wheelbase, &Ad, &Bd);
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
    for (int k = 0; k < wall_rows_per_step; ++k, ++row) {     // two corner rows per wall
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

// A pool entry with what the hot starts need: the candidate g' (g scaled entrywise by 0.8-1.2,
// another lateral shift of the reference) and the active set of the same problem for another g
// scaled that way, standing in for the last MPC step's.
struct Case {
  Qp qp;
  VectorXd candidate_g;
  std::vector<int> previous_active;
};

std::vector<Case> MakeCases(int rows, bool hard) {
  std::mt19937 rng(77);
  std::vector<Case> cases;
  for (Qp& p : MakePool(rows, hard)) {
    Case c;
    c.qp = std::move(p);
    VectorXd g_previous = c.qp.g;
    c.candidate_g = c.qp.g;
    for (int j = 0; j < g_previous.size(); ++j) {
      g_previous[j] *= Uniform(rng, 0.8, 1.2);
      c.candidate_g[j] *= Uniform(rng, 0.8, 1.2);
    }
    DenseQpSolver solver(40, rows);
    solver.SetHessian(c.qp.H);
    solver.SetConstraints(c.qp.A, c.qp.lbA, c.qp.ubA, c.qp.lb, c.qp.ub);
    VectorXd x;
    solver.Solve(g_previous, &x);
    c.previous_active.assign(solver.active_set().begin(), solver.active_set().end());
    cases.push_back(std::move(c));
  }
  return cases;
}

// The MPC builds H, A and the bounds just before it calls the solver, so they are in cache: each
// iteration first refreshes a working copy (untimed), as the controller would.
void Refresh(const Qp& from, Qp* to) {
  to->H = from.H;
  to->g = from.g;
  to->A = from.A;
  to->lbA = from.lbA;
  to->ubA = from.ubA;
  to->lb = from.lb;
  to->ub = from.ub;
}

double Seconds(std::chrono::steady_clock::time_point from) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - from).count();
}

// One MPC step: new H, new constraints, the first candidate; cold, or hot-started from the last
// step's active set.
void RunStep(benchmark::State& state, bool hot) {
  const int rows = static_cast<int>(state.range(0));
  const std::vector<Case> cases = MakeCases(rows, state.range(1) != 0);
  DenseQpSolver solver(40, rows);
  Qp work = cases[0].qp;
  VectorXd x = VectorXd::Zero(40), y = VectorXd::Zero(40 + rows);
  double active = 0.0, iterations = 0.0, solves = 0.0;
  std::size_t i = 0;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    Refresh(c.qp, &work);
    const auto start = std::chrono::steady_clock::now();
    solver.SetHessian(work.H);
    solver.SetConstraints(work.A, work.lbA, work.ubA, work.lb, work.ub);
    const QpInfo info = hot ? solver.SolveWithHotStart(work.g, c.previous_active, &x, &y)
                            : solver.Solve(work.g, &x, &y);
    benchmark::DoNotOptimize(x.data());
    state.SetIterationTime(Seconds(start));
    if (info.status != QpStatus::kOptimal) state.SkipWithError("solve failed");
    active += info.active_constraints;
    iterations += info.iterations;
    solves += 1.0;
  }
  SetCounters(state, active, iterations, solves);
}

// A further candidate right after the first (same factorisation, only g changes); cold, or
// hot-started from the first candidate's active set. Only the candidate's Solve is timed.
void RunCandidate(benchmark::State& state, bool hot) {
  const int rows = static_cast<int>(state.range(0));
  const std::vector<Case> cases = MakeCases(rows, state.range(1) != 0);
  DenseQpSolver solver(40, rows);
  Qp work = cases[0].qp;
  VectorXd x = VectorXd::Zero(40), y = VectorXd::Zero(40 + rows);
  double active = 0.0, iterations = 0.0, solves = 0.0;
  std::size_t i = 0;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    Refresh(c.qp, &work);
    solver.SetHessian(work.H);
    solver.SetConstraints(work.A, work.lbA, work.ubA, work.lb, work.ub);
    solver.Solve(work.g, &x, &y);  // the first candidate
    const auto start = std::chrono::steady_clock::now();
    const QpInfo info = hot ? solver.SolveWithHotStart(c.candidate_g, solver.active_set(), &x, &y)
                            : solver.Solve(c.candidate_g, &x, &y);
    benchmark::DoNotOptimize(x.data());
    state.SetIterationTime(Seconds(start));
    if (info.status != QpStatus::kOptimal) state.SkipWithError("solve failed");
    active += info.active_constraints;
    iterations += info.iterations;
    solves += 1.0;
  }
  SetCounters(state, active, iterations, solves);
}

void BM_QpSolve(benchmark::State& state) { RunStep(state, false); }
void BM_QpSolveHot(benchmark::State& state) { RunStep(state, true); }
void BM_QpSolveCandidate(benchmark::State& state) { RunCandidate(state, false); }
void BM_QpSolveCandidateHot(benchmark::State& state) { RunCandidate(state, true); }

void BM_QpSetHessian(benchmark::State& state) {
  const std::vector<Qp> pool = MakePool(120, false);
  DenseQpSolver solver(40, 120);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(solver.SetHessian(pool[i++ % pool.size()].H));
  }
}

void BM_QpSetConstraints(benchmark::State& state) {
  const int rows = static_cast<int>(state.range(0));
  const std::vector<Qp> pool = MakePool(rows, false);
  DenseQpSolver solver(40, rows);
  std::size_t i = 0;
  for (auto _ : state) {
    const Qp& p = pool[i++ % pool.size()];
    solver.SetConstraints(p.A, p.lbA, p.ubA, p.lb, p.ub);
    benchmark::ClobberMemory();
  }
}

// Args: rows, family (0: controller defaults, 0-3 active; 1: hard, about 20 active).
void MpcArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"rows", "hard"});
  for (int rows : {120, 140, 160}) b->Args({rows, 0});
  for (int rows : {120, 160}) b->Args({rows, 1});
}

// The solve benchmarks time only the solver calls (manual timing), not the untimed preparation
// of each iteration; their figure is wall time, so compare medians over repetitions.
BENCHMARK(BM_QpSolve)->Apply(MpcArgs)->UseManualTime();
BENCHMARK(BM_QpSolveHot)->Apply(MpcArgs)->UseManualTime();
BENCHMARK(BM_QpSolveCandidate)->Apply(MpcArgs)->UseManualTime();
BENCHMARK(BM_QpSolveCandidateHot)->Apply(MpcArgs)->UseManualTime();
BENCHMARK(BM_QpSetHessian);
BENCHMARK(BM_QpSetConstraints)->Arg(120)->Arg(160);

}  // namespace
}  // namespace wardfleet::controller
