#include "wardfleet/fleet/deadlock.hpp"

// The pair-by-pair deadlock resolution (deadlock.hpp; docs/lifecycle.md, "Deadlocks"): the
// progress watch, what a stuck robot waits for, cycles of robots waiting for sections or places,
// and the straight moves that make way or get a robot out of a squeeze. Its settings:
// DeadlockSettings. It reads the fleet and acts on it through FleetOps, and asks the traffic rules
// through Traffic.

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "job_manager_detail.hpp"
#include "wardfleet/controller/checks.hpp"

namespace wardfleet::fleet {

using namespace job_detail;

namespace {

class PairwiseResolution final : public DeadlockResolution {
 public:
  PairwiseResolution(FleetOps& ops, Traffic& traffic, const DeadlockSettings& settings)
      : ops_(ops), traffic_(traffic), s_(settings) {}

  void Add(const ManagedRobot& r) override { watch_[r.id].progress_pose = r.pose; }
  void NewLeg(const ManagedRobot& r, Leg leg, Time now) override {
    Watch& w = watch_[r.id];
    if (leg != Leg::kBackOff) w.yield_for.clear();
    w.progress_pose = r.pose;
    w.progress_time = now;
  }
  void ProgressFrom(const ManagedRobot& r, Time now) override {
    Watch& w = watch_[r.id];
    w.progress_pose = r.pose;
    w.progress_time = now;
  }
  void ResolveWaits(Time now) override {
    BreakWaitCycles(now);
    ParkIdleKeepers(now);
  }
  void WatchProgress(Time now) override;
  int resolved() const override { return resolved_; }

 private:
  /// A robot's progress watch and the yields it made.
  struct Watch {
    /// Where it was when it last moved stuck_distance, and when.
    controller::Pose2 progress_pose;
    Time progress_time;
    /// Where it was when it last moved stuck_distance, turns aside, and when: turning counts as
    /// progress for 2 stuck_time after that, no longer.
    controller::Pose2 moved_pose;
    Time moved_time;
    /// The robot it last yielded to (made way or backed off for) and where it stood then.
    std::string yield_for;
    controller::Pose2 yield_pose;
    /// When it began waiting for an area or (pending) its place; none while not waiting.
    std::optional<Time> wait_since;
  };

  /// Robots that wait for areas in a cycle (each kept out by the next, holding or standing in
  /// what it needs) for stuck_time: the one whose job weighs most goes first.
  void BreakWaitCycles(Time now);
  /// A robot that has waited stuck_time for an area that a robot standing idle keeps it out of
  /// (standing in it: a go-to robot at its place there): ParkOutOfTheWay.
  void ParkIdleKeepers(Time now);
  /// A robot standing idle (leg none) in the way of `for_id` moves off. A go-to robot makes way by
  /// a straight move and goes back to its place, else parks at the nearest free parking or
  /// charging place that lies in no narrow section and whose way in passes no section `for_id`
  /// holds but those it stands in (it leaves those without asking). A job robot goes home (unless
  /// it stands at a parking or charging place, or at home). Returns whether it was sent.
  bool ParkOutOfTheWay(const ManagedRobot& keeper, const std::string& for_id, Time now);
  /// The first other robot within wait_for_range in the way of the next metres of its route.
  const ManagedRobot* FirstOnRoute(const ManagedRobot& r) const;
  /// Whether the robot's footprint at `at` keeps `clearance` m from every other robot.
  bool ClearOfRobots(const ManagedRobot& r, const controller::Pose2& at, double clearance) const;
  /// A straight move for `r` that makes way for `other`, or none.
  std::optional<controller::Pose2> ShuntFor(const ManagedRobot& r, const ManagedRobot& other) const;
  /// Sends `r` on a shunt to `to` (Leg::kBackOff), making way for `other`.
  void Shunt(const ManagedRobot& r, const ManagedRobot& other, const controller::Pose2& to,
             Time now);
  /// A robot stuck near a wall with no robot near: a straight move (away from the way it was
  /// going first) that ends clearly farther from the walls and clear of every robot; std::nullopt
  /// when it is not near a wall or none fits.
  std::optional<controller::Pose2> BackOut(const ManagedRobot& r) const;
  /// Makes that move (as a shunt with nobody to wait for), then resumes its leg.
  void Unstick(const ManagedRobot& r, const controller::Pose2& to, Time now);

