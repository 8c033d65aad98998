#include "wardfleet/fleet/coordinator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/controller/model.hpp"
#include "wardfleet/map/clearance.hpp"

namespace wardfleet::fleet {

using controller::Require;

using controller::Input;
using controller::MpcStatus;
using controller::Obstacle;
using controller::ReferencePoint;
using controller::State;
using controller::Vec2;

const char* ToString(Lead lead) {
  switch (lead) {
    case Lead::kEither:
      return "either";
    case Lead::kFront:
      return "front";
    case Lead::kRear:
      return "rear";
  }
  return "?";
}

const char* ToString(Activity activity) {
  switch (activity) {
    case Activity::kIdle:
      return "idle";
    case Activity::kDriving:
      return "driving";
    case Activity::kArrived:
      return "arrived";
    case Activity::kNoRoute:
      return "no_route";
    case Activity::kTurning:
      return "turning";
    case Activity::kDocking:
      return "docking";
  }
  return "unknown";
}

const char* ToString(CommandSource source) {
  switch (source) {
    case CommandSource::kDock:
      return "dock";
    case CommandSource::kHold:
      return "hold";
    case CommandSource::kTurnInPlace:
      return "turn_in_place";
    case CommandSource::kTracker:
      return "tracker";
    case CommandSource::kMpc:
      return "mpc";
  }
  return "unknown";
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// m; a robot coming the other way this far to either side of the heading line still counts as
// oncoming (keep right), so that swerving round it does not end the rule.
constexpr double kOncomingLateral = 4.0;

// s; the instants at which two robots' plans are compared for whether they interact.
constexpr double kInteractionStep = 0.5;

// m; spacing of the route-ahead samples the traffic rules compare.
constexpr double kPathSpacing = 0.25;

// m; a turn in place does not start while another robot or a person is within the circle the
// footprint sweeps plus this.
constexpr double kSweepMargin = 0.3;
// m; nor where its own footprint, swept through the turn, comes closer than this to a wall (the
// robot is not where the planner validated the turn).
constexpr double kTurnWallClearance = 0.03;

// The robot stands between a place and its approach and is sent to that place: RouteEnds' two
// poses (nearly) the same. It moves straight in, with no route.
bool StraightIn(const RouteEnds& ends) {
  return ends.leave_via && ends.enter_via &&
         std::hypot(ends.leave_via->x - ends.enter_via->x, ends.leave_via->y - ends.enter_via->y) <
             0.1;
}

// m; a straight move (RouteEnds' place and approach the same) this far backwards along the
// robot's axis is led by its rear, where it may lead.
constexpr double kStraightAhead = 0.05;
// rad; a route moving this far off its heading (either way) moves sideways: a tight stretch.
constexpr double kSidewaysAngle = 0.35;

// m; a robot this close to the line between a place and its approach is on its straight move.
constexpr double kOnDockLine = 0.35;

// Obstacle ids: robots by their coordinator number, people and objects after them.
constexpr int kPeopleIdBase = 1'000'000;

Pose2 PoseOf(const State& x) {
  return Pose2{x[controller::kX], x[controller::kY], x[controller::kTheta]};
}

double Speed(const State& x) {
  return 0.5 * (std::abs(x[controller::kVf]) + std::abs(x[controller::kVr]));
}

// The world-frame velocity of the C.G. for the robot's state and steering.
Vec2 WorldVelocity(const RobotModel& model, const State& x, const Input& u) {
  const controller::BodyVelocity b =
      controller::BodyVelocityOf(controller::ModelForm::kRigidBody, model.geometry, x, u);
  const double c = std::cos(x[controller::kTheta]), s = std::sin(x[controller::kTheta]);
  return Vec2(c * b.v_x - s * b.v_y, s * b.v_x + c * b.v_y);
}

}  // namespace

void CoordinatorSettings::Validate() const {
  constexpr const char* kOwner = "CoordinatorSettings";
  mpc.Validate();
  turn.Validate();
  dock.Validate();
  speed.Validate();
  Require(dock_clearance >= 0.0 && dock_clearance <= 2.0, kOwner, "dock_clearance", dock_clearance,
          "[0, 2] m");
  Require(dock_lookahead >= 0.0 && dock_lookahead <= 5.0, kOwner, "dock_lookahead", dock_lookahead,
          "[0, 5] m");
  track.Validate();
  Require(tight_clearance >= 0.0 && tight_clearance <= 1.0, kOwner, "tight_clearance",
          tight_clearance, "[0, 1] m");
  Require(tight_lookahead >= 0.0 && tight_lookahead <= 5.0, kOwner, "tight_lookahead",
          tight_lookahead, "[0, 5] m");
  Require(wall_guard_clearance >= 0.0 && wall_guard_clearance <= 0.5, kOwner,
          "wall_guard_clearance", wall_guard_clearance, "[0, 0.5] m");
  Require(max_replans_per_cycle >= 1, kOwner, "max_replans_per_cycle", max_replans_per_cycle,
          ">= 1");
  Require(guard_hold >= mpc.sample_time - 1e-9 && guard_hold <= 2.0, kOwner, "guard_hold",
          guard_hold, "[mpc.sample_time, 2] s");
  Require(robot_clearance >= mpc.obstacle_margin && robot_clearance <= 1.0, kOwner,
          "robot_clearance", robot_clearance, "[mpc.obstacle_margin, 1] m");
  Require(robot_guard_clearance >= 0.0 && robot_guard_clearance <= robot_clearance, kOwner,
          "robot_guard_clearance", robot_guard_clearance, "[0, robot_clearance] m");
  Require(goal_position_tolerance > 0.0 && goal_position_tolerance <= 2.0, kOwner,
          "goal_position_tolerance", goal_position_tolerance, "(0, 2] m");
  Require(goal_heading_tolerance > 0.0 && goal_heading_tolerance <= 3.2, kOwner,
          "goal_heading_tolerance", goal_heading_tolerance, "(0, pi] rad");
  Require(arrival_speed > 0.0 && arrival_speed <= 0.5, kOwner, "arrival_speed", arrival_speed,
          "(0, 0.5] m/s");
  Require(settle_radius >= goal_position_tolerance && settle_radius <= 5.0, kOwner, "settle_radius",
          settle_radius, "[goal_position_tolerance, 5] m");
  Require(settle_heading >= goal_heading_tolerance && settle_heading <= 3.2, kOwner,
          "settle_heading", settle_heading, "[goal_heading_tolerance, pi] rad");
  Require(settle_time > 0.0 && settle_time <= 60.0, kOwner, "settle_time", settle_time,
          "(0, 60] s");
  Require(replan_offset > 0.0 && replan_offset <= 10.0, kOwner, "replan_offset", replan_offset,
          "(0, 10] m");
  Require(replan_retry > 0.0 && replan_retry <= 600.0, kOwner, "replan_retry", replan_retry,
          "(0, 600] s");
  Require(lead_switch_gain >= 0.0 && lead_switch_gain <= 600.0, kOwner, "lead_switch_gain",
          lead_switch_gain, "[0, 600] s");
  Require(keep_right_offset >= 0.0 && keep_right_offset <= 2.0, kOwner, "keep_right_offset",
          keep_right_offset, "[0, 2] m");
  Require(keep_right_range >= 0.0 && keep_right_range <= 100.0, kOwner, "keep_right_range",
          keep_right_range, "[0, 100] m");
  Require(right_of_way_lookahead >= 0.0 && right_of_way_lookahead <= 50.0, kOwner,
          "right_of_way_lookahead", right_of_way_lookahead, "[0, 50] m");
  Require(right_of_way_margin >= 0.0 && right_of_way_margin <= 2.0, kOwner, "right_of_way_margin",
          right_of_way_margin, "[0, 2] m");
  Require(yield_stop_margin >= 0.0 && yield_stop_margin <= 5.0, kOwner, "yield_stop_margin",
          yield_stop_margin, "[0, 5] m");
  Require(interaction_margin >= 0.0 && interaction_margin <= 20.0, kOwner, "interaction_margin",
          interaction_margin, "[0, 20] m");
  Require(geometry_radius > 0.0 && geometry_radius <= 50.0, kOwner, "geometry_radius",
          geometry_radius, "(0, 50] m");
  if (std::abs(speed.sample_time - mpc.sample_time) > 1e-12) {
    throw std::invalid_argument(
        "CoordinatorSettings: speed.sample_time = " + std::to_string(speed.sample_time) +
        " s differs from mpc.sample_time = " + std::to_string(mpc.sample_time) + " s");
  }
}

class Coordinator::Impl {
 public:
  struct Entry {
    std::string id;
    int number = 0;  // obstacle id for the other robots' MPCs
    RobotModel model;
    std::unique_ptr<controller::MpcController> mpc;
    std::optional<DriveLimits> limits;
    std::optional<controller::TurnInPlace> turn;  // when settings.turn_in_place
    // Docking (RouteEnds): the manoeuvre (when settings.docking and the steering bounds allow
    // it), which end it is at, the pose it leaves by and the goal it enters.
    enum class DockStage { kNone, kOut, kIn };
    std::optional<controller::Dock> dock;
    DockStage dock_stage = DockStage::kNone;
    bool dock_started = false;
    bool dock_may_turn = false;  // kIn: it may turn in place where it stands (on the approach)
    Pose2 dock_start;            // where the straight move began
    // Tight stretches: the tracker (when settings.tight_tracking), which trajectory points are
    // tight, and whether it tracks now.
    std::optional<controller::PathTracker> tracker;
    std::vector<char> tight;
    bool tracking = false;
    std::optional<Pose2> leave_via;  // kOut: the approach pose it moves out to
    std::optional<Pose2> dock_goal;  // the goal it moves into from the route's end
    std::optional<planner::RouteFollower> follower;
    std::optional<Pose2> goal;
    Activity activity = Activity::kIdle;
    double route_length = 0.0;
    double retry_at = 0.0;
    int routes_planned = 0;
    int replans = 0;
    /// Its route needs planning again, but this cycle's replans were spent (max_replans_per_cycle).
    bool replan_due = false;
    int fallbacks = 0;
    int guard_stops = 0;
    MpcStatus last_status = MpcStatus::kOptimal;
    // The last plan: predicted states at plan_time + (i + 1) T_s.
    std::vector<State> plan;
    double plan_time = -std::numeric_limits<double>::infinity();
    bool keeping_right = false;
    double settled_since = 0.0;                   // s: since when it has been at rest near its goal
    double arrival_offset = 0.0;                  // m: from the goal when it arrived
    CommandSource source = CommandSource::kHold;  // which part made its last command
    // Its rear leads on this leg: inside the coordinator (routes, plans, manoeuvres, goals) it is
    // described as the robot turned round (controller::OtherEndLeading); observations come in
    // and commands go out in its own description.
    bool rear_leads = false;
  };

