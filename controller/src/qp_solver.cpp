// Dense convex QP by the dual active-set method of D. Goldfarb and A. Idnani, "A numerically stable
// dual method for solving strictly convex quadratic programs", Math. Programming 27 (1983) 1-33.
//
// Why this method: the MPC re-solves a small dense QP (about 40 variables) with a new H every step,
// and the optimum usually has few active constraints. The dual method starts at the unconstrained
// minimum -H^-1 g, which costs only the Cholesky factor we need anyway, and adds one violated
// constraint per iteration, so its work grows with the size of the final active set rather than
// with the number of rows. No phase-1 feasibility problem is needed, and infeasibility shows up
// as a violated constraint that cannot be added.
//
// Notation (GI Sec. 3, and the quadprog / eiquadprog codes that follow it): H = L L', J = L^-T Q
// with Q orthogonal, and for the q active normals N (columns, already multiplied by their side), J'
// N = [R; 0] with R upper triangular. J1 = first q columns of J, J2 = the rest. For a new normal n,
// d = J' n; the primal step direction is z = J2 d2 and the change of the active multipliers per
// unit step is -r with r = R^-1 d1. Adding a constraint maps d2 onto its first entry by an
// orthogonal transformation of the columns of J2; dropping one re-triangularises R with Givens
// rotations on its rows and on the columns of J.
//
// The add uses one Householder reflection P = I - beta v v' (v = d2 + sigma |d2| e1) where GI and
// quadprog use n - q - 1 Givens rotations. Both are orthogonal and keep J' N = [R; 0]; the
// reflection needs J2 v = z + sigma |d2| J(:, q), and z is already computed for the step, so the
// update is a single rank-1 change of J2: n (n - q) multiply-adds instead of about 3 n (n - q) for
// the rotations, in a form Eigen vectorises (measured: 0.44 us against 1.5 us for n = 40, q = 10).
//
// GI write constraints as n' x >= b with multipliers u >= 0 and H x + g = N u. A two-sided row
// l <= a' x <= h is one constraint: its lower side has n = a, its upper side n = -a. Only one side
// can be active, so the side is chosen when the row is found violated; the header's multiplier is
// then y = -side * u.

#include "wardfleet/controller/qp_solver.hpp"

#include <Eigen/Core>
#include <Eigen/Jacobi>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace wardfleet::controller {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = std::numeric_limits<double>::epsilon();

// A new normal n is taken as linearly dependent on the active normals when its part outside their
// span, measured in the H^-1 metric (|d2| with d = J'n), is below this fraction of |d|. Adding
// such a constraint would put a pivot of that relative size into R and make r meaningless. Exact
// dependence (duplicate or combined rows) leaves |d2|/|d| at rounding level, 1e-15 or so; a
// genuine new direction is far above 1e-10.
constexpr double kDependenceTol = 1e-10;

// For a dependent normal (n = N r exactly) the dual step is the only move, and an entry of r that
// should be zero but came out as +1e-17 would allow a huge dual step. In that case an entry only
// blocks when its contribution |r_k| |n_k| is above this fraction of the largest contribution.
constexpr double kRatioTol = 1e-12;

// Rounding floor of the feasibility test, as a multiple of eps |n|_1 |x|_inf (the error bound of
// the computed n' x; |n|_1 is bounded by sqrt(n) |n|_2): below that a "violation" is noise, and
// chasing it could cycle. For the MPC's data (|n| ~ 1, |x| ~ 1) it is far below feasibility_tol.
constexpr double kRoundingFactor = 64.0;

// Numerically singular H: a Cholesky pivot L(i,i)^2 at or below this times n eps H(i,i) means
// H(i,i) was cancelled to rounding level by the rows above it. Rank-deficient H = M M' leave pivots
// of up to about 20 n eps H(i,i); 1000 n eps (1e-11 for n = 40) leaves margin above that and still
// accepts any H whose conditioning, after diagonal scaling, is better than about 1e10.
constexpr double kPivotFactor = 1000.0;

