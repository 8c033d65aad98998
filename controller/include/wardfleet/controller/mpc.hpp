#pragma once
// The integrated local planning and tracking controller of the seed paper (Sec. III.B-D): a
// linear time-varying MPC on the delta-u augmented model (Eq. 14), condensed into a dense QP with
// the APF (Eq. 15-17) approximated as a quadratic at every horizon step, the tracking and effort
// cost of Eq. (20) and the constraints of Eq. (23)-(26). wardfleet's remedy for the paper's stall
// in front of blocking obstacles (candidate ways round, docs/controller.md) is part of Step().

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/controller/obstacle.hpp"
#include "wardfleet/controller/qp_solver.hpp"
#include "wardfleet/controller/settings.hpp"
#include "wardfleet/controller/types.hpp"

namespace wardfleet::controller {

/// What the controller knows at step k.
struct MpcInput {
  State state;           ///< zeta(k), measured or estimated
  Input previous_input;  ///< u(k-1), the input applied over the last sample period
  /// eta_Ref(k+i+1) for i = 0, 1, ...: at least N_p points at the controller's T_s; the remedy
  /// reads up to N_p + lookahead_steps points when they are given.
  std::span<const ReferencePoint> reference;
  std::span<const Obstacle> obstacles;  ///< current state of every obstacle (CVTR over the horizon)
  std::span<const Segment> walls;  ///< boundaries, each an APF term with the boundary constants
};

enum class MpcStatus {
  kOptimal,               ///< the QP was solved; command is its first input
  kFallbackInfeasible,    ///< QP infeasible: safe fallback applied
  kFallbackSolverLimit,   ///< QP hit its iteration limit: safe fallback applied
  kFallbackNumerical,     ///< non-finite model/QP data (e.g. Eq. 3 at delta = +-pi/2): fallback
  kFallbackInvalidInput,  ///< non-finite state, input, obstacle or wall: fallback
};
const char* ToString(MpcStatus status);
inline bool IsFallback(MpcStatus s) { return s != MpcStatus::kOptimal; }

/// One candidate way round, as solved in a step.
struct CandidateReport {
  double lateral_shift = 0.0;  ///< m, to the left of the reference (0: the reference itself)
  double score = 0.0;          ///< the candidate's true cost (docs/controller.md)
  QpStatus qp_status = QpStatus::kInvalidInput;
  int qp_iterations = 0;
};

struct MpcResult {
  /// u(k) to apply now: for every status within u_min/u_max and the rate limits of Eq. (23)-(24).
  Input command = Input::Zero();
  MpcStatus status = MpcStatus::kOptimal;
  /// Predicted states zeta(k+1..k+N_p) of the applied solution (the linear prediction; on
  /// fallback the fallback input rolled out with the model).
  std::vector<State> predicted_states;
  /// Planned inputs u(k..k+N_p-1) (held after N_c).
  std::vector<Input> planned_inputs;
  std::vector<CandidateReport> candidates;  ///< every candidate solved in this step
  int chosen_candidate = -1;                ///< index into candidates, -1 on fallback
  int qp_iterations = 0;                    ///< summed over candidates
  /// The linearised wheel-speed-difference constraint value of Eq. (19) at the first step.
  double linearised_speed_difference = 0.0;
};

/// One QP as it was solved, for inspection (`scenario run --dump-qp`).
struct QpRecord {
  std::string label;  ///< which candidate ("candidate 0, shift +0.00 m")
  const Eigen::MatrixXd* hessian;
  const Eigen::VectorXd* gradient;
  const Eigen::MatrixXd* constraint_matrix;
  const Eigen::VectorXd* constraint_lower;
  const Eigen::VectorXd* constraint_upper;
  const Eigen::VectorXd* variable_lower;
  const Eigen::VectorXd* variable_upper;
  const Eigen::VectorXd* solution;
  QpInfo info;
};

/// Receives every QP the controller solves (no ownership; called synchronously in Step()).
class QpObserver {
 public:
  virtual ~QpObserver() = default;
  virtual void OnQp(const QpRecord& record) = 0;
};

class MpcController {
 public:
  /// Throws std::invalid_argument (naming the field and value) for invalid geometry or settings.
  MpcController(VehicleGeometry geometry, MpcSettings settings);
  ~MpcController();
  MpcController(MpcController&&) noexcept;
  MpcController& operator=(MpcController&&) noexcept;

  /// One control step. Throws std::invalid_argument when fewer than N_p reference points are
  /// given; every other problem ends in a documented fallback with its status.
  const MpcResult& Step(const MpcInput& input);

  /// Forgets the previous solution (the next step linearises around the held previous input).
  void Reset();

  void set_qp_observer(QpObserver* observer);

  const MpcSettings& settings() const;
  const VehicleGeometry& geometry() const;

  /// The safe fallback of docs/controller.md: both wheels decelerate towards standstill as fast
  /// as u_min and the rate limit allow from the previous input; the steering angles are kept.
  static Input SafeFallback(const State& state, const Input& previous_input,
                            const MpcSettings& settings);

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wardfleet::controller