  // A robot as the others see it this cycle.
  struct Snapshot {
    Entry* entry;
    State state;
    Obstacle obstacle;
    double reach;  // m: circumradius + what it can travel within the horizon
  };

  struct Solve {
    Entry* entry;
    RobotObservation observation;
    RobotCommand command;
    std::vector<Obstacle> obstacles;
    std::vector<ReferencePoint> window;
    // The route ahead by distance (traffic rules): poses about kPathSpacing apart, the first the
    // robot's own, and their arc lengths.
    std::vector<ReferencePoint> path;
    std::vector<double> path_station;
    std::vector<controller::ConvexPolygon> path_outline, path_grown;
    std::array<double, 4> path_box{};  // x_min, y_min, x_max, y_max of the path's points
    bool driving = false;
    bool keeping_right = false;
    double stop_distance = std::numeric_limits<double>::infinity();  // yield: stop by here (m)
    std::string yielding_to;
    // Perceive's: whether it ran, and the walls near (the MPC's constraints).
    bool perceived = false;
    std::vector<controller::Segment> walls;
    const Snapshot* snapshot = nullptr;  // the robot's own, as the others see it
  };

  // A command source (docs/fleet.md, "Command sources"): one way of making a robot's command.
  // Command writes this cycle's command into solve.command and returns true, or returns false
  // when the robot is not its to drive now, and the policy asks the next part.
  class CommandPart {
   public:
    explicit CommandPart(Impl& c) : c_(c) {}
    virtual ~CommandPart() = default;
    virtual CommandSource source() const = 0;
    virtual bool Command(Solve& solve) = 0;

   protected:
    Impl& c_;
  };
  class DockPart;
  class HoldPart;
  class TurnPart;
  class TrackerPart;
  class MpcPart;

