#pragma once
// A dense convex QP solver for the MPC (paper Eq. 20-26): the dual active-set method of Goldfarb
// and Idnani (Math. Programming 27, 1983), on Eigen.
//
//   minimise    1/2 x' H x + g' x
//   subject to  lb  <=   x  <= ub      (bounds on the variables)
//               lbA <= A x  <= ubA     (two-sided general rows)
//
// H must be symmetric positive definite (the MPC's R makes it so). Infinite bounds mean "no bound";
// a row with lbA == ubA is an equality. Set up once for a size, then per problem: SetHessian
// (factorises H), SetConstraints, and any number of Solve(g) calls that share the factorisation
// (the MPC's candidates differ only in g).

#include <Eigen/Core>
#include <span>
#include <vector>

namespace wardfleet::controller {

enum class QpStatus {
  kOptimal,         ///< KKT conditions hold to the solver's tolerance
  kInfeasible,      ///< the constraints admit no point (detected by the dual method)
  kIterationLimit,  ///< max_iterations active-set changes without reaching optimality
  kNotConvex,       ///< H is not positive definite (SetHessian failed); nothing was solved
  kInvalidInput,    ///< a NaN in the data, lb > ub, or sizes that do not match
};

const char* ToString(QpStatus status);

struct QpSolverSettings {
  int max_iterations = 500;       ///< active-set changes per Solve; range [1, inf)
  double feasibility_tol = 1e-9;  ///< allowed constraint violation, absolute; range (0, 1e-3]
};

struct QpInfo {
  QpStatus status = QpStatus::kInvalidInput;
  int iterations = 0;          ///< active-set changes (additions and drops)
  int active_constraints = 0;  ///< size of the final active set
  double objective = 0.0;      ///< 1/2 x'Hx + g'x at the returned x
};

class DenseQpSolver {
 public:
  /// Sizes the workspace for n variables and up to max_rows general rows; no allocation later in
  /// SetHessian, SetConstraints or Solve for problems within these sizes.
  /// Throws std::invalid_argument when num_variables < 1, max_rows < 0 or a setting is out of
  /// its range. Until SetConstraints is called the problem has no constraints.
  DenseQpSolver(int num_variables, int max_rows, QpSolverSettings settings = {});

  /// Factorises H (n x n, symmetric; only its lower triangle is read). Returns false (and
  /// later Solve calls return kNotConvex) when H is not positive definite or has a NaN.
  /// "Not positive definite" includes numerically singular: a Cholesky pivot L(i,i)^2 at or
  /// below 1000 n eps H(i,i). An H of the wrong size also returns false; Solve then reports
  /// kInvalidInput (as it does before the first SetHessian).
  bool SetHessian(const Eigen::MatrixXd& H);

  /// A: m x n with m <= max_rows; lbA, ubA: m; lb, ub: n. Sizes that do not match throw
  /// std::invalid_argument; NaNs or crossed bounds are reported by Solve as kInvalidInput.
  void SetConstraints(const Eigen::Ref<const Eigen::MatrixXd>& A,
                      const Eigen::Ref<const Eigen::VectorXd>& lbA,
                      const Eigen::Ref<const Eigen::VectorXd>& ubA,
                      const Eigen::Ref<const Eigen::VectorXd>& lb,
                      const Eigen::Ref<const Eigen::VectorXd>& ub);

  /// Solves for the linear term g (n). On kOptimal, x is the minimiser; otherwise x holds the
  /// last iterate (finite) and must not be applied. y, when given, receives the multipliers:
  /// y.head(n) for the bounds and y.tail(m) for the rows, positive for an active upper bound and
  /// negative for an active lower bound, so that  H x + g + [I; A]' y = 0  at the optimum.
  /// x (and y) are resized to n (and n + m) if needed; pass them presized to stay allocation-free.
  /// A null x or a g of the wrong size returns kInvalidInput, as do an inf (not only a NaN) in g
  /// or A and a lower bound of +inf or upper bound of -inf; for kInvalidInput and kNotConvex x and
  /// y are set to zero. Should the iterates ever overflow (only on absurdly scaled data), x is set
  /// to zero and the status is kIterationLimit rather than a non-finite answer.
  QpInfo Solve(const Eigen::VectorXd& g, Eigen::VectorXd* x, Eigen::VectorXd* y = nullptr);