  // The progress watch's rules, in the order WatchProgress tries them (docs/lifecycle.md,
  // "Deadlocks", has each with its test).
  /// A robot driving to its wait pose that stands for stuck_time picks its wait pose again.
  void WatchWayToWaitPose(const ManagedRobot& r, Watch& watch, Time now);
  /// Whether a robot meant to drive has made no progress for stuck_time (moving stuck_distance,
  /// or turning by stuck_turn for at most 2 stuck_time, counts).
  bool Stuck(const ManagedRobot& r, Watch& watch, Time now);
  /// A stuck robot: stays at its parking place, makes an idle robot in its way move off, backs
  /// out of a squeeze, is replanned alone, or resolves the pair it makes with what it waits for.
  void ResolveStuck(const ManagedRobot& r, Watch& watch, Time now);
  /// A jobless robot stuck at a free parking or charging place stays there (task Standing).
  bool StaysAtItsParkingPlace(const ManagedRobot& r, Time now);
  /// The pair stuck robot r -> blocker: who yields, and how.
  void ResolvePair(const ManagedRobot& r, const ManagedRobot& blocker, Time now);
  /// Whether `robot` backs off for `yielded_to` and stands where it began to (it got nowhere).
  bool BackOffFailed(const ManagedRobot& robot, const std::string& yielded_to) const;
  /// Which of the pair yields: the one whose job weighs less, among those that can.
  const ManagedRobot& Yielder(const ManagedRobot& r, const ManagedRobot& blocker,
                              bool blocker_back_off_failed) const;
  /// r holds the chain the blocker waits for and has not entered it: it lets the blocker go first.
  bool LetsTheWaiterGoFirst(const ManagedRobot& r, const ManagedRobot& blocker, Time now);
  /// A waiting robot in r's way makes way by a straight move, or waits off r's way.
  bool TheWaiterMakesWay(const ManagedRobot& waiter, const ManagedRobot& r, Time now);
  /// A robot backing off goes back to its errand while `other` yields (`how`).
  void ResumesItsErrand(const ManagedRobot& robot, const std::string& other,
                        event::ResumesWhile::Other how, Time now);
  /// `mover` makes way for `for_robot` by a straight move to `to`, and remembers it yielded.
  void MakeWay(const ManagedRobot& mover, const ManagedRobot& for_robot,
               const controller::Pose2& to, Time now);
  /// The yielder makes way by a straight move, or backs off to a refuge; with no refuge the other
  /// makes way, or the yielder is replanned. `stuck`: the robot whose watch fired.
  void Yields(const ManagedRobot& yielder, const ManagedRobot& other, const ManagedRobot& stuck,
              Time now);
  /// `robot` backs off to `refuge` for `for_robot`: the event, the leg, its progress from now.
  void BackOffTo(const ManagedRobot& robot, const ManagedRobot& for_robot,
                 const std::string& refuge, Time now);
  /// The nearest free parking or charging place at least 4 m from `other`, away from it and not
  /// beyond a narrow section; std::nullopt when none. `Beyond::kHeldByAnother`: only sections
  /// another robot holds count (those it stands in or holds itself, or nobody holds, do not).
  enum class Beyond { kAnySection, kHeldByAnother };
  std::optional<std::string> Refuge(const ManagedRobot& yielder, const ManagedRobot& other,
                                    Beyond beyond = Beyond::kAnySection) const;