  Impl(const map::WorldMap& world, CoordinatorSettings settings)
      : world_(world), solid_(world.facility()), s_(std::move(settings)) {
    s_.Validate();
    MakeParts();
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  planner::RoutePlanner& PlannerFor(const RobotModel& model) {
    auto& p = planners_[model.kind];
    if (!p) {
      const planner::Footprint fp = model.footprint();
      p = std::make_unique<planner::RoutePlanner>(world_.grid(), fp, s_.planner,
                                                  planner::KeyPoses(world_.facility(), fp));
    }
    return *p;
  }

  Entry& Find(const std::string& id) {
    auto it = robots_.find(id);
    if (it == robots_.end()) throw std::invalid_argument("unknown robot '" + id + "'");
    return it->second;
  }

  // A route's reference: the robot's speed settings within its drive limits.
  planner::Trajectory ReferenceOf(const Entry& e, const planner::Route& route) const {
    planner::SpeedSettings speed = s_.speed;
    if (e.limits) {
      speed.cruise_speed = std::min(speed.cruise_speed, e.limits->speed);
      speed.door_speed = std::min(speed.door_speed, e.limits->speed);
      speed.acceleration = std::min(speed.acceleration, e.limits->acceleration);
      speed.turn_rate = std::min(speed.turn_rate, e.limits->steering_rate);
    }
    return planner::TimeParameterise(route.poses, e.model.geometry, speed,
                                     planner::FacilitySpeedLimit(world_.facility(), speed));
  }

  // `planned`: the route from `from` to e.goal when it is planned already (ChooseLead's).
  planner::Route Plan(Entry& e, const Pose2& from,
                      std::optional<planner::Route> planned = std::nullopt) {
    e.replan_due = false;
    planner::Route route = planned ? std::move(*planned) : PlannerFor(e.model).Plan(from, *e.goal);
    ++e.routes_planned;
    e.settled_since = t_;
    if (route.ok()) {
      e.follower.emplace(ReferenceOf(e, route), e.model.circumradius());
      e.route_length = route.length;
      MarkTight(e);
      e.activity = e.dock_stage == Entry::DockStage::kOut ? Activity::kDocking : Activity::kDriving;
    } else {
      e.follower.reset();
      e.route_length = 0.0;
      e.activity = Activity::kNoRoute;
      e.retry_at = t_ + s_.replan_retry;
    }
    return route;
  }

  // Either end leading: a pose of the robot as the coordinator describes it on this leg, and
  // back (the same map both ways: a half turn).
  static Pose2 HalfTurned(const Pose2& p) {
    return Pose2{p.x, p.y, controller::WrapAngle(p.heading + M_PI)};
  }
  static Pose2 Described(const Entry& e, const Pose2& p) {
    return e.rear_leads ? HalfTurned(p) : p;
  }
  /// Whether the robot's rear leads from `a` to `b` (its own poses): the route rear first when
  /// the lead allows it and it is quicker by lead_switch_gain. *chosen is then set to the chosen
  /// route (described with the chosen end leading) when it was planned.
  bool ChooseLead(Entry& e, const Pose2& a, const Pose2& b, Lead lead,
                  std::optional<planner::Route>* chosen);
  bool MayLeadRear(const Entry& e, Lead lead) const {
    return s_.either_end_leads && e.model.either_end_leads && lead != Lead::kFront;
  }
  /// SendTo with the robot's poses described with its leading end as the front.
  planner::Route SendDescribed(Entry& e, const Pose2& from, const Pose2& goal,
                               const RouteEnds& ends, std::optional<planner::Route> planned);

  void BeginCycle(double t, std::span<const RobotObservation> observations,
                  std::span<const Obstacle> people);
  void SolveOne(std::size_t k);
  /// SolveOne's command before the wall guard: the policy asks the command parts in order
  /// (parts_) and the first that takes the robot makes it.
  void SolveCommand(std::size_t k);
  /// The command parts in the order the policy asks them (CommandSource).
  void MakeParts();
  /// The robots, people and observed regions near the robot that its command must avoid, into
  /// solve.obstacles (once per solve; the turn, the tracker and the MPC ask for them).
  void Perceive(Solve& solve);
  /// The wall guard (CoordinatorSettings::wall_guard).
  void GuardWalls(Solve& solve);
  /// The robot guard (docs/fleet.md, "Wall guard"): in EndCycle, one robot after another, each
  /// command checked against the others' braking envelopes.
  void GuardRobots();
  /// Where the robot is at each period (poses at (i + 1) sample_time) when it applies `u` for
  /// `hold` periods from `x` and then brakes (SafeFallback) to a standstill.
  std::vector<Pose2> BrakingEnvelope(const Entry& e, State x, Input u, int hold) const;
  /// guard_hold in periods (at least one).
  int GuardHoldPeriods() const {
    return std::max(1, static_cast<int>(std::lround(s_.guard_hold / s_.mpc.sample_time)));
  }
  /// A command a guard replaces: braking now, marked guarded and counted.
  void BrakeForTheGuard(Solve& solve);
  const std::vector<RobotCommand>& EndCycle();

  RobotView View(const Entry& e) const {
    RobotView v;
    v.id = e.id;
    v.model = e.model;
    const bool turning = e.activity == Activity::kDriving && e.turn && e.turn->active();
    v.activity = turning ? Activity::kTurning : e.activity;
    v.goal = e.dock_goal ? e.dock_goal : e.goal;
    if (v.goal) v.goal = Described(e, *v.goal);
    v.rear_leads = e.rear_leads;
    v.route_length = e.route_length;
    if (e.follower && e.follower->trajectory().points.size() > 1) {
      v.route_progress = static_cast<double>(e.follower->progress()) /
                         static_cast<double>(e.follower->trajectory().points.size() - 1);
    }
    v.routes_planned = e.routes_planned;
    v.replans = e.replans;
    v.last_status = e.last_status;
    v.fallbacks = e.fallbacks;
    v.guard_stops = e.guard_stops;
    v.arrival_offset = e.arrival_offset;
    v.source = e.source;
    return v;
  }

  const map::WorldMap& world_;
  /// The facility's walls and fixtures, exactly (the guard's: the grid's cells overstate a door
  /// jamb by up to a cell, which held a bed turning into its room for good).
  map::ExactClearance solid_;
  CoordinatorSettings s_;
  std::map<RobotKind, std::unique_ptr<planner::RoutePlanner>> planners_;
  std::map<std::string, Entry> robots_;
  int next_number_ = 1;
  double t_ = 0.0;
  std::vector<Snapshot> snapshots_;
  std::vector<Obstacle> people_;
  std::vector<Solve> solves_;
  std::vector<RobotCommand> commands_;
  std::vector<std::string> unknown_;
  std::vector<std::unique_ptr<CommandPart>> parts_;

 private:
  Obstacle AsObstacle(const Entry& e, const State& x, const Input& u) const;
  void PrepareReferences();
  void ApplyRightOfWay();
  bool Oncoming(const Solve& solve) const;
  void KeepRight(const Entry& e, std::vector<ReferencePoint>* window) const;
  void HoldStill(Solve& solve) const;
  bool SweepIsClear(const Solve& solve) const;
  /// Whether a turn in place just started sweeps the footprint clear of the walls (at least
  /// kTurnWallClearance) at every heading on its way.
  bool TurnSweepFree(const Entry& e, const State& x) const;
  /// Marks the follower's trajectory points whose footprint keeps less than tight_clearance.
  void MarkTight(Entry& e) const;
  /// Whether a tight point lies within tight_lookahead ahead of the robot's progress point (or,
  /// while it tracks, 0.3 m behind it).
  bool TightNear(const Entry& e) const;
  /// Whether another robot or a person overlaps `area` now or within the next `horizon` s.
  bool MeetsOthers(const Entry& e, const controller::ConvexPolygon& area,
                   double horizon = 1.0) const;
  /// Whether another robot or a person is in the way of the route ahead (tracking).
  bool TrackBlocked(const Solve& solve, std::span<const ReferencePoint> ahead) const;
  /// Solve of a robot in a docking move (Activity::kDocking).
  void SolveDocking(Solve& solve);
  /// Distance of `pose` from the segment a-b.
  static double FromSegment(const Pose2& a, const Pose2& b, const Pose2& pose) {
    const Vec2 pa(a.x, a.y), ab = Vec2(b.x, b.y) - pa, p(pose.x, pose.y);
    const double u =
        ab.squaredNorm() > 1e-12 ? std::clamp((p - pa).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
    return (pa + u * ab - p).norm();
  }
  /// Whether the robot is farther than replan_offset from its straight move's line.
  bool DockStrayed(const Entry& e, const Pose2& pose) const {
    return FromSegment(e.dock_start, e.dock->target(), pose) > s_.replan_offset;
  }
  /// Whether another robot or a person is in the way of the docking move ahead.
  bool DockBlocked(const Solve& solve) const;
};

Obstacle Coordinator::Impl::AsObstacle(const Entry& e, const State& x, const Input& u) const {
  Obstacle o;
  o.id = e.number;
  o.shape = controller::ConvexPolygon::Rectangle(Pose2{}, e.model.geometry.length,
                                                 e.model.geometry.width);
  o.pose = PoseOf(x);
  o.velocity = WorldVelocity(e.model, x, u);
  // Its own last plan, re-sampled from now: the states predicted for plan_time + (i + 1) T_s.
  const double ts = s_.mpc.sample_time;
  const double age = t_ - e.plan_time;
  if (e.plan.size() >= 2 && age >= 0.0 && age < 0.5 * ts * static_cast<double>(e.plan.size())) {
    o.path_dt = ts;
    for (int i = 1;; ++i) {
      const double m = (age + i * ts) / ts - 1.0;  // index into plan
      if (m > static_cast<double>(e.plan.size() - 1)) break;
      const int j = static_cast<int>(std::floor(m));
      const double f = m - j;
      const State& a = e.plan[static_cast<std::size_t>(std::max(j, 0))];
      const State& b = e.plan[static_cast<std::size_t>(std::min<int>(j + 1, e.plan.size() - 1))];
      if (j < 0) {  // between now and the plan's first state
        const double g = m + 1.0;
        o.path.push_back(Pose2{o.pose.x + g * (a[0] - o.pose.x), o.pose.y + g * (a[1] - o.pose.y),
                               o.pose.heading + g * controller::WrapAngle(a[2] - o.pose.heading)});
      } else {
        o.path.push_back(Pose2{a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]),
                               a[2] + f * controller::WrapAngle(b[2] - a[2])});
      }
    }
  }
  return o;
}

void Coordinator::Impl::BeginCycle(double t, std::span<const RobotObservation> observations,
                                   std::span<const Obstacle> people) {
  t_ = t;
  solves_.clear();
  snapshots_.clear();
  unknown_.clear();
  people_.assign(people.begin(), people.end());
  for (Obstacle& p : people_) p.id += kPeopleIdBase;

  const double horizon_time = s_.mpc.horizon_steps * s_.mpc.sample_time;
  // Route planning runs in the cycle (it is what the cycle's start waits for): at most
  // max_replans_per_cycle of them; the rest keep their routes until a later cycle's turn.
  int replans_left = s_.max_replans_per_cycle;
  for (const RobotObservation& obs : observations) {
    auto it = robots_.find(obs.id);
    if (it == robots_.end()) {
      unknown_.push_back(obs.id);
      continue;
    }
    Entry& e = it->second;
    RobotObservation described = obs;
    if (e.rear_leads) {
      described.state = controller::OtherEndLeading(obs.state);
      described.previous_input = controller::OtherEndLeading(obs.previous_input);
    }
    const Pose2 pose = PoseOf(described.state);
    if (e.activity == Activity::kDriving && obs.state.allFinite()) {
      // (NeedsReplan looks at a changed map once: a deferred replan is remembered.)
      if (e.follower->NeedsReplan(pose, PlannerFor(e.model), world_.grid(), s_.replan_offset) !=
          planner::RouteFollower::Replan::kNo) {
        e.replan_due = true;
      }
      if (e.replan_due && replans_left > 0) {
        --replans_left;
        ++e.replans;
        Plan(e, pose);
      }
    } else if (e.activity == Activity::kDocking && e.dock_started && obs.state.allFinite() &&
               replans_left > 0 && DockStrayed(e, pose)) {
      --replans_left;
      // Pushed or carried off the straight move (or its pose was reset): a route from here.
      ++e.replans;
      e.dock->Reset();
      e.dock_started = false;
      e.dock_stage = Entry::DockStage::kNone;
      e.leave_via.reset();
      if (e.dock_goal && e.goal && FromSegment(*e.goal, *e.dock_goal, pose) < kOnDockLine) {
        e.dock_stage = Entry::DockStage::kIn;  // between the approach and the place: straight in
        e.dock_may_turn = false;
        e.follower.reset();
      } else {
        Plan(e, pose);  // to the approach when it was to enter a place: it docks from there
      }
    } else if (e.activity == Activity::kNoRoute && t >= e.retry_at && obs.state.allFinite() &&
               replans_left > 0) {
      --replans_left;
      ++e.replans;
      Plan(e, e.leave_via.value_or(pose));
    }
    Solve solve;
    solve.entry = &e;
    solve.observation = described;
    solves_.push_back(std::move(solve));
    const double reach = e.model.circumradius() + s_.mpc.wheel_speed_max * horizon_time;
    snapshots_.push_back(
        {&e, described.state, AsObstacle(e, described.state, described.previous_input), reach});
  }
  PrepareReferences();
  ApplyRightOfWay();
}

bool Coordinator::Impl::Oncoming(const Solve& solve) const {
  const Entry& e = *solve.entry;
  const Pose2 pose = PoseOf(solve.observation.state);
  const Vec2 heading(std::cos(pose.heading), std::sin(pose.heading));
  for (const Snapshot& other : snapshots_) {
    if (other.entry == &e) continue;
    const Vec2 rel(other.obstacle.pose.x - pose.x, other.obstacle.pose.y - pose.y);
    if (rel.norm() <= s_.keep_right_range && rel.dot(heading) > 0.0 &&
        std::cos(other.obstacle.pose.heading - pose.heading) < -0.5 &&
        std::abs(heading.x() * rel.y() - heading.y() * rel.x()) < kOncomingLateral) {
      return true;
    }
  }
  return false;
}

void Coordinator::Impl::PrepareReferences() {
  for (Solve& solve : solves_) {
    Entry& e = *solve.entry;
    const State& x = solve.observation.state;
    if (e.activity != Activity::kDriving || !x.allFinite()) continue;
    const Pose2 pose = PoseOf(x);
    // Arrived: at the goal within the tolerances and at rest; or settled near it, at the end
    // of the route and at rest for settle_time, within settle_radius (walls' fields balance a
    // robot on a corridor's centre line: a goal off it may stay out of reach by a few decimetres).
    const bool at_rest = Speed(x) < s_.arrival_speed;
    const bool route_done = e.follower->progress() + 1 >= e.follower->trajectory().points.size();
    const ReferencePoint& end = e.follower->trajectory().points.back();
    const bool near_goal =
        route_done && std::hypot(end.x - pose.x, end.y - pose.y) <= s_.settle_radius &&
        std::abs(controller::WrapAngle(end.heading - pose.heading)) <= s_.settle_heading;
    if (!(near_goal && at_rest)) e.settled_since = t_;
    if ((at_rest &&
         e.follower->Finished(pose, s_.goal_position_tolerance, s_.goal_heading_tolerance)) ||
        (near_goal && at_rest && t_ - e.settled_since >= s_.settle_time)) {
      if (e.dock_goal) {  // at the approach pose: the straight move into the place
        e.activity = Activity::kDocking;
        e.dock_stage = Entry::DockStage::kIn;
        e.dock_started = false;
        e.dock_may_turn = true;
        e.follower.reset();
        e.route_length = 0.0;
        continue;
      }
      e.activity = Activity::kArrived;
      e.arrival_offset = std::hypot(end.x - pose.x, end.y - pose.y);
      e.follower.reset();
      e.route_length = 0.0;
      continue;
    }
    solve.driving = true;
    const controller::MpcSettings& ms = e.mpc->settings();
    solve.window = e.follower->Window(pose, ms.horizon_steps + ms.lookahead_steps);
    // The route ahead by distance, from the robot's own pose.
    const auto& pts = e.follower->trajectory().points;
    solve.path.assign(1, ReferencePoint{pose.x, pose.y, pose.heading, 0.0, 0.0});
    solve.path_station.assign(1, 0.0);
    double station = 0.0, since = 0.0;
    for (std::size_t k = e.follower->progress() + 1; k < pts.size(); ++k) {
      const ReferencePoint& prev =
          k == e.follower->progress() + 1 ? solve.path.front() : pts[k - 1];
      const double step = std::hypot(pts[k].x - prev.x, pts[k].y - prev.y);
      station += step;
      since += step;
      if (since >= kPathSpacing || k + 1 == pts.size()) {
        solve.path.push_back(pts[k]);
        solve.path_station.push_back(station);
        since = 0.0;
      }
      if (station >= s_.right_of_way_lookahead) break;
    }
    solve.keeping_right = s_.keep_right_offset > 0.0 && Oncoming(solve);
    if (solve.keeping_right) {
      KeepRight(e, &solve.window);
      KeepRight(e, &solve.path);
    }
  }
}

void Coordinator::Impl::ApplyRightOfWay() {
  const double margin = s_.right_of_way_margin;
  // Each path's footprints, plain and grown by the margin, and the box around them all.
  for (Solve& solve : solves_) {
    if (!solve.driving) continue;
    const controller::VehicleGeometry& g = solve.entry->model.geometry;
    solve.path_outline.clear();
    solve.path_grown.clear();
    solve.path_box = {kInf, kInf, -kInf, -kInf};
    for (const ReferencePoint& p : solve.path) {
      const Pose2 pose{p.x, p.y, p.heading};
      solve.path_outline.push_back(controller::ConvexPolygon::Rectangle(pose, g.length, g.width));
      solve.path_grown.push_back(controller::ConvexPolygon::Rectangle(pose, g.length + 2.0 * margin,
                                                                      g.width + 2.0 * margin));
      solve.path_box = {std::min(solve.path_box[0], p.x), std::min(solve.path_box[1], p.y),
                        std::max(solve.path_box[2], p.x), std::max(solve.path_box[3], p.y)};
    }
  }
  // The first index of `a`'s path whose footprint comes within the margin of any footprint on
  // `b`'s path; -1 when none.
  auto first_conflict = [&](const Solve& a, const Solve& b) {
    const double ra = a.entry->model.circumradius(), rb = b.entry->model.circumradius();
    const double reach = ra + rb + 2.0 * margin, reach2 = reach * reach;
    for (std::size_t i = 0; i < a.path.size(); ++i) {
      const ReferencePoint& p = a.path[i];
      for (std::size_t j = 0; j < b.path.size(); ++j) {
        const double dx = b.path[j].x - p.x, dy = b.path[j].y - p.y;
        if (dx * dx + dy * dy > reach2) continue;
        if (controller::Distance(a.path_grown[i], b.path_outline[j]).overlap) {
          return static_cast<int>(i);
        }
      }
    }
    return -1;
  };
  // Who goes first: the robot already in the other's way, else the one nearer the conflict,
  // else beds before carts, else by id.
  auto goes_first = [](const Solve& a, int ia, const Solve& b, int ib) {
    if (ia == 0 || ib == 0) return ia == 0;
    const double da = a.path_station[static_cast<std::size_t>(ia)];
    const double db = b.path_station[static_cast<std::size_t>(ib)];
    if (std::abs(da - db) > 0.5) return da < db;
    if (a.entry->model.kind != b.entry->model.kind) return a.entry->model.kind == RobotKind::kBed;
    return a.entry->id < b.entry->id;
  };
  for (std::size_t i = 0; i < solves_.size(); ++i) {
    Solve& a = solves_[i];
    if (!a.driving) continue;
    for (std::size_t j = i + 1; j < solves_.size(); ++j) {
      Solve& b = solves_[j];
      if (!b.driving) continue;
      // Paths whose boxes (grown by both robots' reach) do not meet cannot conflict.
      const double reach =
          a.entry->model.circumradius() + b.entry->model.circumradius() + 2.0 * margin;
      if (a.path_box[0] > b.path_box[2] + reach || b.path_box[0] > a.path_box[2] + reach ||
          a.path_box[1] > b.path_box[3] + reach || b.path_box[1] > a.path_box[3] + reach) {
        continue;
      }
      const int ia = first_conflict(a, b);
      if (ia < 0) continue;
      const int ib = first_conflict(b, a);
      if (ib < 0 || (ia == 0 && ib == 0)) continue;  // both in each other's way: the MPCs sort it
      // Following (the same way) and passing (opposite ways, both keeping right) are the MPCs'
      // to handle: each sees the other along its plan. The rule is for crossing and merging.
      const double cos_heading = std::cos(a.path[static_cast<std::size_t>(ia)].heading -
                                          b.path[static_cast<std::size_t>(ib)].heading);
      if (cos_heading > 0.7) continue;
      if (cos_heading < -0.7 && (a.keeping_right || b.keeping_right)) continue;
      Solve& yielder = goes_first(a, ia, b, ib) ? b : a;
      const int at = &yielder == &a ? ia : ib;
      const double stop = yielder.path_station[static_cast<std::size_t>(at)] - s_.yield_stop_margin;
      if (stop < yielder.stop_distance) {
        yielder.stop_distance = stop;
        yielder.yielding_to = (&yielder == &a ? b : a).entry->id;
      }
    }
  }
  for (Solve& solve : solves_) {
    if (!std::isfinite(solve.stop_distance)) continue;
    // Hold the reference at the stop point: it runs on as before up to there, then rests.
    const State& x = solve.observation.state;
    ReferencePoint hold{x[controller::kX], x[controller::kY], x[controller::kTheta], 0.0, 0.0};
    double station = 0.0;
    bool stopped = solve.stop_distance <= 0.0;
    for (ReferencePoint& r : solve.window) {
      if (!stopped) {
        station += std::hypot(r.x - hold.x, r.y - hold.y);
        if (station > solve.stop_distance) {
          stopped = true;
        } else {
          hold = r;
        }
      }
      if (stopped) r = ReferencePoint{hold.x, hold.y, hold.heading, 0.0, 0.0};
    }
  }
}

void Coordinator::Impl::HoldStill(Solve& solve) const {
  const Entry& e = *solve.entry;
  const controller::MpcSettings& ms = e.mpc->settings();
  State x = solve.observation.state;
  Input u = solve.observation.previous_input;
  RobotCommand& cmd = solve.command;
  cmd.predicted.clear();
  for (int i = 0; i < ms.horizon_steps; ++i) {
    u = controller::MpcController::SafeFallback(x, u, ms);
    if (i == 0) cmd.input = u;
    x = controller::IntegrateRk4(e.model.geometry, x, u, ms.sample_time, 10);
    cmd.predicted.push_back(x);
  }
  cmd.status = MpcStatus::kOptimal;
}

bool Coordinator::Impl::TurnSweepFree(const Entry& e, const State& x) const {
  if (e.turn->phase() == controller::TurnPhase::kAlign) return true;  // steering at rest only
  const double from = x[controller::kTheta];
  const double to = e.turn->target_heading();
  const int steps = std::max(1, static_cast<int>(std::ceil(std::abs(to - from) / 0.087)));
  for (int k = 0; k <= steps; ++k) {
    const Pose2 p{x[controller::kX], x[controller::kY], from + (to - from) * k / steps};
    if (world_.grid().FootprintClearance(p, e.model.geometry.length, e.model.geometry.width) <
        kTurnWallClearance) {
      return false;
    }
  }
  return true;
}

bool Coordinator::Impl::MeetsOthers(const Entry& e, const controller::ConvexPolygon& area,
                                    double horizon) const {
  // Where each is now and where it will be every half second up to `horizon` (another robot
  // along its own plan, a person with CVTR): a robot coming into the area holds this one too.
  for (const Snapshot& other : snapshots_) {
    if (other.entry == &e) continue;
    for (double t = 0.0; t <= horizon + 1e-9; t += 0.5) {
      const Pose2 p = controller::PredictPose(other.obstacle, t);
      if (controller::Distance(area, other.obstacle.shape.Transformed(p)).overlap) return true;
    }
  }
  for (const Obstacle& o : people_) {
    for (double t = 0.0; t <= horizon + 1e-9; t += 0.5) {
      if (controller::Distance(area, o.shape.Transformed(controller::PredictPose(o, t))).overlap) {
        return true;
      }
    }
  }
  return false;
}

void Coordinator::Impl::MarkTight(Entry& e) const {
  e.tight.clear();
  e.tracking = false;
  if (!e.tracker || !e.follower) return;
  const auto& pts = e.follower->trajectory().points;
  e.tight.assign(pts.size(), 0);
  const controller::VehicleGeometry& g = e.model.geometry;
  // Every other point (they are one period apart, centimetres at door speed), and its neighbours.
  // A point where the route moves sideways (a cart may crab) is tight too: the MPC, linearised
  // about driving ahead, tracks that poorly (a cart crabbing out of a door cut its corner).
  for (std::size_t i = 0; i < pts.size(); i += 2) {
    const Pose2 p{pts[i].x, pts[i].y, pts[i].heading};
    bool sideways = false;
    if (i + 2 < pts.size()) {
      const double dx = pts[i + 2].x - p.x, dy = pts[i + 2].y - p.y;
      sideways = std::hypot(dx, dy) > 1e-3 &&
                 std::abs(std::sin(std::atan2(dy, dx) - p.heading)) > std::sin(kSidewaysAngle);
    }
    if (sideways || world_.grid().FootprintClearance(p, g.length, g.width) < s_.tight_clearance) {
      e.tight[i] = 1;
      if (i + 1 < pts.size()) e.tight[i + 1] = 1;
      if (i > 0) e.tight[i - 1] = 1;
    }
  }
}

bool Coordinator::Impl::TightNear(const Entry& e) const {
  if (!e.tracker || !e.follower || e.tight.empty()) return false;
  const auto& pts = e.follower->trajectory().points;
  const std::size_t p = std::min(e.follower->progress(), pts.size() - 1);
  double along = 0.0;
  for (std::size_t k = p; k < pts.size() && along <= s_.tight_lookahead; ++k) {
    if (e.tight[k]) return true;
    if (k + 1 < pts.size()) along += std::hypot(pts[k + 1].x - pts[k].x, pts[k + 1].y - pts[k].y);
  }
  if (!e.tracking) return false;
  along = 0.0;
  for (std::size_t k = p; k-- > 0 && along <= 0.3;) {
    if (e.tight[k]) return true;
    along += std::hypot(pts[k + 1].x - pts[k].x, pts[k + 1].y - pts[k].y);
  }
  return false;
}

bool Coordinator::Impl::TrackBlocked(const Solve& solve,
                                     std::span<const ReferencePoint> ahead) const {
  const Entry& e = *solve.entry;
  const State& x = solve.observation.state;
  const double c = s_.dock_clearance;
  const controller::VehicleGeometry& g = e.model.geometry;
  double along = 0.0, next = 0.2;
  Vec2 last(x[controller::kX], x[controller::kY]);
  for (const ReferencePoint& r : ahead) {
    along += std::hypot(r.x - last.x(), r.y - last.y());
    last = Vec2(r.x, r.y);
    if (along < next) continue;
    if (along > s_.dock_lookahead) break;
    next = along + 0.2;
    const controller::ConvexPolygon swept = controller::ConvexPolygon::Rectangle(
        Pose2{r.x, r.y, r.heading}, g.length + 2.0 * c, g.width + 2.0 * c);
    if (MeetsOthers(e, swept)) return true;
  }
  return false;
}

bool Coordinator::Impl::DockBlocked(const Solve& solve) const {
  const Entry& e = *solve.entry;
  const State& x = solve.observation.state;
  if (e.dock->phase() == controller::DockPhase::kTurn) return false;  // once started, it ends
  const Pose2 target = e.dock->target();
  const Vec2 here(x[controller::kX], x[controller::kY]);
  const Vec2 to = Vec2(target.x, target.y) - here;
  const double distance = to.norm();
  if (distance < 1e-6) return false;
  const Vec2 dir = to / distance;
  const double reach = std::min(distance, s_.dock_lookahead);
  const double c = s_.dock_clearance;
  const controller::VehicleGeometry& g = e.model.geometry;
  // Out of a tight place, not yet under way: where the move ends (on the corridor) must stay clear
  // for the time the move takes, or it does not start. A bed began to dock out of parking_01 with
  // a cart 3 m off at 0.9 m/s; the cart stopped beside the bed's end pose and each held the other.
  if (e.dock_stage == Entry::DockStage::kOut &&
      std::hypot(e.dock_start.x - here.x(), e.dock_start.y - here.y()) < 0.05) {
    const controller::ConvexPolygon end = controller::ConvexPolygon::Rectangle(
        Pose2{target.x, target.y, x[controller::kTheta]}, g.length + 2.0 * c, g.width + 2.0 * c);
    const double move_time = distance / std::max(s_.dock.speed, 0.05) + 2.0;
    if (MeetsOthers(e, end, move_time)) return true;
  }
  // The footprint ahead along the move (not where it stands: a robot passing close by is the
  // passing robot's MPC's to keep clear of), grown by the clearance.
  for (double d = std::min(0.2, reach);; d = std::min(d + 0.2, reach)) {
    const Pose2 p{here.x() + d * dir.x(), here.y() + d * dir.y(), x[controller::kTheta]};
    const controller::ConvexPolygon swept =
        controller::ConvexPolygon::Rectangle(p, g.length + 2.0 * c, g.width + 2.0 * c);
    if (MeetsOthers(e, swept)) return true;
    if (d >= reach) break;
  }
  return false;
}

void Coordinator::Impl::SolveDocking(Solve& solve) {
  using Stage = Entry::DockStage;
  Entry& e = *solve.entry;
  RobotCommand& cmd = solve.command;
  const State& x = solve.observation.state;
  if (!x.allFinite() || e.dock_stage == Stage::kNone) {
    HoldStill(solve);
    return;
  }
  if (!e.dock_started) {
    if (e.dock_stage == Stage::kOut) {
      e.dock->Start(x, *e.leave_via, controller::DockOrder::kSidewaysFirst, false);
    } else {
      e.dock->Start(x, *e.dock_goal, controller::DockOrder::kAheadFirst, e.dock_may_turn);
    }
    e.dock_started = true;
    e.dock_start = PoseOf(x);
  }
  const bool hold = DockBlocked(solve);
  const controller::DockStep step = e.dock->Step(x, solve.observation.previous_input, hold);
  if (step.ended) {
    e.dock_started = false;
    if (e.dock_stage == Stage::kOut) {  // out at the approach pose: the route from here
      e.leave_via.reset();
      e.mpc->Reset();
      if (e.follower) {
        e.activity = Activity::kDriving;
      } else {
        e.activity = Activity::kNoRoute;
        e.retry_at = t_;
      }
    } else {  // in: arrived (arrival_offset says how well when it gave up)
      e.activity = Activity::kArrived;
      e.arrival_offset =
          std::hypot(e.dock_goal->x - x[controller::kX], e.dock_goal->y - x[controller::kY]);
      e.goal = e.dock_goal;
      e.dock_goal.reset();
    }
    e.dock_stage = Stage::kNone;
    cmd.activity = e.activity;
    HoldStill(solve);
    return;
  }
  cmd.activity = Activity::kDocking;
  cmd.input = step.command;
  cmd.status = MpcStatus::kOptimal;
  cmd.predicted = e.dock->Predict(x, step.command, e.mpc->settings().horizon_steps, hold);
  e.last_status = cmd.status;
}

bool Coordinator::Impl::SweepIsClear(const Solve& solve) const {
  const State& x = solve.observation.state;
  const Vec2 centre(x[controller::kX], x[controller::kY]);
  const double r = solve.entry->model.circumradius() + kSweepMargin;
  // The disc the turn sweeps against each obstacle's outline, now and along its prediction over
  // the next two seconds. (Its circumscribed circle was too coarse: a bed standing in a parking
  // alcove, 2.1 m from a bed about to turn into its room, held that bed for good.)
  constexpr double kTimes[] = {0.0, 1.0, 2.0};
  for (const Obstacle& o : solve.obstacles) {
    if (o.id < 0) continue;  // observed regions: the route keeps the planner's margin from them
    for (const double t : kTimes) {
      if (t > 0.0 && o.velocity.norm() < 1e-3 && o.path.empty()) break;  // standing
      const controller::ConvexPolygon shape = controller::PredictShape(o, t);
      if (shape.Contains(centre)) return false;
      double d = std::numeric_limits<double>::infinity();
      for (int i = 0; i < shape.size(); ++i) {
        const controller::Segment edge{shape.vertex(i), shape.vertex((i + 1) % shape.size())};
        d = std::min(d, controller::PointSegmentDistance(centre, edge));
      }
      if (d < r) return false;
    }
  }
  return true;
}

void Coordinator::Impl::KeepRight(const Entry& e, std::vector<ReferencePoint>* window) const {
  const double margin = s_.planner.margin;
  const double length = e.model.geometry.length, width = e.model.geometry.width;
  const map::DistanceGrid& grid = world_.grid();
  const std::size_t n = window->size();
  std::vector<double> shift(n, 0.0);
  constexpr int kTries = 4;
  for (std::size_t k = 0; k < n; ++k) {
    const ReferencePoint& r = (*window)[k];
    const Vec2 right(std::sin(r.heading), -std::cos(r.heading));
    for (int i = 0; i < kTries; ++i) {
      const double s = s_.keep_right_offset * (kTries - i) / kTries;
      const Pose2 p{r.x + s * right.x(), r.y + s * right.y(), r.heading};
      if (grid.FootprintClearance(p, length, width) >= margin) {
        shift[k] = s;
        break;
      }
    }
  }
  // No shift where a neighbour within a few points cannot take it, and a bounded slope, so that
  // the shifted reference is smooth enough for the MPC's rate limits.
  constexpr int kHalfWindow = 5;
  std::vector<double> smooth(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    double m = shift[k];
    for (int d = -kHalfWindow; d <= kHalfWindow; ++d) {
      const long j = static_cast<long>(k) + d;
      if (j >= 0 && j < static_cast<long>(n)) m = std::min(m, shift[static_cast<std::size_t>(j)]);
    }
    smooth[k] = m;
  }
  constexpr double kSlope = 0.03;  // m per reference point
  for (std::size_t k = 1; k < n; ++k) smooth[k] = std::min(smooth[k], smooth[k - 1] + kSlope);
  for (std::size_t k = n - 1; k-- > 0;) smooth[k] = std::min(smooth[k], smooth[k + 1] + kSlope);
  for (std::size_t k = 0; k < n; ++k) {
    ReferencePoint& r = (*window)[k];
    r.x += smooth[k] * std::sin(r.heading);
    r.y -= smooth[k] * std::cos(r.heading);
  }
}

void Coordinator::Impl::SolveOne(std::size_t k) {
  SolveCommand(k);
  if (s_.wall_guard) GuardWalls(solves_.at(k));
}

void Coordinator::Impl::GuardWalls(Solve& solve) {
  Entry& e = *solve.entry;
  const State& x0 = solve.observation.state;
  if (!x0.allFinite() || !solve.command.input.allFinite()) return;
  const controller::VehicleGeometry& g = e.model.geometry;
  const map::DistanceGrid& grid = world_.grid();
  // The clearance to keep from the walls and fixtures (exact geometry): the guard's, or, when it
  // is closer already, what it has now less kGuardSlack, but never less than kGuardFloor (nor
  // less than now, below that). Without the slack a bed 0.2 mm outside the guard's 3 cm at a door
  // jamb was held for good although its route turned away from the jamb (the first millimetres
  // of any move took it closer); without the floor a bed crept closer each cycle into a jamb.
  constexpr double kGuardSlack = 0.003;  // m
  constexpr double kGuardFloor = 0.01;   // m
  const double now_clear = solid_.At(PoseOf(x0), g.length, g.width);
  const double limit =
      now_clear <= kGuardFloor
          ? now_clear - 1e-9
          : std::max(std::min(kGuardFloor, s_.wall_guard_clearance),
                     std::min(s_.wall_guard_clearance, now_clear) -
                         (now_clear < s_.wall_guard_clearance + kGuardSlack ? kGuardSlack : 0.0));
  if (limit <= 0.0) return;  // touching already: the route's start recovery gets it out
  // Observed obstacles (the grid's observed layer, within a few metres): the grid's clearance,
  // likewise never less than now.
  int cx0, cy0, cx1, cy1;
  const double r0 = e.model.circumradius() + 3.0;
  grid.CellOf({x0[controller::kX] - r0, x0[controller::kY] - r0}, &cx0, &cy0);
  grid.CellOf({x0[controller::kX] + r0, x0[controller::kY] + r0}, &cx1, &cy1);
  const bool observed_near = grid.AnyObservedIn(cx0, cy0, cx1, cy1);
  const double observed_limit =
      observed_near ? std::min(s_.wall_guard_clearance,
                               grid.FootprintClearance(PoseOf(x0), g.length, g.width) - 1e-9)
                    : 0.0;
  const auto hits_map = [&](const Pose2& p) {
    if (solid_.At(p, g.length, g.width) < limit) return true;
    return observed_limit > 0.0 && !grid.FootprintFree(p, g.length, g.width, observed_limit);
  };
  // The command for guard_hold (one period, or as long as a robot whose next commands are lost
  // applies it), then braking (SafeFallback) to a standstill.
  for (const Pose2& p : BrakingEnvelope(e, x0, solve.command.input, GuardHoldPeriods())) {
    if (hits_map(p)) {
      BrakeForTheGuard(solve);
      return;
    }
  }
}

void Coordinator::Impl::BrakeForTheGuard(Solve& solve) {
  HoldStill(solve);  // brakes now, steering held
  solve.command.guarded = true;
  ++solve.entry->guard_stops;
}

std::vector<Pose2> Coordinator::Impl::BrakingEnvelope(const Entry& e, State x, Input u,
                                                      int hold) const {
  const controller::MpcSettings& ms = e.mpc->settings();
  std::vector<Pose2> poses;
  if (!x.allFinite() || !u.allFinite()) return poses;
  for (int i = 0; i < 200 + hold; ++i) {
    if (i >= hold) u = controller::MpcController::SafeFallback(x, u, ms);
    x = controller::IntegrateRk4(e.model.geometry, x, u, ms.sample_time, 10);
    poses.push_back(PoseOf(x));
    if (i >= hold - 1 && Speed(x) < 1e-3) break;
  }
  return poses;
}

void Coordinator::Impl::GuardRobots() {
  // Each robot's braking envelope: where it is, period by period, if it applies its command for
  // guard_hold and then brakes to a standstill. Before a robot's turn it is that of the command
  // it applies now (its previous one, for what is left of guard_hold: braking at once when that
  // is one period); after its turn, that of the command it was given. A command whose envelope
  // comes within robot_guard_clearance of another robot's, at the same time, is replaced by
  // braking at once, which is what the others' envelopes were checked against: on an exact plant
  // every robot can therefore always still stop clear of every other, whatever each is told next
  // (by induction over the cycles). Checking against the others' plans alone did not give that:
  // a plan is a wish, and a robot that changed its mind (slowed for a third) was driven into by
  // one that had counted on it moving on (generated ring floor 5, seed 2: a cart at 1.4 m/s
  // round a corner into a cart at 0.25 m/s).
  const int hold = GuardHoldPeriods();
  std::vector<std::vector<Pose2>> envelope(solves_.size());
  for (std::size_t k = 0; k < solves_.size(); ++k) {
    const Solve& solve = solves_[k];
    envelope[k] = BrakingEnvelope(*solve.entry, solve.observation.state,
                                  solve.observation.previous_input, hold - 1);
  }
  const auto at = [](const std::vector<Pose2>& poses, std::size_t i, const Pose2& rest) {
    return poses.empty() ? rest : poses[std::min(i, poses.size() - 1)];
  };
  for (std::size_t k = 0; k < solves_.size(); ++k) {
    Solve& solve = solves_[k];
    const Entry& e = *solve.entry;
    const State& x0 = solve.observation.state;
    const Input& previous = solve.observation.previous_input;
    if (!x0.allFinite() || !previous.allFinite() || !solve.command.input.allFinite()) continue;
    const controller::MpcSettings& ms = e.mpc->settings();
    const controller::VehicleGeometry& g = e.model.geometry;
    const Input brake = controller::MpcController::SafeFallback(x0, previous, ms);
    if ((solve.command.input - brake).norm() < 1e-12) continue;  // braking already
    // The others it does not overlap already, with the clearance to keep from each:
    // robot_guard_clearance, or what it has now when it is closer already.
    const Pose2 here = PoseOf(x0);
    const controller::ConvexPolygon now_shape =
        controller::ConvexPolygon::Rectangle(here, g.length, g.width);
    struct Other {
      std::size_t index;
      double keep;
    };
    std::vector<Other> others;
    for (std::size_t j = 0; j < snapshots_.size(); ++j) {
      const Snapshot& other = snapshots_[j];
      if (j == k || !other.state.allFinite()) continue;
      const double d = std::hypot(other.obstacle.pose.x - here.x, other.obstacle.pose.y - here.y);
      if (d > other.reach + e.model.circumradius() + 2.0) continue;
      const controller::DistanceResult now =
          controller::Distance(now_shape, other.obstacle.shape.Transformed(other.obstacle.pose));
      if (now.overlap) continue;
      others.push_back({j, std::min(s_.robot_guard_clearance, now.distance - 1e-9)});
    }
    std::vector<Pose2> mine = BrakingEnvelope(e, x0, solve.command.input, hold);
    const auto meets = [&](const Other& o) {
      const Snapshot& other = snapshots_[o.index];
      const std::size_t steps = std::max(mine.size(), envelope[o.index].size());
      for (std::size_t i = 0; i < steps; ++i) {
        const controller::DistanceResult d = controller::Distance(
            controller::ConvexPolygon::Rectangle(at(mine, i, here), g.length, g.width),
            other.obstacle.shape.Transformed(at(envelope[o.index], i, other.obstacle.pose)));
        if (d.overlap || d.distance < o.keep) return true;
      }
      return false;
    };
    const bool stop = std::any_of(others.begin(), others.end(), meets);
    if (stop) {
      BrakeForTheGuard(solve);
      mine = BrakingEnvelope(e, x0, previous, 0);
    }
    envelope[k] = std::move(mine);
  }
}

// Docking (Activity::kDocking): the dock's straight moves make the command.
class Coordinator::Impl::DockPart : public CommandPart {
 public:
  using CommandPart::CommandPart;
  CommandSource source() const override { return CommandSource::kDock; }
  bool Command(Solve& solve) override {
    const Entry& e = *solve.entry;
    if (e.activity != Activity::kDocking || !e.dock) return false;
    c_.SolveDocking(solve);
    return true;
  }
};

// Not driving (idle, arrived, no route, or held by the traffic rules): brakes, steering held; a
// turn in place it was making is given up.
class Coordinator::Impl::HoldPart : public CommandPart {
 public:
  using CommandPart::CommandPart;
  CommandSource source() const override { return CommandSource::kHold; }
  bool Command(Solve& solve) override {
    if (solve.driving) return false;
    Entry& e = *solve.entry;
    if (e.turn) e.turn->Reset();
    c_.HoldStill(solve);
    return true;
  }
};

// A turn in place the MPC cannot see how to make (docs/controller.md): detected on the whole
// route ahead (the window holds only part of a long turn). Not started while the robot yields (its
// reference is held) or while another robot or a person is within the circle it would sweep: it
// holds still meanwhile. Once started it runs to its end, the others seeing it along its plan.
class Coordinator::Impl::TurnPart : public CommandPart {
 public:
  using CommandPart::CommandPart;
  CommandSource source() const override { return CommandSource::kTurnInPlace; }
  bool Command(Solve& solve) override {
    Entry& e = *solve.entry;
    if (!e.turn) return false;
    c_.Perceive(solve);
    RobotCommand& cmd = solve.command;
    const State& x = solve.observation.state;
    std::span<const ReferencePoint> ahead;
    const std::span<const ReferencePoint> route_ahead =
        std::span(e.follower->trajectory().points).subspan(e.follower->progress());
    if (e.turn->active() || (!std::isfinite(solve.stop_distance) && c_.SweepIsClear(solve))) {
      ahead = route_ahead;
    } else if (e.turn->Detect(x, route_ahead)) {
      // The route begins with a turn in place it may not make now (it yields, or someone is
      // within its sweep): it waits. The MPC cannot make the turn and would move it sideways (a
      // bed crabbed 2 m across its room into the wall, seed 2 of the ward simulation).
      c_.HoldStill(solve);
      cmd.activity = Activity::kDriving;
      return true;
    }
    const bool was_turning = e.turn->active();
    controller::TurnStep turn = e.turn->Step(x, solve.observation.previous_input, ahead);
    if (turn.active && !was_turning && !c_.TurnSweepFree(e, x)) {
      // The robot is not where the planner validated the turn (it stopped short of or past the
      // route's turning point): turning here would sweep its corners into a wall. The MPC drives.
      e.turn->Reset();
      turn = controller::TurnStep{};
    }
    if (turn.active) {
      const controller::MpcSettings& ms = e.mpc->settings();
      cmd.activity = Activity::kTurning;
      cmd.input = turn.command;
      cmd.status = MpcStatus::kOptimal;
      cmd.predicted = e.turn->Predict(x, turn.command, ms.horizon_steps);
      e.last_status = cmd.status;
      return true;
    }
    if (turn.ended) e.mpc->Reset();  // it starts from the input the robot was actually given
    return false;
  }
};

// A tight stretch: the route exactly (docs/fleet.md), held while anything is in the way or the
// robot yields close to where it must stop.
class Coordinator::Impl::TrackerPart : public CommandPart {
 public:
  using CommandPart::CommandPart;
  CommandSource source() const override { return CommandSource::kTracker; }
  bool Command(Solve& solve) override {
    Entry& e = *solve.entry;
    if (!c_.TightNear(e)) return false;
    c_.Perceive(solve);
    RobotCommand& cmd = solve.command;
    const State& x = solve.observation.state;
    const controller::MpcSettings& ms = e.mpc->settings();
    const std::span<const ReferencePoint> ahead =
        std::span(e.follower->trajectory().points).subspan(e.follower->progress());
    const bool hold = solve.stop_distance < 0.5 || c_.TrackBlocked(solve, ahead);
    e.tracking = true;
    cmd.input = e.tracker->Command(x, solve.observation.previous_input, ahead, hold);
    cmd.status = MpcStatus::kOptimal;
    cmd.predicted = e.tracker->Predict(x, cmd.input, ahead, ms.horizon_steps, hold);
    e.last_status = cmd.status;
    return true;
  }
};

// Everywhere else: the APF-augmented MPC over the reference window, with the robots, people and
// observed regions near as obstacles and the walls near as constraints. Taking over from the
// tracker, it starts from the input the robot was actually given.
class Coordinator::Impl::MpcPart : public CommandPart {
 public:
  using CommandPart::CommandPart;
  CommandSource source() const override { return CommandSource::kMpc; }
  bool Command(Solve& solve) override {
    Entry& e = *solve.entry;
    c_.Perceive(solve);
    RobotCommand& cmd = solve.command;
    if (e.tracking) {
      e.tracking = false;
      e.mpc->Reset();
    }
    const controller::MpcResult& r =
        e.mpc->Step({solve.observation.state, solve.observation.previous_input, solve.window,
                     solve.obstacles, solve.walls});
    cmd.input = r.command;
    cmd.status = r.status;
    cmd.predicted = r.predicted_states;
    e.last_status = r.status;
    if (controller::IsFallback(r.status)) ++e.fallbacks;
    return true;
  }
};

void Coordinator::Impl::MakeParts() {
  parts_.push_back(std::make_unique<DockPart>(*this));
  parts_.push_back(std::make_unique<HoldPart>(*this));
  parts_.push_back(std::make_unique<TurnPart>(*this));
  parts_.push_back(std::make_unique<TrackerPart>(*this));
  parts_.push_back(std::make_unique<MpcPart>(*this));
}

void Coordinator::Impl::Perceive(Solve& solve) {
  if (solve.perceived) return;
  solve.perceived = true;
  const Entry& e = *solve.entry;
  RobotCommand& cmd = solve.command;
  const State& x = solve.observation.state;
  const Pose2 pose = PoseOf(x);
  const controller::MpcSettings& ms = e.mpc->settings();
  const double horizon_time = ms.horizon_steps * ms.sample_time;
  const double my_reach = e.model.circumradius() + Speed(x) * horizon_time;
  const Vec2 here(pose.x, pose.y);

  // The other robots that can reach this one within the horizon, along their own plans.
  solve.obstacles.clear();
  // Coarsely, by what each can travel within the horizon; then along both plans (this robot's
  // own last plan and the other's), sampled every kInteractionStep over the horizon and the
  // candidates' lookahead: a robot whose plan keeps interaction_margin away from this one's at
  // every instant is no concern of this cycle's MPC.
  const Snapshot& mine = *solve.snapshot;
  const double lookahead_time = (ms.horizon_steps + ms.lookahead_steps) * ms.sample_time;
  for (const Snapshot& other : snapshots_) {
    if (other.entry == &e) continue;
    const Vec2 rel(other.obstacle.pose.x - here.x(), other.obstacle.pose.y - here.y());
    if (rel.norm() > my_reach + other.reach + s_.interaction_margin) continue;
    const double near =
        e.model.circumradius() + other.entry->model.circumradius() + s_.interaction_margin;
    bool interacts = false;
    for (double t = 0.0; t <= lookahead_time + 1e-9 && !interacts; t += kInteractionStep) {
      const Pose2 p = controller::PredictPose(mine.obstacle, t);
      const Pose2 q = controller::PredictPose(other.obstacle, t);
      interacts = (p.x - q.x) * (p.x - q.x) + (p.y - q.y) * (p.y - q.y) <= near * near;
    }
    if (interacts) {
      // The separation constraints keep robot_clearance from it.
      Obstacle o = other.obstacle;
      o.extra_margin = s_.robot_clearance - ms.obstacle_margin;
      solve.obstacles.push_back(std::move(o));
      ++cmd.neighbours;
    }
  }
  // People and objects (CVTR), by what they can travel within the horizon.
  for (const Obstacle& p : people_) {
    const Vec2 rel(p.pose.x - here.x(), p.pose.y - here.y());
    double extent = 0.0;
    for (int i = 0; i < p.shape.size(); ++i) extent = std::max(extent, p.shape.vertex(i).norm());
    if (rel.norm() <=
        my_reach + extent + p.velocity.norm() * horizon_time + s_.interaction_margin) {
      solve.obstacles.push_back(p);
    }
  }
  map::WorldMap::Nearby near = world_.NearbyGeometry(here, s_.geometry_radius);
  for (const controller::ConvexPolygon& poly : near.obstacles) {
    Obstacle o;
    o.id = -static_cast<int>(solve.obstacles.size()) - 1;  // observed regions: still
    o.shape = poly;
    solve.obstacles.push_back(std::move(o));
  }
  solve.walls = std::move(near.walls);
  cmd.obstacles = static_cast<int>(solve.obstacles.size());
  cmd.keeping_right = solve.keeping_right;
  cmd.yielding_to = solve.yielding_to;
}

void Coordinator::Impl::SolveCommand(std::size_t k) {
  Solve& solve = solves_.at(k);
  solve.snapshot = &snapshots_.at(k);
  RobotCommand& cmd = solve.command;
  cmd.id = solve.entry->id;
  cmd.activity = solve.entry->activity;
  for (const std::unique_ptr<CommandPart>& part : parts_) {
    if (part->Command(solve)) {
      cmd.source = part->source();
      return;
    }
  }
}

const std::vector<RobotCommand>& Coordinator::Impl::EndCycle() {
  commands_.clear();
  for (Solve& solve : solves_) {
    if (solve.command.id.empty()) {  // never solved: hold still
      solve.command.id = solve.entry->id;
      HoldStill(solve);
    }
  }
  if (s_.wall_guard) GuardRobots();
  for (Solve& solve : solves_) {
    Entry& e = *solve.entry;
    e.plan = solve.command.predicted;
    e.plan_time = t_;
    e.source = solve.command.source;
    if (e.rear_leads) {  // back into the robot's own description
      solve.command.input = controller::OtherEndLeading(solve.command.input);
      for (State& x : solve.command.predicted) x = controller::OtherEndLeading(x);
    }
    commands_.push_back(std::move(solve.command));
  }
  solves_.clear();
  snapshots_.clear();
  return commands_;
}

Coordinator::Coordinator(const map::WorldMap& world, CoordinatorSettings settings)
    : impl_(std::make_unique<Impl>(world, std::move(settings))) {}
Coordinator::~Coordinator() = default;

void Coordinator::AddRobot(const std::string& id, const RobotModel& model) {
  if (id.empty()) throw std::invalid_argument("a robot needs a non-empty id");
  if (impl_->robots_.count(id)) throw std::invalid_argument("robot '" + id + "' already exists");
  model.geometry.Validate();
  Impl::Entry e;
  e.id = id;
  e.number = impl_->next_number_++;
  e.model = model;
  e.mpc = std::make_unique<controller::MpcController>(model.geometry, impl_->s_.mpc);
  if (impl_->s_.turn_in_place) e.turn.emplace(model.geometry, impl_->s_.mpc, impl_->s_.turn);
  const controller::MpcSettings& ms = impl_->s_.mpc;
  const bool sideways = std::min({ms.u_max[controller::kDeltaF], -ms.u_min[controller::kDeltaF],
                                  ms.u_max[controller::kDeltaR], -ms.u_min[controller::kDeltaR]}) >=
                        M_PI / 2.0 - 1e-9;
  if (impl_->s_.docking && sideways) {  // otherwise RouteEnds are ignored: the MPC drives
    controller::DockSettings ds = impl_->s_.dock;
    ds.turn = impl_->s_.turn;
    e.dock.emplace(model.geometry, ms, ds);
  }
  if (impl_->s_.tight_tracking) e.tracker.emplace(model.geometry, ms, impl_->s_.track);
  impl_->robots_.emplace(id, std::move(e));
}

bool Coordinator::RemoveRobot(const std::string& id) { return impl_->robots_.erase(id) > 0; }
bool Coordinator::HasRobot(const std::string& id) const { return impl_->robots_.count(id) > 0; }
std::size_t Coordinator::num_robots() const { return impl_->robots_.size(); }

planner::Route Coordinator::SendTo(const std::string& id, const Pose2& from, const Pose2& goal,
                                   const RouteEnds& ends) {
  Impl::Entry& e = impl_->Find(id);
  // Which end leads this leg, and the route when choosing planned it: from here on the robot, its
  // poses and its goal are described with that end as the front.
  const bool straight_in = e.dock && StraightIn(ends);
  std::optional<planner::Route> planned;
  bool rear = false;
  if (straight_in) {
    // A straight move: the end it moves towards leads (a move backwards would creep at eta_min).
    const double ahead =
        std::cos(from.heading) * (goal.x - from.x) + std::sin(from.heading) * (goal.y - from.y);
    rear =
        impl_->MayLeadRear(e, ends.lead) && (ends.lead == Lead::kRear || ahead < -kStraightAhead);
  } else {
    rear = impl_->ChooseLead(e, e.dock ? ends.leave_via.value_or(from) : from,
                             e.dock ? ends.enter_via.value_or(goal) : goal, ends.lead, &planned);
  }
  if (rear != e.rear_leads) {
    e.rear_leads = rear;
    e.plan.clear();  // its last plan in the other description
  }
  const auto described = [&](const std::optional<Pose2>& p) -> std::optional<Pose2> {
    if (!p) return std::nullopt;
    return Impl::Described(e, *p);
  };
  return impl_->SendDescribed(
      e, Impl::Described(e, from), Impl::Described(e, goal),
      RouteEnds{described(ends.leave_via), described(ends.enter_via), ends.lead},
      std::move(planned));
}

planner::Route Coordinator::Impl::SendDescribed(Entry& e, const Pose2& from, const Pose2& goal,
                                                const RouteEnds& ends,
                                                std::optional<planner::Route> planned) {
  using Stage = Entry::DockStage;
  e.mpc->Reset();
  if (e.turn) e.turn->Reset();
  if (e.dock) e.dock->Reset();
  e.dock_stage = Stage::kNone;
  e.dock_started = false;
  e.leave_via.reset();
  e.dock_goal.reset();
  if (!e.dock) {
    e.goal = goal;
    return Plan(e, from, std::move(planned));
  }
  e.dock_goal = ends.enter_via ? std::optional<Pose2>(goal) : std::nullopt;
  e.goal = ends.enter_via.value_or(goal);
  if (StraightIn(ends)) {
    // Between the place and its approach, sent to that place: straight in, no route.
    e.leave_via.reset();
    e.goal = goal;
    e.dock_goal = goal;
    e.dock_may_turn = false;  // inside or at the mouth of the place: no room to turn
    e.follower.reset();
    e.route_length = 0.0;
    e.activity = Activity::kDocking;
    e.dock_stage = Stage::kIn;
    ++e.routes_planned;
    planner::Route direct;
    direct.status = planner::RouteStatus::kOk;
    direct.poses = {from, goal};
    direct.length = std::hypot(goal.x - from.x, goal.y - from.y);
    return direct;
  }
  if (ends.leave_via) {
    e.leave_via = ends.leave_via;
    e.dock_stage = Stage::kOut;
  }
  return Plan(e, ends.leave_via.value_or(from), std::move(planned));
}

bool Coordinator::Impl::ChooseLead(Entry& e, const Pose2& a, const Pose2& b, Lead lead,
                                   std::optional<planner::Route>* chosen) {
  if (!MayLeadRear(e, lead)) return false;
  if (lead == Lead::kRear) return true;
  // Both ways; the quicker reference leads, the front unless the rear gains lead_switch_gain.
  planner::RoutePlanner& planner = PlannerFor(e.model);
  planner::Route front = planner.Plan(a, b);
  planner::Route back = planner.Plan(HalfTurned(a), HalfTurned(b));
  const double t_front =
      front.ok() ? ReferenceOf(e, front).duration() : std::numeric_limits<double>::infinity();
  const double t_back =
      back.ok() ? ReferenceOf(e, back).duration() : std::numeric_limits<double>::infinity();
  const bool rear = back.ok() && t_back + s_.lead_switch_gain < t_front;
  *chosen = rear ? std::move(back) : std::move(front);
  return rear;
}

void DriveLimits::Validate() const {
  auto positive = [](const char* name, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("DriveLimits.") + name +
                                  " must be positive and finite, got " + std::to_string(v));
    }
  };
  positive("speed", speed);
  positive("acceleration", acceleration);
  positive("steering_rate", steering_rate);
}