  /// Addition: Solve with a hot start from a guess of the active set, e.g. the previous
  /// candidate's or the previous step's active_set(). The guessed constraints are made active
  /// first, those whose multiplier then has the wrong sign are dropped again, and the dual
  /// iterations go on from there. The minimiser is the one Solve(g, x, y) finds (to rounding);
  /// the guess changes only the path, so a poor guess costs iterations, never correctness.
  /// Entries that are out of range, repeated, for a side whose bound is infinite, equalities
  /// (always active anyway) or linearly dependent on those before are skipped. Adding and dropping
  /// guessed constraints counts in QpInfo::iterations and against max_iterations. `guess` may be
  /// active_set() of this solver.
  QpInfo SolveWithHotStart(const Eigen::VectorXd& g, std::span<const int> guess, Eigen::VectorXd* x,
                           Eigen::VectorXd* y = nullptr);

  /// Addition: the active set at the end of the last Solve or SolveWithHotStart (whatever its
  /// status, except kInvalidInput and kNotConvex, which leave it empty): one entry per active
  /// constraint, c + 1 for its lower side and -(c + 1) for its upper side, where c < n is the
  /// bound on x_c and c >= n is row c - n. Valid until the next Solve.
  std::span<const int> active_set() const;

  int num_variables() const;
  int num_rows() const;

 private:
  enum class HessianState { kUnset, kFactorised, kNotConvex };

  // Constraint c in [0, n) is the bound on x_c, c in [n, n + m) is general row c - n. Each is one
  // constraint whose side (sign of its normal, +1 lower, -1 upper) is chosen when it is added.
  double ConstraintValue(int c) const;  // n_c' x without the side sign
  // d = J' n, z = J2 d2 (primal step), r = R^-1 d1 (dual step) for normal side * n_c; returns
  // |d2|^2 and sets *dependent when n_c is numerically in the span of the active normals.
  double ComputeStep(int c, double side, bool* dependent);
  void PrepareJ();  // J = J0 for this Solve, computing J0 = L^-T first if this H needs it
  void AddActive(int c, double side);  // appends c; uses d_ and z_ from ComputeStep
  void DropActive(int position);       // removes the constraint at this active-set position
  // Recomputes x and the multipliers from the factorisation of the final active set, free of the
  // rounding the path accumulated.
  void RecomputeFromActiveSet(const Eigen::VectorXd& g);
  QpInfo SolveImpl(const Eigen::VectorXd& g, std::span<const int> guess, Eigen::VectorXd* x,
                   Eigen::VectorXd* y);

  int n_;
  int max_rows_;
  int m_ = 0;
  QpSolverSettings settings_;
  HessianState hessian_state_ = HessianState::kUnset;
  bool constraints_valid_ = true;

  Eigen::MatrixXd l_;              // H = L L', L in the lower triangle
  Eigen::MatrixXd j0_;             // L^-T, the starting J of every Solve, computed on first use
  bool j0_valid_ = false;          // j0_ belongs to the current H
  bool j_ready_ = false;           // j_ has been set up for the current Solve
  Eigen::MatrixXd j_;              // J = L^-T Q, Q orthogonal (Goldfarb-Idnani Sec. 3)
  Eigen::MatrixXd r_fac_;          // R: J' N = [R; 0] for the active normals N
  Eigen::MatrixXd a_;              // max_rows x n, the general rows
  Eigen::VectorXd lower_, upper_;  // n + max_rows: bounds, then rows
  // 2-norm of each constraint normal, its inverse (1 for zero rows), and sqrt(n) times the 2-norm
  // (a bound on the 1-norm, for the rounding floor of the feasibility test).
  Eigen::VectorXd norm_, inv_norm_, abs_norm_;
  std::vector<char> is_equality_;  // lower == upper
  std::vector<int> equalities_;    // the equality constraints, in index order
  int num_equalities_ = 0;

  Eigen::VectorXd x_, d_, z_, r_dir_, u_, tmp_;
  Eigen::VectorXd values_;        // n + max_rows: x, then A x (the constraint values)
  Eigen::VectorXd row_;           // one row of A, contiguous
  std::vector<int> active_;       // constraint at each active-set position
  std::vector<double> side_;      // its side
  std::vector<int> position_of_;  // active-set position of each constraint, -1 if inactive
  int num_active_ = 0;
  std::vector<int> last_active_;  // active_set() storage, n entries
  int num_last_active_ = 0;
};

}  // namespace wardfleet::controller