  FleetOps& ops_;
  Traffic& traffic_;
  DeadlockSettings s_;
  std::map<std::string, Watch> watch_;
  int resolved_ = 0;
};

}  // namespace

void DeadlockSettings::Validate() const {
  constexpr const char* kOwner = "DeadlockSettings";
  controller::RequirePositive(kOwner, "stuck_time", stuck_time);
  controller::RequirePositive(kOwner, "stuck_distance", stuck_distance);
  controller::RequirePositive(kOwner, "stuck_turn", stuck_turn);
  controller::RequirePositive(kOwner, "wait_for_range", wait_for_range);
  controller::RequirePositive(kOwner, "blocker_lookahead", blocker_lookahead);
  controller::RequirePositive(kOwner, "blocker_clearance", blocker_clearance);
  controller::RequirePositive(kOwner, "shunt_wait", shunt_wait);
  controller::RequireAscendingLengths(kOwner, "shunt_lengths", shunt_lengths);
  controller::RequireAscendingLengths(kOwner, "sidestep_lengths", sidestep_lengths);
  controller::RequirePositive(kOwner, "shunt_sweep", shunt_sweep);
  controller::RequirePositive(kOwner, "shunt_sweep_clearance", shunt_sweep_clearance);
  controller::RequirePositive(kOwner, "shunt_wall_clearance", shunt_wall_clearance);
  controller::RequirePositive(kOwner, "shunt_robot_clearance", shunt_robot_clearance);
  controller::RequirePositive(kOwner, "shunt_path_clearance", shunt_path_clearance);
  controller::RequirePositive(kOwner, "shunt_gain", shunt_gain);
  controller::RequirePositive(kOwner, "back_out_near_wall", back_out_near_wall);
  controller::RequireAscendingLengths(kOwner, "back_out_lengths", back_out_lengths);
  controller::RequirePositive(kOwner, "back_out_gain", back_out_gain);
}

std::optional<controller::Pose2> PairwiseResolution::ShuntFor(const ManagedRobot& r,
                                                              const ManagedRobot& other) const {
  // Not while it is inside an area it holds (a move would leave it unannounced): Traffic's
  // MayLeaveRoute. A robot waiting for a place is sent to it again when it resumes.
  if (!traffic_.MayLeaveRoute(r.id)) return std::nullopt;
  // What the other will sweep next: deadlock.shunt_sweep m of its route from where it is (nothing
  // when it has no route).
  std::vector<controller::ConvexPolygon> sweep;
  if (other.route.size() >= 2) {
    const double end = std::min(other.route_s.back(), other.route_progress + s_.shunt_sweep);
    for (double s = other.route_progress; s <= end; s += 0.25) {
      sweep.push_back(controller::ConvexPolygon::Rectangle(PoseAlong(other.route, other.route_s, s),
                                                           other.length, other.width));
    }
  }
  auto sweep_clearance = [&](const controller::Pose2& at) {
    return ClearanceTo(controller::ConvexPolygon::Rectangle(at, r.length, r.width), sweep, kInf);
  };
  const controller::Vec2 here(r.pose.x, r.pose.y), them(other.pose.x, other.pose.y);
  const controller::Vec2 axis(std::cos(r.pose.heading), std::sin(r.pose.heading));
  const controller::Vec2 side(-axis.y(), axis.x());
  const double now_apart = (here - them).norm();
  // A straight move along `dir` (a unit vector: its own axis, or across it, sideways) of
  // `length`: clear of the walls all the way, outside every narrow corridor and junction (a door's
  // section reaches 1.5 m into the corridor it opens onto: driving along it is no passage, through
  // the door is), through no door (a bed made way 3 m ahead into a patient room, and stuck in it),
  // clear of every other robot all the way (the coordinator holds a dock move while a robot is
  // in its way: a cart sent 3 m back past a bed's corner stood in its move for an hour, 30 jobs,
  // seed 8) and by deadlock.shunt_robot_clearance where it ends.
  auto feasible = [&](const controller::Vec2& dir, double length) {
    for (int i = 1;; ++i) {
      const double d = std::min(0.2 * i, length);
      const controller::Vec2 q = here + d * dir;
      const controller::Pose2 pose{q.x(), q.y(), r.pose.heading};
      if (ops_.solid().At(pose, r.length, r.width) < s_.shunt_wall_clearance ||
          !ClearOfRobots(r, pose, s_.shunt_path_clearance)) {
        return false;
      }
      for (const NarrowSection& n : traffic_.reservations().sections()) {
        if (!n.door && map::PolygonContains(n.polygon, q)) return false;
      }
      if (d >= length) break;
    }
    const controller::Vec2 end = here + length * dir;
    const controller::Pose2 to{end.x(), end.y(), r.pose.heading};
    return Passages(traffic_.reservations().sections(), {r.pose, to}).empty() &&
           ClearOfRobots(r, to, s_.shunt_robot_clearance);
  };
  // Best: the shortest move that takes its footprint deadlock.shunt_sweep_clearance clear of the
  // other's way, sideways (pulling over to a wall of a wide corridor: a move along its axis only
  // shifts a head-on meeting by metres) or along its axis. Where none does, the move along its axis
  // that takes it farthest from the other, by deadlock.shunt_gain at least.
  std::optional<controller::Pose2> best;
  double best_length = kInf;
  if (!sweep.empty() && sweep_clearance(r.pose) < s_.shunt_sweep_clearance) {
    for (const controller::Vec2& dir :
         {side, controller::Vec2(-side), axis, controller::Vec2(-axis)}) {
      const bool across = dir.dot(axis) == 0.0;
      for (const double length : across ? std::span<const double>(s_.sidestep_lengths)
                                        : std::span<const double>(s_.shunt_lengths)) {
        if (length >= best_length) break;
        const controller::Vec2 end = here + length * dir;
        const controller::Pose2 to{end.x(), end.y(), r.pose.heading};
        if (sweep_clearance(to) < s_.shunt_sweep_clearance || !feasible(dir, length)) continue;
        best = to;
        best_length = length;
        break;
      }
    }
    if (best) return best;
  }
  double best_gain = s_.shunt_gain;
  for (const controller::Vec2& dir : {axis, controller::Vec2(-axis)}) {
    for (const double length : s_.shunt_lengths) {
      const controller::Vec2 end = here + length * dir;
      const double gain = (end - them).norm() - now_apart;
      if (gain <= best_gain + 1e-9 || !feasible(dir, length)) continue;
      best = controller::Pose2{end.x(), end.y(), r.pose.heading};
      best_gain = gain;
    }
  }
  return best;
}

void PairwiseResolution::Shunt(const ManagedRobot& r, const ManagedRobot& other,
                               const controller::Pose2& to, Time now) {
  const double c = std::cos(r.pose.heading), s = std::sin(r.pose.heading);
  const double along = (to.x - r.pose.x) * c + (to.y - r.pose.y) * s;
  const double left = -(to.x - r.pose.x) * s + (to.y - r.pose.y) * c;
  const bool sideways = std::abs(left) > std::abs(along);
  const double by = sideways ? left : along;
  ops_.Event(now, r.id, r.job_id, event::MakesWay{other.id, by, sideways});
  ops_.MoveStraight(r.id, to, other.id, other.pose, now);
}

bool PairwiseResolution::ParkOutOfTheWay(const ManagedRobot& keeper, const std::string& for_id,
                                         Time now) {
  if (keeper.mode() != RobotMode::kIdle || keeper.leg() != Leg::kNone || keeper.pending() ||
      !keeper.on_floor()) {
    return false;
  }
  if (keeper.takes_jobs() && ops_.jobs_held()) return false;  // held until Recover: it stays
  const map::Place* at = ops_.StandingAt(keeper);
  const bool aside = at != nullptr &&
                     (at->kind == map::PlaceKind::kParking || at->kind == map::PlaceKind::kCharger);
  // First, any idle robot steps out of the other's way by a straight move (ShuntFor: outside
  // the narrow sections) and goes back to its place once the other has passed. A job robot at
  // its home or a parking place too: a bed parked in an alcove facing radiology's door stood in
  // the turning sweep of every bed going in or out, which stood for good (generated grid floor,
  // seed 1).
  const auto other = ops_.robots().find(for_id);
  if (other != ops_.robots().end() && !keeper.destination().empty()) {
    if (const std::optional<controller::Pose2> to = ShuntFor(keeper, other->second)) {
      ++resolved_;
      ops_.Event(now, keeper.id, "",
                 event::InTheWay{for_id, event::InTheWay::Then::kMakesWayAndComesBack,
                                 keeper.destination()});
      ops_.StepAsideAndComeBack(keeper.id, *to, for_id, other->second.pose, now);
      return true;
    }
  }
  // Else a job robot idle away from its home and from the parking and charging places goes
  // home.
  if (keeper.takes_jobs() && !aside &&
      Distance(keeper.pose, map::RequirePlace(ops_.facility(), keeper.home).pose) >= 0.5) {
    ++resolved_;
    ops_.Event(now, keeper.id, "", event::InTheWay{for_id, event::InTheWay::Then::kGoesHome, ""});
    ops_.Free(keeper.id, now);
    return true;
  }
  // Else it parks at the nearest other parking or charging place that nobody else takes, that
  // lies in no narrow section (a floor may have parking places in a corridor: the e2e ward's
  // goals are), and whose way in passes no section the other holds. So does a job robot at its
  // home or at a parking place: sent home from a parking place it met the robot it stood aside
  // for (30 jobs, seed 4), and kept where it stood, a cart at its charger in an alcove that faces
  // a patient room's door across a 2.6 m dead-end corridor left a bed no room to turn in
  // (generated crossing floor, seed 2: the bed backed off and came back for two minutes).
  // Its way in (straight, by the approach) passes no section the other holds, but those it stands
  // in already: a cart at its goal in the junction before parking_01, which the bed it stood in
  // the way of held, is let into the alcove beside it.
  const SectionReservations& reservations = traffic_.reservations();
  const std::vector<std::string> standing_in = reservations.Occupied(keeper.id);
  auto stands_in = [&](const std::string& section) {
    return std::find(standing_in.begin(), standing_in.end(), section) != standing_in.end();
  };
  auto way_in = [&](const map::Place& p) {
    std::vector<controller::Pose2> line{keeper.pose};
    if (p.approach) line.push_back({p.approach->x(), p.approach->y(), p.pose.heading});
    line.push_back(p.pose);
    return Passages(traffic_.reservations().sections(), line);
  };
  auto through_held = [&](const map::Place& p) {
    for (const Passage& q : way_in(p)) {
      if (stands_in(q.section)) continue;
      for (const std::string& h : reservations.Holders(q.section)) {
        if (h == for_id) return true;
      }
    }
    return false;
  };
  const map::Place* park = nullptr;
  for (const map::Place& p : ops_.facility().places) {
    if ((p.kind != map::PlaceKind::kParking && p.kind != map::PlaceKind::kCharger) || &p == at ||
        ops_.ClaimedByOthers(keeper.id, p) ||
        InAnySection(traffic_.reservations().sections(), {p.pose.x, p.pose.y})) {
      continue;
    }
    if (through_held(p)) continue;
    if (park == nullptr || Distance(p.pose, keeper.pose) < Distance(park->pose, keeper.pose)) {
      park = &p;
    }
  }
  if (park == nullptr) return false;
  ++resolved_;
  ops_.Event(now, keeper.id, "",
             event::InTheWay{for_id, event::InTheWay::Then::kParks, park->name});
  ops_.Send(keeper.id, Leg::kHome, park->name, now);
  // A way in through the sections it stands in only asks for none: it leaves them.
  const std::vector<Passage> passages = way_in(*park);
  if (!passages.empty() && std::all_of(passages.begin(), passages.end(),
                                       [&](const Passage& q) { return stands_in(q.section); })) {
    ops_.DriveOut(keeper.id, park->name);
  }
  return true;
}

void PairwiseResolution::ParkIdleKeepers(Time now) {
  for (const auto& [id, r] : ops_.robots()) {
    Watch& w = watch_[id];
    if (!traffic_.Waiting(id) || !w.wait_since ||
        Seconds(now) - Seconds(*w.wait_since) < s_.stuck_time) {
      continue;
    }
    // Standing idle where it was sent, in the way: nothing else moves it. A bed at its goal in
    // the one-lane main corridor kept the cart coming the other way waiting for good (e2e
    // crossing, the first run with go-to robots in the lifecycle).
    const auto it = ops_.robots().find(traffic_.KeptOutBy(id));
    if (it != ops_.robots().end() && ParkOutOfTheWay(it->second, id, now)) w.wait_since = now;
  }
}

void PairwiseResolution::BreakWaitCycles(Time at) {
  const double now = Seconds(at);
  // Waiting: for a chain of sections (kept out by BlockedBy) or for a place (kept out by the robot
  // that takes it, PlaceTakenBy). A cart waiting for clean_pickup_02 stood with its corner in the
  // junction that the cart going there waited for (30 jobs, seed 9, with the main corridor's
  // parking junctions): a cycle through a place.
  const std::map<std::string, ManagedRobot>& robots = ops_.robots();
  auto waiting = [&](const ManagedRobot& x) {
    return traffic_.Waiting(x.id) || (x.pending() && Driving(x.leg()));
  };
  auto keeper = [&](const ManagedRobot& x) -> const ManagedRobot* {
    std::string id;
    if (traffic_.Waiting(x.id)) {
      id = traffic_.KeptOutBy(x.id);
    } else if (const ManagedRobot* o = ops_.PlaceTakenBy(x, x.destination())) {
      id = o->id;
    }
    auto it = robots.find(id);
    return it == robots.end() ? nullptr : &it->second;
  };
  for (const auto& [id, r] : robots) {
    Watch& w = watch_[id];
    if (!waiting(r)) {
      w.wait_since.reset();
    } else if (!w.wait_since) {
      w.wait_since = at;
    }
  }
  auto weight = [&](const ManagedRobot& x) { return ops_.OpenJobWeight(x.job_id).value_or(0.0); };
  for (const auto& [id, r] : robots) {
    // (Every robot waiting for an area has its wait_since: waiting(r), above.)
    if (!traffic_.Waiting(id) || now - Seconds(*watch_[id].wait_since) < s_.stuck_time) continue;
    // Follow who keeps it out; a cycle comes back to it.
    std::vector<const ManagedRobot*> cycle{&r};
    for (std::size_t k = 0; k < robots.size(); ++k) {
      const ManagedRobot* next = keeper(*cycle.back());
      if (next == nullptr || !waiting(*next)) {
        cycle.clear();
        break;
      }
      if (next == &r) break;
      if (std::find(cycle.begin(), cycle.end(), next) != cycle.end()) {
        cycle.clear();  // a cycle, but not through r: found from one of its own
        break;
      }
      cycle.push_back(next);
    }
    if (cycle.size() < 2) continue;
    // The robot of the cycle waiting for sections whose job weighs most (then the best rank)
    // goes first; one waiting for a place cannot (its place is another's).
    const ManagedRobot* first = nullptr;
    for (const ManagedRobot* m : cycle) {
      if (!traffic_.Waiting(m->id)) continue;
      if (first == nullptr || weight(*m) > weight(*first) ||
          (weight(*m) == weight(*first) &&
           traffic_.WaitRank(m->id) < traffic_.WaitRank(first->id))) {
        first = m;
      }
    }
    std::vector<std::string> others;
    for (const ManagedRobot* m : cycle) {
      if (m != first) others.push_back(m->id);
      watch_[m->id].wait_since = at;
    }
    // A robot of the cycle waiting for a place keeps the section it stands in (SendRobot): that
    // grant is what keeps `first` out, so it goes (the robot stands still; the stuck watch moves
    // it if it is in the way). A bed at lift_a in the lift lobby junction waited for bay_12, where
    // the cart waiting for the lobby stood, for an hour (greedy, one-lane main corridor, seed 13).
    for (const ManagedRobot* m : cycle) {
      if (m->pending() && m != first) traffic_.GiveUp(m->id);
    }
    if (first == nullptr || !traffic_.GoFirst(first->id)) continue;
    ++resolved_;
    ops_.Event(at, first->id, first->job_id, event::GoesFirstInCycle{others});
  }
}

bool PairwiseResolution::ClearOfRobots(const ManagedRobot& r, const controller::Pose2& at,
                                       double clearance) const {
  const controller::ConvexPolygon footprint =
      controller::ConvexPolygon::Rectangle(at, r.length, r.width);
  for (const ManagedRobot& o : OthersOnFloorOf(ops_.robots(), r.id)) {
    const controller::DistanceResult d = controller::Distance(
        footprint, controller::ConvexPolygon::Rectangle(o.pose, o.length, o.width));
    if (d.overlap || d.distance < clearance) return false;
  }
  return true;
}

std::optional<controller::Pose2> PairwiseResolution::BackOut(const ManagedRobot& r) const {
  if (r.pending() || traffic_.Waiting(r.id) || r.shunt()) return std::nullopt;
  const double here_clear = ops_.solid().At(r.pose, r.length, r.width);
  if (here_clear >= s_.back_out_near_wall) return std::nullopt;
  const controller::Vec2 axis(std::cos(r.pose.heading), std::sin(r.pose.heading));
  // The way it was going: along its route from where it is.
  double ahead = 1.0;
  if (r.route.size() >= 2) {
    const controller::Pose2 next = PoseAlong(r.route, r.route_s, r.route_progress + 0.5);
    ahead = (next.x - r.pose.x) * axis.x() + (next.y - r.pose.y) * axis.y() >= 0.0 ? 1.0 : -1.0;
  }
  for (const double sign : {-ahead, ahead}) {
    for (const double length : s_.back_out_lengths) {
      bool ok = true;
      controller::Pose2 end = r.pose;
      for (int i = 1; ok; ++i) {
        const double d = std::min(0.1 * i, length);
        end = {r.pose.x + sign * d * axis.x(), r.pose.y + sign * d * axis.y(), r.pose.heading};
        ok = ops_.solid().At(end, r.length, r.width) > 0.0;
        if (d >= length) break;
      }
      // Out of the squeeze: clearly farther from the walls where it ends, and clear of robots.
      ok = ok && ops_.solid().At(end, r.length, r.width) >= here_clear + s_.back_out_gain;
      if (ok && ClearOfRobots(r, end, s_.shunt_robot_clearance)) return end;
    }
  }
  return std::nullopt;
}

void PairwiseResolution::Unstick(const ManagedRobot& r, const controller::Pose2& to, Time now) {
  ops_.Event(now, r.id, r.job_id, event::BacksOut{s_.stuck_time, Distance(r.pose, to)});
  ops_.MoveStraight(r.id, to, "", r.pose, now);
}

const ManagedRobot* PairwiseResolution::FirstOnRoute(const ManagedRobot& r) const {
  if (r.route.size() < 2) return nullptr;
  const double end = std::min(r.route_s.back(), r.route_progress + s_.blocker_lookahead);
  for (double s = r.route_progress; s <= end; s += 0.25) {
    const controller::ConvexPolygon swept =
        controller::ConvexPolygon::Rectangle(PoseAlong(r.route, r.route_s, s), r.length, r.width);
    for (const ManagedRobot& o : OthersOnFloorOf(ops_.robots(), r.id)) {
      if (Distance(r.pose, o.pose) > s_.wait_for_range) continue;
      const controller::DistanceResult d = controller::Distance(
          swept, controller::ConvexPolygon::Rectangle(o.pose, o.length, o.width));
      if (d.overlap || d.distance < s_.blocker_clearance) return &o;
    }
  }
  return nullptr;
}

void PairwiseResolution::WatchProgress(Time at) {
  for (const auto& [id, r] : ops_.robots()) {
    Watch& watch = watch_[id];
    const bool on_leg =
        Driving(r.leg()) && !r.pending() && r.mode() != RobotMode::kPaused && !r.out_of_service();
    if (on_leg && traffic_.Waiting(id)) {
      WatchWayToWaitPose(r, watch, at);
    } else if (!on_leg) {
      // Not meant to drive (waiting for its place, standing, paused, out of service): its progress
      // counts from where it is.
      watch.progress_pose = watch.moved_pose = r.pose;
      watch.progress_time = watch.moved_time = at;
    } else if (Stuck(r, watch, at)) {
      ResolveStuck(r, watch, at);
    }
  }
}

void PairwiseResolution::WatchWayToWaitPose(const ManagedRobot& r, Watch& watch, Time at) {
  // A robot on its way to its wait pose that does not get there (a robot stands in its way)
  // stands wherever it stopped: in the 3 m corridor's middle, a cart stood where the bed it
  // waited for had to come out (30 jobs, seed 8). It picks its wait pose again, off the robots
  // standing now.
  const std::optional<RobotView> view = ops_.View(r.id);
  const bool on_way =
      view && (view->activity == Activity::kDriving || view->activity == Activity::kTurning ||
               view->activity == Activity::kNoRoute);
  if (!on_way || Distance(r.pose, watch.progress_pose) > s_.stuck_distance) {
    watch.progress_pose = r.pose;
    watch.progress_time = at;
    return;
  }
  if (Seconds(at) - Seconds(watch.progress_time) < s_.stuck_time) return;
  watch.progress_pose = r.pose;
  watch.progress_time = at;
  if (const std::optional<controller::Pose2> wait = traffic_.BetterWaitPose(r, s_.stuck_distance)) {
    ops_.Event(at, r.id, r.job_id, event::WaitsElsewhere{traffic_.NextArea(r.id)});
    ops_.Drive(r.id, *wait, "");
  } else {
    ops_.Stop(r.id);  // waits where it stands
  }
}

bool PairwiseResolution::Stuck(const ManagedRobot& r, Watch& watch, Time at) {
  const double now = Seconds(at);
  if (Distance(r.pose, watch.moved_pose) > s_.stuck_distance) {
    watch.moved_pose = r.pose;
    watch.moved_time = at;
  }
  // Progress: it moved, or turned (a turn in place moves the C.G. by millimetres), but turning
  // alone only for 2 stuck_time: a cart in clean supply swung +-35 degrees in place for the rest
  // of the run, never stuck (greedy, 30 jobs, seed 17).
  const bool turned =
      std::abs(controller::WrapAngle(r.pose.heading - watch.progress_pose.heading)) >
          s_.stuck_turn &&
      now - Seconds(watch.moved_time) < 2.0 * s_.stuck_time;
  if (Distance(r.pose, watch.progress_pose) > s_.stuck_distance || turned) {
    watch.progress_pose = r.pose;
    watch.progress_time = at;
    return false;
  }
  return now - Seconds(watch.progress_time) >= s_.stuck_time;
}

void PairwiseResolution::ResolveStuck(const ManagedRobot& r, Watch& watch, Time at) {
  if (StaysAtItsParkingPlace(r, at)) {
    watch.progress_pose = r.pose;
    watch.progress_time = at;
    return;
  }
  // Stuck. What does it wait for? The first robot within wait_for_range on the next metres of
  // its route (a bed granted the lobby door stood before the bed in it, and backed off for a
  // cart beside it, the nearest, every 20 s); else the nearest.
  const ManagedRobot* blocker = nullptr;
  double nearest = s_.wait_for_range;
  for (const ManagedRobot& o : OthersOnFloorOf(ops_.robots(), r.id)) {
    const double d = Distance(r.pose, o.pose);
    if (d < nearest) {
      nearest = d;
      blocker = &o;
    }
  }
  const ManagedRobot* ahead = FirstOnRoute(r);
  if (ahead != nullptr) blocker = ahead;
  watch.progress_pose = r.pose;
  watch.progress_time = at;
  // A robot standing idle where it was sent, in the way, moves off (ParkOutOfTheWay): a standing
  // robot cannot back off, and the stuck one found no place to back off to and replanned every
  // 20 s behind a cart at its goal in the main corridor (e2e, invalid messages, session 16).
  if (blocker != nullptr && ParkOutOfTheWay(*blocker, r.id, at)) return;
  // Against a wall (the guard holds it) with no robot in its way: the wall holds it, not the
  // robot nearest, and a replan from there begins with the same squeeze (a bed leaving room_11
  // turned early and stood in the door for an hour, replanned every 20 s; a bed turning into
  // room_08 stood on the door's jamb for an hour, a cart waiting in the charger alcove behind
  // it "the robot it waited for"). It first backs straight out, away from the way it was
  // going, then replans.
  if (ahead == nullptr) {
    if (const std::optional<controller::Pose2> out = BackOut(r)) {
      Unstick(r, *out, at);
      return;
    }
  }
  if (blocker == nullptr) {
    ops_.Event(at, r.id, r.job_id, event::StuckAlone{s_.stuck_time});
    ops_.Replan(r.id, at);
    return;
  }
  ResolvePair(r, *blocker, at);
}

bool PairwiseResolution::StaysAtItsParkingPlace(const ManagedRobot& r, Time at) {
  // Stuck while it has no job (nor a go-to), at a parking or charging place: it stays there, out
  // of the way (an idle bed docking out of charger_01 to back off, and the bed with a patient in
  // front of the alcove, held each other for an hour: 30 jobs, seed 4).
  const map::Place* place = ops_.StandingAt(r);
  if (place == nullptr || !r.job_id.empty() || r.go_to ||
      (place->kind != map::PlaceKind::kParking && place->kind != map::PlaceKind::kCharger)) {
    return false;
  }
  for (const auto& [oid, o] : ops_.robots()) {
    if (oid != r.id && (o.destination() == place->name || ops_.StandingAt(o) == place)) {
      return false;
    }
  }
  ops_.Event(at, r.id, "", event::StaysOutOfTheWay{place->name});
  ops_.StayAt(r.id, place->name, at);
  return true;
}

bool PairwiseResolution::BackOffFailed(const ManagedRobot& robot,
                                       const std::string& yielded_to) const {
  // Stuck again in the back-off it made for `yielded_to`, where it began it.
  const auto it = watch_.find(robot.id);
  return robot.leg() == Leg::kBackOff && it != watch_.end() && it->second.yield_for == yielded_to &&
         Distance(robot.pose, it->second.yield_pose) < s_.stuck_distance;
}

const ManagedRobot& PairwiseResolution::Yielder(const ManagedRobot& r, const ManagedRobot& blocker,
                                                bool blocker_back_off_failed) const {
  // A wait-for edge r -> blocker. The one of the two whose job matters less backs off; a
  // blocker that is standing (waiting at a place, idle, charging) cannot back off itself.
  auto weight = [&](const ManagedRobot& x) {
    return x.job_id.empty() ? 0.0 : ops_.OpenJobWeight(x.job_id).value_or(0.5);
  };
  // A blocker waiting for a place, or for a section r does not hold, is waiting already: r
  // yields. A robot whose back-off got it nowhere (stuck again in it) hands the yield to the
  // other: the same robot was sent to the same refuge every 20 s for an hour while the other
  // stood in its way (30 jobs, seed 1). So does a blocker still standing where it was sent
  // back from for r: r's own watch, firing first, sent a bed back again every 20 s for an hour
  // (seed 1, the lobby door), and the bed's own watch never came.
  const bool waits_for_area = traffic_.Waiting(blocker.id);
  const bool can_yield = Driving(blocker.leg()) && !blocker.pending() && !waits_for_area &&
                         blocker.mode() != RobotMode::kPaused;
  const bool r_back_off_failed = r.leg() == Leg::kBackOff && blocker.leg() != Leg::kBackOff;
  const ManagedRobot* yielder = &r;
  if (!blocker_back_off_failed && can_yield && (weight(blocker) < weight(r) || r_back_off_failed)) {
    yielder = &blocker;
  }
  // A blocker waiting for a section that r holds or stands in is in the way of the robot it waits
  // for: it makes way, whatever its job (it holds nothing to give up; r yielding would still
  // stand in the section). A cart waiting at the cross corridor's mouth held a bed coming up it
  // for ten minutes, the bed backing off to the same charger behind the cart every 20 s.
  if (waits_for_area && !blocker.pending() && Driving(blocker.leg()) &&
      blocker.mode() != RobotMode::kPaused && traffic_.WaitsFor(blocker.id, r.id)) {
    yielder = &blocker;
  }
  return *yielder;
}

bool PairwiseResolution::LetsTheWaiterGoFirst(const ManagedRobot& r, const ManagedRobot& blocker,
                                              Time at) {
  // r holds a chain it has not entered, and a robot waiting for that chain stands between r and
  // its entry: r lets it go first (it gives up its grant and asks again; the other is granted
  // its chain whoever waits ahead). A bed with its patient, granted the main corridor's parking
  // junctions, stood behind two carts waiting for them, the carts backing off every 20 s for
  // an hour to a parking place beyond the junctions (30 jobs, seed 8). Not back to a robot that
  // let r go first: two carts in soiled utility, each in the other's way out, handed the chain
  // to and fro every 20 s for an hour (one-lane main corridor, seed 8); the waiter makes way
  // instead (TheWaiterMakesWay).
  if (blocker.pending()) return false;
  std::optional<std::vector<std::string>> handed = traffic_.LetGoFirst(r, blocker);
  if (!handed) return false;
  ++resolved_;
  ops_.Event(at, r.id, r.job_id, event::LetsGoFirst{blocker.id, std::move(*handed)});
  return true;
}

bool PairwiseResolution::TheWaiterMakesWay(const ManagedRobot& waiter, const ManagedRobot& r,
                                           Time at) {
  // A blocker that waits (for a section or a place) and stands in r's way makes way where a
  // straight move takes it off r's way: it makes no progress where it stands anyway. A cart
  // waiting for the junction before parking_01 held the bed docking out of it for an hour, the
  // bed "backing off" every 20 s from inside the alcove (30 jobs, seed 5).
  const bool waits = (traffic_.Waiting(waiter.id) || waiter.pending()) && Driving(waiter.leg()) &&
                     waiter.mode() != RobotMode::kPaused;
  if (!waits) return false;
  if (const std::optional<controller::Pose2> to = ShuntFor(waiter, r)) {
    ++resolved_;
    MakeWay(waiter, r, *to, at);
    return true;
  }
  // No straight move does: a robot waiting for a chain picks its wait pose again, now off r's
  // way too (its pose was picked before r drove here), and goes there when one is clear.
  const std::optional<controller::Pose2> wait =
      traffic_.Waiting(waiter.id) && !waiter.pending()
          ? traffic_.BetterWaitPose(waiter, s_.stuck_distance)
          : std::nullopt;
  if (!wait) return false;
  ++resolved_;
  ops_.Event(at, waiter.id, waiter.job_id,
             event::WaitsOffItsWay{r.id, traffic_.NextArea(waiter.id)});
  ops_.Drive(waiter.id, *wait, "");
  return true;
}

void PairwiseResolution::ResumesItsErrand(const ManagedRobot& robot, const std::string& other,
                                          event::ResumesWhile::Other how, Time at) {
  const Errand then = robot.back_off()->then;
  ops_.Event(at, robot.id, robot.job_id, event::ResumesWhile{then.leg, then.place, other, how});
  ops_.Send(robot.id, then.leg, then.place, at);
}

void PairwiseResolution::MakeWay(const ManagedRobot& mover, const ManagedRobot& for_robot,
                                 const controller::Pose2& to, Time at) {
  Watch& w = watch_[mover.id];
  w.yield_for = for_robot.id;
  w.yield_pose = mover.pose;
  Shunt(mover, for_robot, to, at);
}

void PairwiseResolution::ResolvePair(const ManagedRobot& r, const ManagedRobot& blocker, Time at) {
  const bool blocker_back_off_failed = BackOffFailed(blocker, r.id);
  const ManagedRobot& yielder = Yielder(r, blocker, blocker_back_off_failed);
  if (LetsTheWaiterGoFirst(r, blocker, at)) return;
  if (&yielder == &r && !blocker_back_off_failed && TheWaiterMakesWay(blocker, r, at)) return;
  if (&yielder == &r && blocker_back_off_failed) {
    // r takes its turn: the blocker goes back to what it was doing.
    ResumesItsErrand(blocker, r.id, event::ResumesWhile::Other::kYields, at);
  }
  const ManagedRobot& other = &yielder == &r ? blocker : r;
  Yields(yielder, other, r, at);
}

void PairwiseResolution::Yields(const ManagedRobot& yielder, const ManagedRobot& other,
                                const ManagedRobot& stuck, Time at) {
  // The stuck robot, when it is the other one and backing off itself, goes back to its errand
  // once the yielder moves.
  auto stuck_resumes = [&](event::ResumesWhile::Other how) {
    if (&yielder != &stuck && stuck.leg() == Leg::kBackOff) {
      ResumesItsErrand(stuck, yielder.id, how, at);
    }
  };
  watch_[yielder.id].yield_for = other.id;
  watch_[yielder.id].yield_pose = yielder.pose;
  // Make way by a straight move where one does (no turn, which the other may stand in the way
  // of: beds sent to a parking place behind them stood for an hour, each in the other's sweep).
  if (const std::optional<controller::Pose2> to = ShuntFor(yielder, other)) {
    ++resolved_;
    Shunt(yielder, other, *to, at);
    stuck_resumes(event::ResumesWhile::Other::kMakesWay);
    return;
  }
  const std::optional<std::string> refuge = Refuge(yielder, other);
  ++resolved_;
  if (!refuge) {
    // The yielder can go nowhere: the other makes way instead where a straight move does (two
    // carts met in soiled utility, the one to yield hemmed in by the walls; it "replanned"
    // every 20 s for the rest of the run while the other could have pulled over: greedy,
    // one-lane main corridor, seed 12).
    if (Driving(other.leg()) && !other.pending() && other.mode() != RobotMode::kPaused) {
      if (const std::optional<controller::Pose2> to = ShuntFor(other, yielder)) {
        MakeWay(other, yielder, *to, at);
        return;
      }
      // Nor by a straight move: the other backs off to a refuge of its own, away from the
      // yielder. A cart turned round by a new job in the one-lane main corridor, with no refuge
      // beyond it, faced a bed on its way to charge; the cart "replanned" every 20 s for an hour
      // while the bed could have backed off the way it came (30 jobs, seed 13).
      if (other.leg() != Leg::kBackOff) {
        if (const std::optional<std::string> theirs =
                Refuge(other, yielder, Beyond::kHeldByAnother)) {
          watch_[other.id].yield_for = yielder.id;
          watch_[other.id].yield_pose = other.pose;
          BackOffTo(other, yielder, *theirs, at);
          return;
        }
      }
    }
    ops_.Event(at, yielder.id, yielder.job_id, event::NoPlaceToBackOff{other.id});
    ops_.Replan(yielder.id, at);
    return;
  }
  BackOffTo(yielder, other, *refuge, at);
  // The other backs off now: the stuck robot goes back to what it was doing.
  stuck_resumes(event::ResumesWhile::Other::kBacksOff);
}

void PairwiseResolution::BackOffTo(const ManagedRobot& robot, const ManagedRobot& for_robot,
                                   const std::string& refuge, Time at) {
  ops_.Event(at, robot.id, robot.job_id, event::BacksOffTo{for_robot.id, refuge});
  // A back-off to the refuge goes back to what the robot does now (or to what it did before a
  // back-off it is on already).
  ops_.Send(robot.id, Leg::kBackOff, refuge, at);
  watch_[robot.id].progress_time = at;
}

std::optional<std::string> PairwiseResolution::Refuge(const ManagedRobot& yielder,
                                                      const ManagedRobot& other,
                                                      Beyond beyond) const {
  // The nearest free parking-like place at least 4 m from the other robot.
  std::optional<std::string> refuge;
  double best = kInf;
  for (const map::Place& p : ops_.facility().places) {
    if (p.kind != map::PlaceKind::kParking && p.kind != map::PlaceKind::kCharger) continue;
    if (ops_.ClaimedByOthers(yielder.id, p) || Distance(p.pose, other.pose) < 4.0) continue;
    // Nor one that lies beyond a narrow section (its approach in one: parking_02 off the main
    // corridor's parking junction): the robot would wait for that section on its way there,
    // where it stands (30 jobs, seed 8, with those junctions). The straight line there is not
    // its route, so the yielder's own refuge keeps off every section on it: with only held
    // sections counted, a cart chose a parking place 36 m off whose route went through a door
    // another held, and stood (30 jobs, seed 16). The other's last resort (Yields) counts only
    // the sections another robot holds: the ones it stands in or holds are what backing off
    // leaves, and inside a one-lane corridor every refuge lies beyond one (30 jobs, seed 13).
    std::vector<controller::Pose2> line{yielder.pose};
    if (p.approach) line.push_back({p.approach->x(), p.approach->y(), p.pose.heading});
    line.push_back(p.pose);
    const std::vector<NarrowSection>& sections = traffic_.reservations().sections();
    const std::vector<Passage> passes = Passages(sections, line);
    // The chain of sections it stands in (from where it is, with those too close to wait between)
    // is what backing off leaves, not a section it would wait for on its way: inside a lane every
    // refuge lies beyond the lane, and with lanes wherever two beds cannot pass (generated floors)
    // a robot in a corridor had none ("no free place to back off to" for the rest of the run).
    std::vector<std::string> leaves;
    if (const std::vector<SectionChain> chains = Chains(sections, line, passes, yielder.length);
        !chains.empty() && chains.front().entry_s <= 0.0) {
      for (const Passage& q : chains.front().passages) leaves.push_back(q.section);
    }
    const auto waits_for = [&](const Passage& q) {
      if (std::find(leaves.begin(), leaves.end(), q.section) != leaves.end()) return false;
      if (beyond == Beyond::kAnySection) return true;
      if (q.entry_s <= 0.0) return false;
      for (const std::string& h : traffic_.reservations().Holders(q.section)) {
        if (h != yielder.id) return true;
      }
      return false;
    };
    if (std::any_of(passes.begin(), passes.end(), waits_for)) continue;
    // Away from the other, not past it: a bed backing off to the parking place behind the bed
    // it faced in the lobby door was sent there every 20 s for an hour, and a bed sent to a
    // charger past the bed it faced tried again every 20 s for 80 minutes (30 jobs, seed 6).
    // None on the other's side of it, nor the one it is stuck backing off to already.
    if (yielder.leg() == Leg::kBackOff && yielder.destination() == p.name) continue;
    const double toward = (p.pose.x - yielder.pose.x) * (other.pose.x - yielder.pose.x) +
                          (p.pose.y - yielder.pose.y) * (other.pose.y - yielder.pose.y);
    if (toward > 0.0) continue;
    const double d = Distance(p.pose, yielder.pose);
    if (d < best) {
      best = d;
      refuge = p.name;
    }
  }
  return refuge;
}

std::unique_ptr<DeadlockResolution> MakePairwiseResolution(FleetOps& ops, Traffic& traffic,
                                                           const DeadlockSettings& settings) {
  return std::make_unique<PairwiseResolution>(ops, traffic, settings);
}

}  // namespace wardfleet::fleet