void Coordinator::SetDriveLimits(const std::string& id, const std::optional<DriveLimits>& limits) {
  Impl::Entry& e = impl_->Find(id);
  if (limits) limits->Validate();
  e.limits = limits;
  controller::MpcSettings ms = impl_->s_.mpc;
  if (limits) {
    const double ts = ms.sample_time;
    for (int w = 0; w < 2; ++w) {  // a_f, a_r
      ms.u_max[w] = std::min(ms.u_max[w], limits->acceleration);
      ms.u_min[w] = std::max(ms.u_min[w], -limits->acceleration);
    }
    for (int w = 2; w < 4; ++w) {  // delta_f, delta_r per step
      ms.du_max[w] = std::min(ms.du_max[w], limits->steering_rate * ts);
      ms.du_min[w] = std::max(ms.du_min[w], -limits->steering_rate * ts);
    }
    ms.wheel_speed_max =
        std::max(std::min(ms.wheel_speed_max, limits->speed), ms.wheel_speed_min + 1e-3);
  }
  e.mpc = std::make_unique<controller::MpcController>(e.model.geometry, ms);
  // The manoeuvres beside the MPC drive within the same limits.
  if (e.tracker) e.tracker.emplace(e.model.geometry, ms, impl_->s_.track);
  if (e.dock && !e.dock->active()) {
    controller::DockSettings ds = impl_->s_.dock;
    ds.turn = impl_->s_.turn;
    ds.speed = std::min(ds.speed, ms.wheel_speed_max);
    e.dock.emplace(e.model.geometry, ms, ds);
  }
}

