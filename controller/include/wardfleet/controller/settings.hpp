#pragma once
// MpcSettings: every tuning value of the APF-MPC in one struct. The defaults are the paper's
// Table I; the fields below "Beyond the paper" are wardfleet's and documented in
// docs/controller.md.

#include <Eigen/Core>
#include <string>
#include <string_view>

#include "wardfleet/controller/types.hpp"

namespace wardfleet::controller {

/// Which formulation the controller runs (docs/controller.md).
enum class Variant {
  /// The paper's formulation with its customisations (prediction of robot and obstacles over the
  /// horizon, wheel-speed-difference constraint), the slip-free rigid-body model, and the
  /// candidate-route remedy. The default.
  kProposed,
  /// The paper's "without customisation" (Discussion, Fig. 8): robot and obstacles held at their
  /// current positions over the horizon, no wheel-speed-difference constraint; remedy kept.
  kPlain,
  /// The paper transcribed as written: customisations on, Eq. (1)-(7) as printed, no remedy.
  kPaper,
};

const char* ToString(Variant variant);
/// Parses "proposed", "plain" or "paper"; throws std::invalid_argument naming the text otherwise.
Variant ParseVariant(std::string_view text);

/// The robot's geometry: the drive modules' positions and the footprint rectangle (centred on the
/// C.G.). Defaults: the paper's bed (Table I, paper-scenarios.md).
struct VehicleGeometry {
  double l_f = 1.2;     ///< m, C.G. to the front wheel; (0, 10]
  double l_r = 1.2;     ///< m, C.G. to the rear wheel; (0, 10]
  double length = 2.6;  ///< m, footprint along the body x axis; (0, 20]
  double width = 1.0;   ///< m, footprint across; (0, 10]

  /// Throws std::invalid_argument naming the field and value when a value is out of range.
  void Validate() const;
};

struct MpcSettings {
  // --- Table I ---------------------------------------------------------------------------------
  int horizon_steps = 20;    ///< N_p; [1, 100]
  int control_steps = 10;    ///< N_c, delta-u held at zero after it; [1, N_p]
  double sample_time = 0.1;  ///< T_s, s; (0, 1]
  /// Q of Eq. (20) on [X, Y, theta, v_f, v_r]; each >= 0.
  Eigen::Matrix<double, 5, 1> q_diag =
      (Eigen::Matrix<double, 5, 1>() << 2, 2, 6, 10, 10).finished();
  /// R of Eq. (20) on delta-u = [da_f, da_r, ddelta_f, ddelta_r]; each > 0 (keeps the QP strictly
  /// convex).
  Eigen::Matrix<double, 4, 1> r_diag =
      (Eigen::Matrix<double, 4, 1>() << 300, 300, 400, 400).finished();
  /// u_max of Eq. (24): [m/s^2, m/s^2, rad, rad]; a_max in (0, 10], delta_max in (0, pi/2].
  Input u_max = (Input() << 1.0, 1.0, 1.5707963267948966, 1.5707963267948966).finished();
  /// u_min of Eq. (24); each < the matching u_max, |delta_min| <= pi/2.
  Input u_min = -u_max;
  /// delta-u_max of Eq. (23), per step: [m/s^2, m/s^2, rad, rad]; each > 0.
  Input du_max = (Input() << 0.8, 0.8, 0.2617993877991494, 0.2617993877991494).finished();
  /// delta-u_min of Eq. (23); each < 0.
  Input du_min = -du_max;
  double wheel_speed_max = 1.4;   ///< eta_max of Eq. (25) on v_f and v_r, m/s; > wheel_speed_min
  double wheel_speed_min = -0.1;  ///< eta_min of Eq. (25), m/s; <= 0
  /// Bound of the linearised wheel-speed-difference constraint, Eq. (19) and (26), m/s; [0, 1].
  double speed_difference_bound = 0.1;
  double a_obs = 3.0;       ///< APF scale a of Eq. (15) for obstacles; >= 0
  double b_obs = 1.8;       ///< APF exponent b of Eq. (15) for obstacles; (0, 5]
  double a_boundary = 0.3;  ///< APF scale a of Eq. (15) for walls; >= 0
  double b_boundary = 1.1;  ///< APF exponent b of Eq. (15) for walls; (0, 5]