// Givens rotation (c, s) that maps (a, b) to (h, 0) under the convention of Eigen's
// applyOnTheRight / applyOnTheLeft-with-transpose: a' = c a - s b, b' = s a + c b.
inline Eigen::JacobiRotation<double> ZeroingRotation(double a, double b, double* h) {
  *h = std::hypot(a, b);
  return Eigen::JacobiRotation<double>(a / *h, -b / *h);
}

}  // namespace

const char* ToString(QpStatus status) {
  switch (status) {
    case QpStatus::kOptimal:
      return "optimal";
    case QpStatus::kInfeasible:
      return "infeasible";
    case QpStatus::kIterationLimit:
      return "iteration limit";
    case QpStatus::kNotConvex:
      return "not convex";
    case QpStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

DenseQpSolver::DenseQpSolver(int num_variables, int max_rows, QpSolverSettings settings)
    : n_(num_variables), max_rows_(max_rows), settings_(settings) {
  if (num_variables < 1 || max_rows < 0) {
    throw std::invalid_argument("DenseQpSolver: need num_variables >= 1 and max_rows >= 0");
  }
  if (settings.max_iterations < 1 || !(settings.feasibility_tol > 0.0) ||
      !(settings.feasibility_tol <= 1e-3)) {
    throw std::invalid_argument("DenseQpSolver: settings out of range");
  }
  const int n = n_;
  const int total = n_ + max_rows_;
  l_.setIdentity(n, n);
  j0_.setIdentity(n, n);
  j_.setIdentity(n, n);
  r_fac_.setZero(n, n);
  a_.setZero(max_rows_, n);
  lower_.setConstant(total, -kInf);
  upper_.setConstant(total, kInf);
  norm_.setOnes(total);
  inv_norm_.setOnes(total);
  abs_norm_.setOnes(total);
  is_equality_.assign(total, 0);
  equalities_.assign(total, 0);
  x_.setZero(n);
  values_.setZero(total);
  d_.setZero(n);
  z_.setZero(n);
  r_dir_.setZero(n);
  u_.setZero(n + 1);  // the q <= n active multipliers plus the one being added
  tmp_.setZero(n);
  row_.setZero(n);
  active_.assign(n + 1, 0);
  side_.assign(n + 1, 0.0);
  position_of_.assign(total, -1);
  last_active_.assign(n, 0);
}

int DenseQpSolver::num_variables() const { return n_; }
std::span<const int> DenseQpSolver::active_set() const {
  return std::span<const int>(last_active_.data(), static_cast<std::size_t>(num_last_active_));
}
int DenseQpSolver::num_rows() const { return m_; }

bool DenseQpSolver::SetHessian(const Eigen::MatrixXd& H) {
  if (H.rows() != n_ || H.cols() != n_) {
    hessian_state_ = HessianState::kUnset;
    return false;
  }
  hessian_state_ = HessianState::kNotConvex;
  // No separate NaN scan: a NaN or inf in the lower triangle reaches the pivot of its row (through
  // L(i, j)^2 or directly) as NaN or -inf, and the pivot test below rejects both.
  // Left-looking Cholesky, one column per gemv: L(j:n, j) = H(j:n, j) - L(j:n, 0:j) L(j, 0:j)'.
  // Hand-written rather than Eigen::LLT because at n = 40 the blocked LLT spends more time in
  // its level-3 machinery than in arithmetic (measured 3.4 us against 7.5 us). Only the lower
  // triangle of l_ is written and read.
  const double pivot_tol = kPivotFactor * n_ * kEps;
  for (int j = 0; j < n_; ++j) {
    const int below = n_ - j;
    l_.col(j).tail(below) = H.col(j).tail(below);
    if (j > 0) {
      tmp_.head(j) = l_.row(j).head(j).transpose();  // contiguous copy for the gemv
      l_.col(j).tail(below).noalias() -= l_.block(j, 0, below, j) * tmp_.head(j);
    }
    const double pivot = l_(j, j);
    // H(j,j) > 0 follows: the pivot is H(j,j) minus a sum of squares.
    if (!(pivot > pivot_tol * H(j, j))) return false;
    const double diagonal = std::sqrt(pivot);
    l_(j, j) = diagonal;
    if (below > 1) l_.col(j).tail(below - 1) /= diagonal;
  }
  // J0 = L^-T is formed only when a Solve first adds a constraint (PrepareJ): at the MPC's usual
  // optimum nothing is active, and then L alone gives the answer.
  j0_valid_ = false;
  hessian_state_ = HessianState::kFactorised;
  return true;
}

void DenseQpSolver::SetConstraints(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                   const Eigen::Ref<const Eigen::VectorXd>& lbA,
                                   const Eigen::Ref<const Eigen::VectorXd>& ubA,
                                   const Eigen::Ref<const Eigen::VectorXd>& lb,
                                   const Eigen::Ref<const Eigen::VectorXd>& ub) {
  const Eigen::Index m = A.rows();
  // An empty A may come as 0 x 0 or 0 x n.
  if (m > max_rows_ || (m > 0 && A.cols() != n_) || lbA.size() != m || ubA.size() != m ||
      lb.size() != n_ || ub.size() != n_) {
    throw std::invalid_argument("DenseQpSolver::SetConstraints: sizes do not match");
  }
  m_ = static_cast<int>(m);
  const int total = n_ + m_;
  lower_.head(n_) = lb;
  upper_.head(n_) = ub;
  lower_.segment(n_, m_) = lbA;
  upper_.segment(n_, m_) = ubA;
  bool valid = true;
  if (m_ > 0) {
    // One pass per column (contiguous, vectorised): copy it and accumulate the squared row norms.
    // A finite sum of squares also proves every entry of the row finite (a NaN or inf makes it NaN
    // or inf; so does an entry above 1e154, which is no sensible constraint either).
    auto squared = norm_.segment(n_, m_);
    squared.setZero();
    for (int j = 0; j < n_; ++j) {
      const auto column = A.col(j);
      a_.col(j).head(m_) = column;
      squared += column.cwiseAbs2();
    }
    const double sqrt_n = std::sqrt(static_cast<double>(n_));
    for (int i = n_; i < total; ++i) {
      if (!std::isfinite(norm_[i])) valid = false;
      norm_[i] = std::sqrt(norm_[i]);
      abs_norm_[i] = sqrt_n * norm_[i];  // bounds the 1-norm, for the rounding floor
      // A zero row gets weight 1 so that an infeasible one is still picked (and then found
      // infeasible) instead of dividing by zero.
      inv_norm_[i] = norm_[i] > 0.0 ? 1.0 / norm_[i] : 1.0;
    }
  }
  num_equalities_ = 0;
  for (int c = 0; c < total; ++c) {
    const double lo = lower_[c];
    const double hi = upper_[c];
    // NaN fails every comparison, so it is caught here too.
    if (!(lo <= hi) || !(lo < kInf) || !(hi > -kInf)) valid = false;
    is_equality_[c] = lo == hi ? 1 : 0;
    if (lo == hi) equalities_[num_equalities_++] = c;
  }
  constraints_valid_ = valid;
}

double DenseQpSolver::ConstraintValue(int c) const {
  return c < n_ ? x_[c] : a_.row(c - n_).dot(x_);
}

void DenseQpSolver::PrepareJ() {
  if (!j0_valid_) {
    // J0 = L^-T, upper triangular, column by column: from L' J0 = I,
    // J0(0:i, i) = -J0(0:i, 0:i) L(i, 0:i)' / L(i, i) and J0(i, i) = 1 / L(i, i). The dense gemv
    // over the triangular block (zeros below) is faster at this size than a triangular product
    // (measured 3.2 us against 5.6 us, and 11 us for Eigen's triangular solve against I).
    j0_.setZero();
    for (int i = 0; i < n_; ++i) {
      const double inv_diagonal = 1.0 / l_(i, i);
      if (i > 0) {
        tmp_.head(i) = l_.row(i).head(i).transpose();
        j0_.col(i).head(i).noalias() = j0_.topLeftCorner(i, i) * tmp_.head(i);
        j0_.col(i).head(i) *= -inv_diagonal;
      }
      j0_(i, i) = inv_diagonal;
    }
    j0_valid_ = true;
  }
  j_ = j0_;
  j_ready_ = true;
}

double DenseQpSolver::ComputeStep(int c, double side, bool* dependent) {
  if (!j_ready_) PrepareJ();
  if (c < n_) {
    d_ = j_.row(c).transpose();  // J' e_c: bounds need no product
  } else {
    row_ = a_.row(c - n_).transpose();  // contiguous copy for the gemv
    d_.noalias() = j_.transpose() * row_;
  }
  if (side < 0.0) d_ = -d_;
  const int q = num_active_;
  const int rest = n_ - q;
  if (rest > 0) {
    z_.noalias() = j_.rightCols(rest) * d_.tail(rest);
  } else {
    z_.setZero();
  }
  if (q > 0) {
    r_dir_.head(q) = d_.head(q);
    r_fac_.topLeftCorner(q, q).triangularView<Eigen::Upper>().solveInPlace(r_dir_.head(q));
  }
  // z' n = |d2|^2 in exact arithmetic; the right-hand form cannot come out negative.
  const double zn = rest > 0 ? d_.tail(rest).squaredNorm() : 0.0;
  *dependent = !(zn > kDependenceTol * kDependenceTol * d_.squaredNorm());
  return zn;
}

void DenseQpSolver::AddActive(int c, double side) {
  const int q = num_active_;
  const int rest = n_ - q;
  // Map d2 = d(q:n) onto its first entry with P = I - beta v v', v = d2 + sigma |d2| e1, applied as
  // J2 <- J2 P. J2 v = J2 d2 + sigma |d2| J2 e1 = z + sigma |d2| J(:, q), so the whole update is
  // J2 -= beta (J2 v) v'. sigma = sign(d2(0)) avoids cancellation in v(0).
  double diagonal = d_[q];
  if (rest > 1) {
    const double alpha = d_.tail(rest).norm();
    const double sigma = d_[q] >= 0.0 ? 1.0 : -1.0;
    const double beta = 1.0 / (alpha * (alpha + std::abs(d_[q])));
    tmp_ = z_ + (sigma * alpha) * j_.col(q);
    tmp_ *= beta;
    d_[q] += sigma * alpha;  // d_.tail(rest) is now v
    j_.rightCols(rest).noalias() -= tmp_ * d_.tail(rest).transpose();
    diagonal = -sigma * alpha;
  }
  r_fac_.col(q).head(q) = d_.head(q);
  r_fac_(q, q) = diagonal;
  active_[q] = c;
  side_[q] = side;
  position_of_[c] = q;
  num_active_ = q + 1;
}

void DenseQpSolver::DropActive(int position) {
  position_of_[active_[position]] = -1;
  const int q = num_active_;
  for (int i = position; i < q - 1; ++i) {
    active_[i] = active_[i + 1];
    side_[i] = side_[i + 1];
    u_[i] = u_[i + 1];
    position_of_[active_[i]] = i;
    r_fac_.col(i).head(i + 2) = r_fac_.col(i + 1).head(i + 2);
  }
  // u_[q] is the multiplier of the constraint being added; it moves down with the others.
  u_[q - 1] = u_[q];
  u_[q] = 0.0;
  num_active_ = q - 1;
  // R is now upper Hessenberg from column `position` on: rotate rows (j, j+1) to clear R(j+1, j),
  // and apply the same rotation to columns (j, j+1) of J to keep J' N = [R; 0].
  for (int j = position; j < num_active_; ++j) {
    const double b = r_fac_(j + 1, j);
    if (b == 0.0) continue;
    double h;
    const Eigen::JacobiRotation<double> rot = ZeroingRotation(r_fac_(j, j), b, &h);
    r_fac_(j, j) = h;
    r_fac_(j + 1, j) = 0.0;
    const int right = num_active_ - j - 1;
    if (right > 0) {
      auto rows = r_fac_.block(j, j + 1, 2, right);
      rows.applyOnTheLeft(0, 1, rot.transpose());
    }
    j_.applyOnTheRight(j, j + 1, rot);
  }
}

void DenseQpSolver::RecomputeFromActiveSet(const Eigen::VectorXd& g) {
  // With x = J w, the active constraints N' x = b read R' w1 = b (from J' N = [R; 0]), and since
  // J' H J = I the objective is 1/2 |w|^2 + (J' g)' w, minimised over w2 by w2 = -(J' g)2. The
  // multipliers solve [R; 0] u = J' (H x + g) = w + J' g (J' H = J^-1), so R u = w1 + (J' g)1.
  const int q = num_active_;
  const auto upper_r = r_fac_.topLeftCorner(q, q).triangularView<Eigen::Upper>();
  tmp_.noalias() = j_.transpose() * g;
  for (int k = 0; k < q; ++k) {
    const int c = active_[k];
    d_[k] = side_[k] * (side_[k] > 0.0 ? lower_[c] : upper_[c]);
  }
  upper_r.transpose().solveInPlace(d_.head(q));
  d_.tail(n_ - q) = -tmp_.tail(n_ - q);
  x_.noalias() = j_ * d_;
  u_.head(q) = d_.head(q) + tmp_.head(q);
  upper_r.solveInPlace(u_.head(q));
}

QpInfo DenseQpSolver::Solve(const Eigen::VectorXd& g, Eigen::VectorXd* x, Eigen::VectorXd* y) {
  return SolveImpl(g, {}, x, y);
}

QpInfo DenseQpSolver::SolveWithHotStart(const Eigen::VectorXd& g, std::span<const int> guess,
                                        Eigen::VectorXd* x, Eigen::VectorXd* y) {
  return SolveImpl(g, guess, x, y);
}

QpInfo DenseQpSolver::SolveImpl(const Eigen::VectorXd& g, std::span<const int> guess,
                                Eigen::VectorXd* x, Eigen::VectorXd* y) {
  QpInfo info;
  const auto fail = [&](QpStatus status) {
    info.status = status;
    num_last_active_ = 0;
    if (x != nullptr) x->setZero(n_);
    if (y != nullptr) y->setZero(n_ + m_);
    return info;
  };
  if (x == nullptr || g.size() != n_) return fail(QpStatus::kInvalidInput);
  if (hessian_state_ == HessianState::kNotConvex) return fail(QpStatus::kNotConvex);
  if (hessian_state_ != HessianState::kFactorised || !constraints_valid_ || !g.allFinite()) {
    return fail(QpStatus::kInvalidInput);
  }

  const int total = n_ + m_;
  const double feas_tol = settings_.feasibility_tol;
  const int max_iterations = settings_.max_iterations;
  int iterations = 0;
  QpStatus status = QpStatus::kOptimal;

  // Unconstrained minimum x = -H^-1 g, J = L^-T, empty active set (GI step 0).
  x_ = -g;  // x = -L^-T L^-1 g
  l_.triangularView<Eigen::Lower>().solveInPlace(x_);
  l_.triangularView<Eigen::Lower>().transpose().solveInPlace(x_);
  j_ready_ = false;  // J = J0 is set up when the first constraint is added
  num_active_ = 0;
  u_.setZero();
  std::fill(position_of_.begin(), position_of_.begin() + total, -1);

  // Equalities first, each with a full step (its multiplier has no sign). One that depends on
  // those already added is skipped: if it is consistent it holds already, and if not the main loop
  // finds it violated and reports infeasibility.
  for (int e = 0; e < num_equalities_ && status == QpStatus::kOptimal; ++e) {
    const int c = equalities_[e];
    bool dependent;
    const double zn = ComputeStep(c, 1.0, &dependent);
    if (dependent) continue;
    if (iterations >= max_iterations) {
      status = QpStatus::kIterationLimit;
      break;
    }
    const double t = (lower_[c] - ConstraintValue(c)) / zn;
    const int q = num_active_;
    x_ += t * z_;
    u_.head(q) -= t * r_dir_.head(q);
    u_[q] = t;
    AddActive(c, 1.0);
    ++iterations;
  }

  // Hot start: make the guessed constraints active with full steps, as for the equalities (the
  // step length may be negative: a guessed constraint that holds strictly is pulled onto its
  // bound). x is then the minimiser on their intersection, but some multipliers may be negative.
  for (std::size_t e = 0; e < guess.size() && status == QpStatus::kOptimal; ++e) {
    const int entry = guess[e];
    if (entry == 0) continue;
    const int c = (entry > 0 ? entry : -entry) - 1;
    const double side = entry > 0 ? 1.0 : -1.0;
    if (c >= total || position_of_[c] >= 0 || is_equality_[c]) continue;
    const double bound = side > 0.0 ? lower_[c] : upper_[c];
    if (std::isinf(bound)) continue;
    bool dependent;
    const double zn = ComputeStep(c, side, &dependent);
    if (dependent) continue;
    if (iterations >= max_iterations) {
      status = QpStatus::kIterationLimit;
      break;
    }
    const double t = side * (bound - ConstraintValue(c)) / zn;
    const int q = num_active_;
    x_ += t * z_;
    u_.head(q) -= t * r_dir_.head(q);
    u_[q] = t;
    AddActive(c, side);
    ++iterations;
  }
  // Restore dual feasibility: drop the inequality with the most negative multiplier (scaled by
  // its normal) and move to the minimiser without it. With u_k n_k left over in
  // H x + g = N u + u_k n_k after the drop, the GI step along z, -r for n_k with length -u_k
  // removes it: x -= u_k z, u += u_k r. Each pass shrinks the active set, so this ends.
  while (status == QpStatus::kOptimal && !guess.empty()) {
    int worst = -1;
    double most_negative = 0.0;
    for (int k = 0; k < num_active_; ++k) {
      if (is_equality_[active_[k]]) continue;
      const double scaled = u_[k] * norm_[active_[k]];
      if (scaled < most_negative) {
        most_negative = scaled;
        worst = k;
      }
    }
    if (worst < 0) break;
    if (iterations >= max_iterations) {
      status = QpStatus::kIterationLimit;
      break;
    }
    const int c = active_[worst];
    const double side = side_[worst];
    const double uk = u_[worst];
    u_[num_active_] = 0.0;  // no constraint is being added
    DropActive(worst);
    bool dependent;
    ComputeStep(c, side, &dependent);
    if (!dependent) x_ -= uk * z_;
    u_.head(num_active_) += uk * r_dir_.head(num_active_);
    ++iterations;
  }

  int recomputations = 0;
  bool recomputed = false;  // x_ and u_ are fresh from RecomputeFromActiveSet
  while (status == QpStatus::kOptimal) {
    // GI step 1: pick the most violated inactive constraint, violation scaled by |n| so that the
    // choice does not depend on how a row is scaled.
    values_.head(n_) = x_;
    if (m_ > 0) values_.segment(n_, m_).noalias() = a_.topRows(m_) * x_;
    const double rounding = kRoundingFactor * kEps * x_.lpNorm<Eigen::Infinity>();
    int ip = -1;
    double side = 0.0;
    double violation = 0.0;
    double best = 0.0;
    // The scan runs over every constraint at every addition; raw pointers keep it free of
    // Eigen's index checks in builds without NDEBUG.
    const double* value = values_.data();
    const double* lower = lower_.data();
    const double* upper = upper_.data();
    const double* abs_norm = abs_norm_.data();
    const double* inv_norm = inv_norm_.data();
    const int* position = position_of_.data();
    for (int c = 0; c < total; ++c) {
      const double below = lower[c] - value[c];
      const double above = value[c] - upper[c];
      const double viol = std::max(below, above);
      if (!(viol > feas_tol + rounding * abs_norm[c]) || position[c] >= 0) continue;
      const double scaled = viol * inv_norm[c];
      if (scaled > best) {
        best = scaled;
        ip = c;
        side = below >= above ? 1.0 : -1.0;
        violation = viol;
      }
    }
    if (ip < 0) {
      // Primal feasible: optimal. The path's x carries rounding in proportion to the points it
      // passed through (a hot start from a poor guess can pass far away), so x and u are
      // recomputed from the final factorisation and checked once more. Twice at most: after
      // that, what the scan finds is rounding.
      if (recomputed || iterations == 0 || num_active_ == 0 || recomputations == 2) break;
      RecomputeFromActiveSet(g);
      ++recomputations;
      recomputed = true;
      continue;
    }
    recomputed = false;

    // GI step 2: add ip, possibly after dropping constraints that block the dual step.
    u_[num_active_] = 0.0;
    while (true) {
      bool dependent;
      const double zn = ComputeStep(ip, side, &dependent);
      const int q = num_active_;
      // Step 2b: largest dual step that keeps the active inequality multipliers >= 0.
      double block_tol = 0.0;
      if (dependent) {
        double largest = 0.0;
        for (int k = 0; k < q; ++k) {
          largest = std::max(largest, std::abs(r_dir_[k]) * norm_[active_[k]]);
        }
        block_tol = kRatioTol * largest;
      }
      double t1 = kInf;
      int drop = -1;
      for (int k = 0; k < q; ++k) {
        if (is_equality_[active_[k]]) continue;
        const double rk = r_dir_[k];
        if (!(rk > 0.0) || !(rk * norm_[active_[k]] > block_tol)) continue;
        const double ratio = u_[k] / rk;
        if (ratio < t1) {
          t1 = ratio;
          drop = k;
        }
      }
      // Step 2b: full step that makes ip hold. Dependent normals cannot move x.
      const double t2 = dependent ? kInf : violation / zn;
      const double t = std::min(t1, t2);
      if (!(t < kInf)) {
        // No primal direction and no dual ratio: by Farkas' lemma the constraints are
        // inconsistent (GI Sec. 3, step 2c(i)).
        status = QpStatus::kInfeasible;
        break;
      }
      if (iterations >= max_iterations) {
        status = QpStatus::kIterationLimit;
        break;
      }
      ++iterations;
      if (!dependent) x_ += t * z_;
      u_.head(q) -= t * r_dir_.head(q);
      u_[q] += t;
      if (t2 <= t1) {  // full step: ip is now active
        AddActive(ip, side);
        break;
      }
      // Partial step: drop the blocking constraint and try ip again from the new point.
      u_[drop] = 0.0;
      DropActive(drop);
      const double v = ConstraintValue(ip);
      // Still violated in exact arithmetic (the step was shorter than t2). If rounding says
      // otherwise, add ip with a zero step rather than lose its multiplier u_[q].
      violation = std::max(0.0, side > 0.0 ? lower_[ip] - v : v - upper_[ip]);
    }
  }

  if (!x_.allFinite() || !u_.head(num_active_).allFinite()) {
    // Only reachable through overflow on extreme data; never hand out a non-finite x.
    x_.setZero();
    num_active_ = 0;
    if (status == QpStatus::kOptimal) status = QpStatus::kIterationLimit;
  }

  num_last_active_ = num_active_;
  for (int k = 0; k < num_active_; ++k) {
    last_active_[k] = side_[k] > 0.0 ? active_[k] + 1 : -(active_[k] + 1);
  }
  *x = x_;
  if (y != nullptr) {
    y->setZero(total);
    for (int k = 0; k < num_active_; ++k) (*y)[active_[k]] = -side_[k] * u_[k];
  }
  // x' H x = |L' x|^2; (L' x)_j = L(j:n, j) . x(j:n) reads contiguous columns of the factor.
  for (int j = 0; j < n_; ++j) {
    tmp_[j] = l_.col(j).tail(n_ - j).dot(x_.tail(n_ - j));
  }
  info.status = status;
  info.iterations = iterations;
  info.active_constraints = num_active_;
  info.objective = 0.5 * tmp_.squaredNorm() + g.dot(x_);
  return info;
}

}  // namespace wardfleet::controller