bool Coordinator::CanStandAt(const std::string& id, const Pose2& pose) const {
  return impl_->PlannerFor(impl_->Find(id).model).Valid(pose);
}

void Coordinator::Stop(const std::string& id) {
  Impl::Entry& e = impl_->Find(id);
  if (e.dock) e.dock->Reset();
  e.dock_stage = Impl::Entry::DockStage::kNone;
  e.leave_via.reset();
  e.dock_goal.reset();
  e.goal.reset();
  e.follower.reset();
  e.route_length = 0.0;
  e.activity = Activity::kIdle;
}

void Coordinator::BeginCycle(Time now, std::span<const RobotObservation> observations,
                             std::span<const Obstacle> people) {
  impl_->BeginCycle(Seconds(now), observations, people);
}
std::size_t Coordinator::num_solves() const { return impl_->solves_.size(); }
void Coordinator::SolveOne(std::size_t k) { impl_->SolveOne(k); }
const std::vector<RobotCommand>& Coordinator::EndCycle() { return impl_->EndCycle(); }
const std::vector<std::string>& Coordinator::unknown_ids() const { return impl_->unknown_; }

std::vector<RobotView> Coordinator::Robots() const {
  std::vector<RobotView> out;
  for (const auto& [id, e] : impl_->robots_) out.push_back(impl_->View(e));
  return out;
}

std::optional<RobotView> Coordinator::Robot(const std::string& id) const {
  auto it = impl_->robots_.find(id);
  if (it == impl_->robots_.end()) return std::nullopt;
  return impl_->View(it->second);
}

const planner::Trajectory* Coordinator::Reference(const std::string& id) const {
  auto it = impl_->robots_.find(id);
  if (it == impl_->robots_.end() || !it->second.follower) return nullptr;
  return &it->second.follower->trajectory();
}

const CoordinatorSettings& Coordinator::settings() const { return impl_->s_; }

}  // namespace wardfleet::fleet