  // --- Beyond the paper (docs/controller.md) ---------------------------------------------------
  Variant variant = Variant::kProposed;
  /// m; obstacles and walls farther than this from the robot's footprint at a horizon step add no
  /// APF term there (their Eq. 15 value is below 3/5^3.6 = 0.01 at the default); (0, 100].
  double apf_cutoff_distance = 5.0;
  /// m; distances are floored here in Eq. (15) so that touching or overlapping shapes give a
  /// large but finite field; (0, 1].
  double apf_min_distance = 0.05;
  /// The APF's quadratic approximation in the whole pose (X, Y, theta), so that turning the
  /// footprint into a wall or obstacle costs (true), or in (X, Y) only as in the paper (false).
  /// The `paper` variant always uses (X, Y).
  bool apf_heading_terms = true;
  /// Keep the footprint on the free side of every wall near it with linearised hard constraints
  /// at every horizon step (true), so that the obstacles' far stronger APF cannot push the robot
  /// through a wall; the paper has none (false). The `paper` variant never has them.
  bool wall_constraints = true;
  /// m; clearance to walls the constraints demand (less where the operating trajectory is
  /// already closer: then no closer than it is); [0, 1].
  double wall_margin = 0.1;
  /// The same for obstacles (predicted with CVTR): a separating line per obstacle near the robot
  /// at every horizon step, as a hard constraint beside the APF cost (true); the paper has only
  /// the APF (false). Never in the `paper` variant.
  bool obstacle_constraints = true;
  /// m; clearance to obstacles the constraints demand (as wall_margin); [0, 1].
  double obstacle_margin = 0.1;
  /// rad; the heading stays within this of the reference heading over the horizon (a hard
  /// constraint, relaxed to the current error where that is larger); 0: no bound, as in the
  /// paper (the `paper` variant never has one); [0, pi].
  double max_heading_error = 0.6;
  /// Fraction kept of the walls' APF gradient where it pushes the robot back along the reference
  /// direction, at each horizon step; across the reference, in the heading, forward and in its
  /// curvature the field is Eq. (15) as is. The reference runs where the walls leave room, so
  /// their push back along it only holds the robot up: at a door both jambs lie ahead of its nose
  /// and the robot stopped in front of them. 1: as in the paper (the `paper` variant always);
  /// [0, 1].
  double wall_apf_along_path = 0.0;
  /// m; where the reference footprint of a horizon step passes closer than this to a wall, the
  /// wall's APF there is that of the wall moved back by the difference (its direction and growth
  /// unchanged). The planner's routes keep their margin but pass close to walls where they must
  /// (a bed turning in a corridor towards a door), and the walls' full field there held the
  /// robot's heading far behind the route's; the separation constraints keep the real margin.
  /// 0: Eq. (15) as is (the `paper` variant always); [0, 5].
  double wall_apf_reference_clearance = 0.5;
  /// m/s; while both wheel speeds are below this, the operating trajectory of the linearisation
  /// is rolled out with the inputs that would drive the reference (each wheel steered along its
  /// velocity in the reference's rigid motion, accelerated towards its reference speed) instead
  /// of the previous plan or the held input: at standstill the bilinear model about held inputs
  /// sees neither what steering does nor what speed does with the wheels straight, and a route
  /// starting with a turn in place made the bed crab or wait. With prediction only (`proposed`);
  /// 0: never, as in the paper (the `paper` variant always); [0, 1].
  double reference_seed_speed = 0.0;
  /// rad; at standstill (both wheel speeds below reference_seed_speed), a wheel whose angle is
  /// farther than this from the steering of the reference's first motion is turned towards it at
  /// the rate limit, the wheels held at rest, before the QP drives: at zero speed the linearised
  /// model sees nothing of what steering does, and a bed asked to turn in place crabbed out of
  /// its bay. With prediction only (`proposed`); 0: never (the `paper` variant always);
  /// [0, pi].
  double standstill_align_error = 0.0;
  /// m; walls and obstacles farther than this from the footprint at a horizon step get no
  /// separation constraint there; (0, 10].
  double separation_range = 0.6;
  /// Remedy (kProposed, kPlain): steps beyond N_p over which each candidate way round is scored
  /// along its own path; [0, 200].
  int lookahead_steps = 20;
  /// m; a footprint on the unshifted reference closer than this to an obstacle makes the obstacle
  /// "blocking" and candidate ways round are generated; [0, 5].
  double blocking_clearance = 0.3;
  /// m; clearance the shifted reference keeps from a blocking obstacle when the gap allows it
  /// (otherwise the reference goes through the middle of the gap); [0, 5].
  double pass_clearance = 0.5;
  /// m; narrowest clearance a gap must leave on both sides of the footprint to be a candidate;
  /// [0, pass_clearance].
  double min_gap_clearance = 0.1;
  /// m; distance along the reference over which a candidate's lateral shift ramps in and out;
  /// (0, 50].
  double shift_ramp_length = 4.0;
  /// A different candidate replaces the one in use only when its score is below
  /// (1 - candidate_hysteresis) times the current one's; [0, 1).
  double candidate_hysteresis = 0.2;
  /// Score added for each lookahead or horizon step at which a candidate's footprint overlaps an
  /// obstacle; > 0.
  double collision_penalty = 1e4;

  /// Throws std::invalid_argument naming the field and the offending value.
  void Validate() const;
};

}  // namespace wardfleet::controller
