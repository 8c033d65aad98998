#pragma once
// wardfleet's remedy for the paper's stall in front of an obstacle that blocks the reference
// (docs/controller.md, "Candidate ways round").
//
// The minimum-distance APF of Eq. (15) pushes straight back from the robot's flat front edge when
// the obstacle's closest point lies within the robot's width: it has no sideways gradient, and
// nothing in Eq. (20) tells the robot which way to go round. The scorer looks along the reference
// (N_p + lookahead points) for the first stretch where the footprint on the reference comes
// closer than blocking_clearance to an obstacle, finds the lateral gaps beside that stretch left
// between obstacles and walls, and proposes the reference shifted into the nearest gap on each
// side as further candidates beside the unshifted one. The MPC solves its QP for each (only the
// linear term changes, so the factorisation is shared) and applies the candidate whose true cost,
// the nonlinear Eq. (15) and tracking cost along the predicted horizon and then along the
// candidate's own path for the lookahead, is lowest, with hysteresis.

#include <Eigen/Core>
#include <span>
#include <utility>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/controller/obstacle.hpp"
#include "wardfleet/controller/settings.hpp"
#include "wardfleet/controller/types.hpp"

namespace wardfleet::controller {

class CandidateScorer {
 public:
  static constexpr int kMaxCandidates = 3;
  /// m; no candidate shifts the reference farther than this to either side.
  static constexpr double kMaxShift = 4.0;

  CandidateScorer(const VehicleGeometry& geometry, const MpcSettings& settings);

  /// Finds the candidates for one step. `reference` holds N_p + lookahead points (fewer near the
  /// end of a route); the spans must stay valid until the next Prepare. With generate == false
  /// only the unshifted reference is a candidate. With predict == false (the `plain` variant)
  /// obstacles are taken where they are now for every future point.
  void Prepare(const State& state, std::span<const ReferencePoint> reference,
               std::span<const Obstacle> obstacles, std::span<const Segment> walls, bool predict,
               bool generate);

  int num_candidates() const { return count_; }
  /// The candidate's reference (same length as the one given to Prepare); candidate 0 is the
  /// reference itself.
  std::span<const ReferencePoint> reference(int c) const { return references_[c]; }
  /// Lateral shift at the blocking stretch, m, positive to the left of the direction of travel.
  double shift(int c) const { return shifts_[c]; }
  /// -1 right, 0 unshifted, +1 left.
  int side(int c) const { return shifts_[c] > 0.0 ? 1 : (shifts_[c] < 0.0 ? -1 : 0); }

  /// The candidate's true cost: along the N_p predicted states, the tracking cost of Eq. (20)
  /// against the unshifted reference plus the nonlinear APF of Eq. (15) for every obstacle and
  /// wall (collision_penalty for each overlap), plus the effort of z; then, for each lookahead
  /// point, the footprint placed on the candidate's own reference there, scored the same way.
  double Score(int c, std::span<const State> predicted, const Eigen::VectorXd& z) const;

 private:
  double TrueApf(const ConvexPolygon& footprint, double t) const;
  double TimeAt(int j) const { return predict_ ? (j + 1) * settings_.sample_time : 0.0; }
  // Free lateral intervals beside the blocking stretch when every forbidden interval is widened
  // by `clearance`; in [-kMaxShift, kMaxShift].
  void FreeIntervals(double clearance, std::vector<std::pair<double, double>>* out);
  void BuildShifted(int c, double shift, double lateral_now, int j0, int j1);

  VehicleGeometry geometry_;
  MpcSettings settings_;
  double robot_radius_;
  bool predict_ = true;
  std::span<const Obstacle> obstacles_;
  std::span<const Segment> walls_;
  std::vector<ReferencePoint> references_[kMaxCandidates];
  double shifts_[kMaxCandidates] = {0.0, 0.0, 0.0};
  int count_ = 1;
  std::vector<Vec2> tangent_, normal_;
  std::vector<double> station_;
  std::vector<double> extent_;  // each obstacle's reach from its reference point
  std::vector<std::pair<double, double>> forbidden_, work_, free_min_, free_pass_;
};

}  // namespace wardfleet::controller
