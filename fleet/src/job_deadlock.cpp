#include "wardfleet/fleet/job_manager.hpp"

// The job manager's deadlock resolution (docs/lifecycle.md, "Deadlocks"): the progress watch,
// what a stuck robot waits for, cycles of robots waiting for sections, and the straight moves that
// make way or get a robot out of a squeeze. Its settings: DeadlockSettings.

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "job_manager_detail.hpp"
#include "wardfleet/controller/checks.hpp"

namespace wardfleet::fleet {

using namespace job_detail;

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

std::optional<controller::Pose2> JobManager::ShuntFor(const ManagedRobot& r,
                                                      const ManagedRobot& other) const {
  // Not while it is inside a narrow section it holds (a move would leave it unannounced). A chain
  // it holds but has not entered, or waits for, it gives up (FollowRoute) and asks for again when
  // it resumes; a robot waiting for a place is sent to it again when it resumes.
  if (!r.sections_entered.empty()) return std::nullopt;
  // A robot waiting for a chain holds nothing of it: it may make way (it asks again after).
  if (r.section_wait && reservations_.Granted(r.id) && !reservations_.Claimed(r.id).empty()) {
    return std::nullopt;
  }
  // What the other will sweep next: deadlock.shunt_sweep m of its route from where it is (nothing
  // when it has no route).
  std::vector<controller::ConvexPolygon> sweep;
  if (other.route.size() >= 2) {
    const double end =
        std::min(other.route_s.back(), other.route_progress + s_.deadlock.shunt_sweep);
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
      if (solid_.At(pose, r.length, r.width) < s_.deadlock.shunt_wall_clearance ||
          !ClearOfRobots(r, pose, s_.deadlock.shunt_path_clearance)) {
        return false;
      }
      for (const NarrowSection& n : reservations_.sections()) {
        if (!n.door && map::PolygonContains(n.polygon, q)) return false;
      }
      if (d >= length) break;
    }
    const controller::Vec2 end = here + length * dir;
    const controller::Pose2 to{end.x(), end.y(), r.pose.heading};
    return Passages(reservations_.sections(), {r.pose, to}).empty() &&
           ClearOfRobots(r, to, s_.deadlock.shunt_robot_clearance);
  };
  // Best: the shortest move that takes its footprint deadlock.shunt_sweep_clearance clear of the
  // other's way, sideways (pulling over to a wall of a wide corridor: a move along its axis only
  // shifts a head-on meeting by metres) or along its axis. Where none does, the move along its axis
  // that takes it farthest from the other, by deadlock.shunt_gain at least.
  std::optional<controller::Pose2> best;
  double best_length = kInf;
  if (!sweep.empty() && sweep_clearance(r.pose) < s_.deadlock.shunt_sweep_clearance) {
    for (const controller::Vec2& dir :
         {side, controller::Vec2(-side), axis, controller::Vec2(-axis)}) {
      const bool across = dir.dot(axis) == 0.0;
      for (const double length : across ? std::span<const double>(s_.deadlock.sidestep_lengths)
                                        : std::span<const double>(s_.deadlock.shunt_lengths)) {
        if (length >= best_length) break;
        const controller::Vec2 end = here + length * dir;
        const controller::Pose2 to{end.x(), end.y(), r.pose.heading};
        if (sweep_clearance(to) < s_.deadlock.shunt_sweep_clearance || !feasible(dir, length))
          continue;
        best = to;
        best_length = length;
        break;
      }
    }
    if (best) return best;
  }
  double best_gain = s_.deadlock.shunt_gain;
  for (const controller::Vec2& dir : {axis, controller::Vec2(-axis)}) {
    for (const double length : s_.deadlock.shunt_lengths) {
      const controller::Vec2 end = here + length * dir;
      const double gain = (end - them).norm() - now_apart;
      if (gain <= best_gain + 1e-9 || !feasible(dir, length)) continue;
      best = controller::Pose2{end.x(), end.y(), r.pose.heading};
      best_gain = gain;
    }
  }
  return best;
}

void JobManager::Shunt(ManagedRobot& r, const ManagedRobot& other, const controller::Pose2& to,
                       double now) {
  const double c = std::cos(r.pose.heading), s = std::sin(r.pose.heading);
  const double along = (to.x - r.pose.x) * c + (to.y - r.pose.y) * s;
  const double left = -(to.x - r.pose.x) * s + (to.y - r.pose.y) * c;
  const bool sideways = std::abs(left) > std::abs(along);
  const double by = sideways ? left : along;
  Event(now, r.id, r.job_id, event::MakesWay{other.id, by, sideways});
  MoveStraight(r, to, other.id, other.pose, now);
}

void JobManager::MoveStraight(ManagedRobot& r, const controller::Pose2& to,
                              const std::string& for_id, const controller::Pose2& for_pose,
                              double now) {
  // for_id empty: nobody to wait for at its end, it resumes at once.
  r.task = task::BackingOff{"", false, StraightMove{to, for_id, for_pose, std::nullopt},
                            r.errand_after_back_off()};
  r.progress_pose = r.pose;
  r.progress_time = TimeAt(now);
  const controller::Pose2 from = r.pose;
  coordinator_.SendTo(r.id, from, to, RouteEnds{to, to});
  FollowRoute(r, {from, to}, now);
}

bool JobManager::ParkOutOfTheWay(ManagedRobot& keeper, const std::string& for_id, double now) {
  if (keeper.mode() != RobotMode::kIdle || keeper.leg() != Leg::kNone || keeper.pending() ||
      !keeper.on_floor()) {
    return false;
  }
  const map::Place* at = StandingAt(keeper);
  const bool aside = at != nullptr &&
                     (at->kind == map::PlaceKind::kParking || at->kind == map::PlaceKind::kCharger);
  if (keeper.takes_jobs()) {
    // A job robot idle at a parking or charging place (its home, or where it stayed out of the
    // way: 30 jobs, seed 4) stays: sent home from there it met the robot it stood aside for. So
    // does one held until Recover.
    if (aside || jobs_held_ ||
        Distance(keeper.pose, map::RequirePlace(facility_, keeper.home).pose) < 0.5) {
      return false;
    }
    ++deadlocks_resolved_;
    Event(now, keeper.id, "", event::InTheWay{for_id, event::InTheWay::Then::kGoesHome, ""});
    Free(keeper, now);
    return true;
  }
  // A go-to robot first steps out of the other's way by a straight move (ShuntFor: outside the
  // narrow sections) and goes back to its place once the other has passed.
  // (Only a robot that has a place to go back to.)
  if (const auto other = robots_.find(for_id);
      other != robots_.end() && !keeper.destination().empty()) {
    if (const std::optional<controller::Pose2> to = ShuntFor(keeper, other->second)) {
      ++deadlocks_resolved_;
      Event(now, keeper.id, "",
            event::InTheWay{for_id, event::InTheWay::Then::kMakesWayAndComesBack,
                            keeper.destination()});
      keeper.go_to = keeper.destination();
      keeper.task = task::Going{Leg::kGoTo, keeper.destination()};
      SetMode(keeper, RobotMode::kWorking, now);
      MoveStraight(keeper, *to, for_id, other->second.pose, now);
      return true;
    }
  }
  // Else it parks at the nearest parking or charging place that nobody else takes, that lies in
  // no narrow section (a floor may have parking places in a corridor: the e2e ward's goals are),
  // and whose way in passes no section the other holds.
  // Its way in (straight, by the approach) passes no section the other holds, but those it stands
  // in already: a cart at its goal in the junction before parking_01, which the bed it stood in
  // the way of held, is let into the alcove beside it.
  const std::vector<std::string> standing_in = reservations_.Occupied(keeper.id);
  auto stands_in = [&](const std::string& section) {
    return std::find(standing_in.begin(), standing_in.end(), section) != standing_in.end();
  };
  auto way_in = [&](const map::Place& p) {
    std::vector<controller::Pose2> line{keeper.pose};
    if (p.approach) line.push_back({p.approach->x(), p.approach->y(), p.pose.heading});
    line.push_back(p.pose);
    return Passages(reservations_.sections(), line);
  };
  auto through_held = [&](const map::Place& p) {
    for (const Passage& q : way_in(p)) {
      if (stands_in(q.section)) continue;
      for (const std::string& h : reservations_.Holders(q.section)) {
        if (h == for_id) return true;
      }
    }
    return false;
  };
  const map::Place* park = nullptr;
  for (const map::Place& p : facility_.places) {
    if ((p.kind != map::PlaceKind::kParking && p.kind != map::PlaceKind::kCharger) || &p == at ||
        ClaimedByOthers(keeper.id, p) ||
        InAnySection(reservations_.sections(), {p.pose.x, p.pose.y})) {
      continue;
    }
    if (through_held(p)) continue;
    if (park == nullptr || Distance(p.pose, keeper.pose) < Distance(park->pose, keeper.pose)) {
      park = &p;
    }
  }
  if (park == nullptr) return false;
  ++deadlocks_resolved_;
  Event(now, keeper.id, "", event::InTheWay{for_id, event::InTheWay::Then::kParks, park->name});
  SendRobot(keeper, Leg::kHome, park->name, now);
  // A way in through the sections it stands in only asks for none: it leaves them.
  const std::vector<Passage> passages = way_in(*park);
  if (!passages.empty() && std::all_of(passages.begin(), passages.end(),
                                       [&](const Passage& q) { return stands_in(q.section); })) {
    Drive(keeper, park->pose, park->name);
    DropRoute(keeper, /*keep_inside=*/true);
    if (const std::optional<RobotView> view = coordinator_.Robot(keeper.id)) {
      keeper.routes_seen = view->routes_planned;
    }
  }
  return true;
}

void JobManager::ParkIdleKeepers(double now) {
  for (auto& [id, r] : robots_) {
    if (!r.section_wait || !r.wait_since || now - Seconds(*r.wait_since) < s_.deadlock.stuck_time) {
      continue;
    }
    // Standing idle where it was sent, in the way: nothing else moves it. A bed at its goal in
    // the one-lane main corridor kept the cart coming the other way waiting for good (e2e
    // crossing, the first run with go-to robots in the lifecycle).
    const auto it = robots_.find(reservations_.BlockedBy(id));
    if (it != robots_.end() && ParkOutOfTheWay(it->second, id, now)) r.wait_since = TimeAt(now);
  }
}

void JobManager::BreakWaitCycles(double now) {
  // Waiting: for a chain of sections (kept out by BlockedBy) or for a place (kept out by the robot
  // that takes it, PlaceTakenBy). A cart waiting for clean_pickup_02 stood with its corner in the
  // junction that the cart going there waited for (30 jobs, seed 9, with the main corridor's
  // parking junctions): a cycle through a place.
  auto waiting = [&](const ManagedRobot& x) {
    return x.section_wait || (x.pending() && Driving(x.leg()));
  };
  auto keeper = [&](const ManagedRobot& x) -> ManagedRobot* {
    std::string id;
    if (x.section_wait) {
      id = reservations_.BlockedBy(x.id);
    } else if (const ManagedRobot* o = PlaceTakenBy(x, x.destination())) {
      id = o->id;
    }
    auto it = robots_.find(id);
    return it == robots_.end() ? nullptr : &it->second;
  };
  for (auto& [id, r] : robots_) {
    if (!waiting(r)) {
      r.wait_since.reset();
    } else if (!r.wait_since) {
      r.wait_since = TimeAt(now);
    }
  }
  auto weight = [&](const ManagedRobot& x) {
    auto it = jobs_.find(x.job_id);
    return it == jobs_.end() || IsFinal(it->second.state) ? 0.0 : Weight(it->second);
  };
  for (auto& [id, r] : robots_) {
    // (Every robot waiting for a section has its wait_since: waiting(r), above.)
    if (!r.section_wait || now - Seconds(*r.wait_since) < s_.deadlock.stuck_time) continue;
    // Follow who keeps it out; a cycle comes back to it.
    std::vector<ManagedRobot*> cycle{&r};
    for (std::size_t k = 0; k < robots_.size(); ++k) {
      ManagedRobot* next = keeper(*cycle.back());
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
    ManagedRobot* first = nullptr;
    for (ManagedRobot* m : cycle) {
      if (!m->section_wait) continue;
      if (first == nullptr || weight(*m) > weight(*first) ||
          (weight(*m) == weight(*first) && m->chain_rank < first->chain_rank)) {
        first = m;
      }
    }
    std::vector<std::string> others;
    for (ManagedRobot* m : cycle) {
      if (m != first) others.push_back(m->id);
      m->wait_since = TimeAt(now);
    }
    // A robot of the cycle waiting for a place keeps the section it stands in (SendRobot): that
    // grant is what keeps `first` out, so it goes (the robot stands still; the stuck watch moves
    // it if it is in the way). A bed at lift_a in the lift lobby junction waited for bay_12, where
    // the cart waiting for the lobby stood, for an hour (greedy, one-lane main corridor, seed 13).
    for (ManagedRobot* m : cycle) {
      if (m->pending() && m != first) reservations_.ReleaseAll(m->id);
    }
    if (first == nullptr || !reservations_.GrantFirst(first->id)) continue;
    ++deadlocks_resolved_;
    Event(now, first->id, first->job_id, event::GoesFirstInCycle{others});
  }
}

bool JobManager::WaitsFor(const ManagedRobot& waiter, const std::string& holder) const {
  if (!waiter.section_wait || reservations_.Granted(waiter.id)) return false;
  if (reservations_.BlockedBy(waiter.id) == holder) return true;
  for (const Passage& p : reservations_.Claimed(waiter.id)) {
    for (const std::string& h : reservations_.Holders(p.section)) {
      if (h == holder) return true;
    }
  }
  return false;
}

bool JobManager::ClearOfRobots(const ManagedRobot& r, const controller::Pose2& at,
                               double clearance) const {
  const controller::ConvexPolygon footprint =
      controller::ConvexPolygon::Rectangle(at, r.length, r.width);
  for (const ManagedRobot& o : OthersOnFloor(r.id)) {
    const controller::DistanceResult d = controller::Distance(
        footprint, controller::ConvexPolygon::Rectangle(o.pose, o.length, o.width));
    if (d.overlap || d.distance < clearance) return false;
  }
  return true;
}

std::optional<controller::Pose2> JobManager::BackOut(const ManagedRobot& r) const {
  if (r.pending() || r.section_wait || r.shunt()) return std::nullopt;
  const double here_clear = solid_.At(r.pose, r.length, r.width);
  if (here_clear >= s_.deadlock.back_out_near_wall) return std::nullopt;
  const controller::Vec2 axis(std::cos(r.pose.heading), std::sin(r.pose.heading));
  // The way it was going: along its route from where it is.
  double ahead = 1.0;
  if (r.route.size() >= 2) {
    const controller::Pose2 next = PoseAlong(r.route, r.route_s, r.route_progress + 0.5);
    ahead = (next.x - r.pose.x) * axis.x() + (next.y - r.pose.y) * axis.y() >= 0.0 ? 1.0 : -1.0;
  }
  for (const double sign : {-ahead, ahead}) {
    for (const double length : s_.deadlock.back_out_lengths) {
      bool ok = true;
      controller::Pose2 end = r.pose;
      for (int i = 1; ok; ++i) {
        const double d = std::min(0.1 * i, length);
        end = {r.pose.x + sign * d * axis.x(), r.pose.y + sign * d * axis.y(), r.pose.heading};
        ok = solid_.At(end, r.length, r.width) > 0.0;
        if (d >= length) break;
      }
      // Out of the squeeze: clearly farther from the walls where it ends, and clear of robots.
      ok = ok && solid_.At(end, r.length, r.width) >= here_clear + s_.deadlock.back_out_gain;
      if (ok && ClearOfRobots(r, end, s_.deadlock.shunt_robot_clearance)) return end;
    }
  }
  return std::nullopt;
}

void JobManager::Unstick(ManagedRobot& r, const controller::Pose2& to, double now) {
  Event(now, r.id, r.job_id, event::BacksOut{s_.deadlock.stuck_time, Distance(r.pose, to)});
  MoveStraight(r, to, "", r.pose, now);
}

ManagedRobot* JobManager::FirstOnRoute(const ManagedRobot& r) {
  if (r.route.size() < 2) return nullptr;
  const double end = std::min(r.route_s.back(), r.route_progress + s_.deadlock.blocker_lookahead);
  for (double s = r.route_progress; s <= end; s += 0.25) {
    const controller::ConvexPolygon swept =
        controller::ConvexPolygon::Rectangle(PoseAlong(r.route, r.route_s, s), r.length, r.width);
    for (ManagedRobot& o : OthersOnFloor(r.id)) {
      if (Distance(r.pose, o.pose) > s_.deadlock.wait_for_range) continue;
      const controller::DistanceResult d = controller::Distance(
          swept, controller::ConvexPolygon::Rectangle(o.pose, o.length, o.width));
      if (d.overlap || d.distance < s_.deadlock.blocker_clearance) return &o;
    }
  }
  return nullptr;
}

void JobManager::WatchProgress(double now) {
  for (auto& [id, r] : robots_) {
    // A robot on its way to its wait pose that does not get there (a robot stands in its way)
    // stands wherever it stopped: in the 3 m corridor's middle, a cart stood where the bed it
    // waited for had to come out (30 jobs, seed 8). It picks its wait pose again, off the robots
    // standing now.
    if (r.section_wait && !r.pending() && Driving(r.leg()) && r.mode() != RobotMode::kPaused &&
        !r.out_of_service()) {
      const std::optional<RobotView> view = coordinator_.Robot(id);
      const bool on_way =
          view && (view->activity == Activity::kDriving || view->activity == Activity::kTurning ||
                   view->activity == Activity::kNoRoute);
      if (!on_way || Distance(r.pose, r.progress_pose) > s_.deadlock.stuck_distance) {
        r.progress_pose = r.pose;
        r.progress_time = TimeAt(now);
        continue;
      }
      if (now - Seconds(r.progress_time) < s_.deadlock.stuck_time) continue;
      r.progress_pose = r.pose;
      r.progress_time = TimeAt(now);
      if (const std::optional<controller::Pose2> wait = BetterWaitPose(r)) {
        Event(now, id, r.job_id, event::WaitsElsewhere{r.chains[r.chain].passages.front().section});
        Drive(r, *wait, "");
      } else {
        coordinator_.Stop(id);  // waits where it stands
      }
      continue;
    }
    if (!Driving(r.leg()) || r.pending() || r.section_wait || r.mode() == RobotMode::kPaused ||
        r.out_of_service()) {
      r.progress_pose = r.moved_pose = r.pose;
      r.progress_time = r.moved_time = TimeAt(now);
      continue;
    }
    if (Distance(r.pose, r.moved_pose) > s_.deadlock.stuck_distance) {
      r.moved_pose = r.pose;
      r.moved_time = TimeAt(now);
    }
    // Progress: it moved, or turned (a turn in place moves the C.G. by millimetres), but turning
    // alone only for 2 stuck_time: a cart in clean supply swung +-35 degrees in place for the rest
    // of the run, never stuck (greedy, 30 jobs, seed 17).
    const bool turned = std::abs(controller::WrapAngle(r.pose.heading - r.progress_pose.heading)) >
                            s_.deadlock.stuck_turn &&
                        now - Seconds(r.moved_time) < 2.0 * s_.deadlock.stuck_time;
    if (Distance(r.pose, r.progress_pose) > s_.deadlock.stuck_distance || turned) {
      r.progress_pose = r.pose;
      r.progress_time = TimeAt(now);
      continue;
    }
    if (now - Seconds(r.progress_time) < s_.deadlock.stuck_time) continue;
    // Stuck while it has no job (nor a go-to), at a parking or charging place: it stays there, out
    // of the way (an idle bed docking out of charger_01 to back off, and the bed with a patient in
    // front of the alcove, held each other for an hour: 30 jobs, seed 4).
    if (const map::Place* at = StandingAt(r);
        at != nullptr && r.job_id.empty() && !r.go_to &&
        (at->kind == map::PlaceKind::kParking || at->kind == map::PlaceKind::kCharger)) {
      bool free = true;
      for (const auto& [oid, o] : robots_) {
        free = free && (oid == id || (o.destination() != at->name && StandingAt(o) != at));
      }
      if (free) {
        Event(now, id, "", event::StaysOutOfTheWay{at->name});
        coordinator_.Stop(id);
        DropRoute(r);
        r.task = task::Standing{at->name};
        r.progress_pose = r.pose;
        r.progress_time = TimeAt(now);
        continue;
      }
    }
    // Stuck. What does it wait for? The first robot within wait_for_range on the next metres of
    // its route (a bed granted the lobby door stood before the bed in it, and backed off for a
    // cart beside it, the nearest, every 20 s); else the nearest.
    ManagedRobot* blocker = nullptr;
    double nearest = s_.deadlock.wait_for_range;
    for (ManagedRobot& o : OthersOnFloor(id)) {
      const double d = Distance(r.pose, o.pose);
      if (d < nearest) {
        nearest = d;
        blocker = &o;
      }
    }
    ManagedRobot* ahead = FirstOnRoute(r);
    if (ahead != nullptr) blocker = ahead;
    r.progress_pose = r.pose;
    r.progress_time = TimeAt(now);
    // A robot standing idle where it was sent, in the way, moves off (ParkOutOfTheWay): a standing
    // robot cannot back off, and the stuck one found no place to back off to and replanned every
    // 20 s behind a cart at its goal in the main corridor (e2e, invalid messages, session 16).
    if (blocker != nullptr && ParkOutOfTheWay(*blocker, id, now)) continue;
    // Against a wall (the guard holds it) with no robot in its way: the wall holds it, not the
    // robot nearest, and a replan from there begins with the same squeeze (a bed leaving room_11
    // turned early and stood in the door for an hour, replanned every 20 s; a bed turning into
    // room_08 stood on the door's jamb for an hour, a cart waiting in the charger alcove behind
    // it "the robot it waited for"). It first backs straight out, away from the way it was
    // going, then replans.
    if (ahead == nullptr) {
      if (const std::optional<controller::Pose2> out = BackOut(r)) {
        Unstick(r, *out, now);
        continue;
      }
    }
    if (blocker == nullptr) {
      Event(now, id, r.job_id, event::StuckAlone{s_.deadlock.stuck_time});
      Replan(r, now);
      continue;
    }
    // A wait-for edge r -> blocker. The one of the two whose job matters less backs off; a
    // blocker that is standing (waiting at a place, idle, charging) cannot back off itself.
    auto weight = [&](const ManagedRobot& x) {
      if (x.job_id.empty()) return 0.0;
      auto it = jobs_.find(x.job_id);
      if (it == jobs_.end() || IsFinal(it->second.state)) return 0.5;
      return Weight(it->second);
    };
    ManagedRobot* yielder = &r;
    // A blocker waiting for a place, or for a section r does not hold, is waiting already: r
    // yields. A robot whose back-off got it nowhere (stuck again in it) hands the yield to the
    // other: the same robot was sent to the same refuge every 20 s for an hour while the other
    // stood in its way (30 jobs, seed 1). So does a blocker still standing where it was sent
    // back from for r: r's own watch, firing first, sent a bed back again every 20 s for an hour
    // (seed 1, the lobby door), and the bed's own watch never came.
    const bool can_yield = Driving(blocker->leg()) && !blocker->pending() &&
                           !blocker->section_wait && blocker->mode() != RobotMode::kPaused;
    const bool r_back_off_failed = r.leg() == Leg::kBackOff && blocker->leg() != Leg::kBackOff;
    const bool blocker_back_off_failed =
        blocker->leg() == Leg::kBackOff && blocker->yield_for == r.id &&
        Distance(blocker->pose, blocker->yield_pose) < s_.deadlock.stuck_distance;
    if (!blocker_back_off_failed && can_yield &&
        (weight(*blocker) < weight(r) || r_back_off_failed)) {
      yielder = blocker;
    }
    // A blocker waiting for a section that r holds or stands in is in the way of the robot it waits
    // for: it makes way, whatever its job (it holds nothing to give up; r yielding would still
    // stand in the section). A cart waiting at the cross corridor's mouth held a bed coming up it
    // for ten minutes, the bed backing off to the same charger behind the cart every 20 s.
    if (blocker->section_wait && !blocker->pending() && Driving(blocker->leg()) &&
        blocker->mode() != RobotMode::kPaused && WaitsFor(*blocker, r.id)) {
      yielder = blocker;
    }
    // r holds a chain it has not entered, and a robot waiting for that chain stands between r and
    // its entry: r lets it go first (it gives up its grant and asks again; the other is granted
    // its chain whoever waits ahead). A bed with its patient, granted the main corridor's parking
    // junctions, stood behind two carts waiting for them, the carts backing off every 20 s for
    // an hour to a parking place beyond the junctions (30 jobs, seed 8). Not back to a robot that
    // let r go first: two carts in soiled utility, each in the other's way out, handed the chain
    // to and fro every 20 s for an hour (one-lane main corridor, seed 8); the waiter makes way
    // instead (below).
    if (r.chain_asked && r.chain < r.chains.size() && reservations_.Granted(r.id) &&
        !reservations_.Claimed(r.id).empty() && r.sections_entered.empty() &&
        !InsideChain(r, r.chain) && blocker->section_wait && !blocker->pending() &&
        WaitsFor(*blocker, r.id) && blocker->let_first != r.id) {
      reservations_.ReleaseAll(r.id);
      r.chain_asked = false;
      if (reservations_.GrantFirst(blocker->id)) {
        r.let_first = blocker->id;
        ++deadlocks_resolved_;
        Event(now, id, r.job_id,
              event::LetsGoFirst{blocker->id, SectionsOf(r.chains[r.chain].passages)});
        continue;
      }
    }
    // A blocker that waits (for a section or a place) and stands in r's way makes way where a
    // straight move takes it off r's way: it makes no progress where it stands anyway. A cart
    // waiting for the junction before parking_01 held the bed docking out of it for an hour, the
    // bed "backing off" every 20 s from inside the alcove (30 jobs, seed 5).
    const bool blocker_waits = (blocker->section_wait || blocker->pending()) &&
                               Driving(blocker->leg()) && blocker->mode() != RobotMode::kPaused;
    if (yielder == &r && blocker_waits && !blocker_back_off_failed) {
      ManagedRobot& w = *blocker;
      const std::optional<controller::Pose2> to = ShuntFor(w, r);
      if (to) {
        ++deadlocks_resolved_;
        w.yield_for = r.id;
        w.yield_pose = w.pose;
        Shunt(w, r, *to, now);
        continue;
      }
      // No straight move does: a robot waiting for a chain picks its wait pose again, now off r's
      // way too (its pose was picked before r drove here), and goes there when one is clear.
      const std::optional<controller::Pose2> wait =
          w.section_wait && !w.pending() ? BetterWaitPose(w) : std::nullopt;
      if (wait) {
        ++deadlocks_resolved_;
        Event(now, w.id, w.job_id,
              event::WaitsOffItsWay{r.id, w.chains[w.chain].passages.front().section});
        Drive(w, *wait, "");
        continue;
      }
    }
    if (yielder == &r && blocker_back_off_failed) {
      // r takes its turn: the blocker goes back to what it was doing.
      const Errand then = blocker->back_off()->then;
      Event(now, blocker->id, blocker->job_id,
            event::ResumesWhile{then.leg, then.place, r.id, event::ResumesWhile::Other::kYields});
      SendRobot(*blocker, then.leg, then.place, now);
    }
    const ManagedRobot& other = yielder == &r ? *blocker : r;
    yielder->yield_for = other.id;
    yielder->yield_pose = yielder->pose;
    // Make way by a straight move where one does (no turn, which the other may stand in the way
    // of: beds sent to a parking place behind them stood for an hour, each in the other's sweep).
    if (const std::optional<controller::Pose2> to = ShuntFor(*yielder, other)) {
      ++deadlocks_resolved_;
      Shunt(*yielder, other, *to, now);
      if (yielder != &r && r.leg() == Leg::kBackOff) {
        const Errand then = r.back_off()->then;
        Event(now, r.id, r.job_id,
              event::ResumesWhile{then.leg, then.place, yielder->id,
                                  event::ResumesWhile::Other::kMakesWay});
        SendRobot(r, then.leg, then.place, now);
      }
      continue;
    }
    // Back off to the nearest free parking-like place at least 4 m from the other robot.
    std::optional<std::string> refuge;
    double best = kInf;
    for (const map::Place& p : facility_.places) {
      if (p.kind != map::PlaceKind::kParking && p.kind != map::PlaceKind::kCharger) continue;
      if (ClaimedByOthers(yielder->id, p) || Distance(p.pose, other.pose) < 4.0) continue;
      // Nor one that lies beyond a narrow section (its approach in one: parking_02 off the main
      // corridor's parking junction): the robot would wait for that section on its way there,
      // where it stands (30 jobs, seed 8, with those junctions).
      std::vector<controller::Pose2> line{yielder->pose};
      if (p.approach) line.push_back({p.approach->x(), p.approach->y(), p.pose.heading});
      line.push_back(p.pose);
      if (!Passages(reservations_.sections(), line).empty()) continue;
      // Away from the other, not past it: a bed backing off to the parking place behind the bed
      // it faced in the lobby door was sent there every 20 s for an hour, and a bed sent to a
      // charger past the bed it faced tried again every 20 s for 80 minutes (30 jobs, seed 6).
      // None on the other's side of it, nor the one it is stuck backing off to already.
      if (yielder->leg() == Leg::kBackOff && yielder->destination() == p.name) continue;
      const double toward = (p.pose.x - yielder->pose.x) * (other.pose.x - yielder->pose.x) +
                            (p.pose.y - yielder->pose.y) * (other.pose.y - yielder->pose.y);
      if (toward > 0.0) continue;
      const double d = Distance(p.pose, yielder->pose);
      if (d < best) {
        best = d;
        refuge = p.name;
      }
    }
    ++deadlocks_resolved_;
    if (!refuge) {
      // The yielder can go nowhere: the other makes way instead where a straight move does (two
      // carts met in soiled utility, the one to yield hemmed in by the walls; it "replanned"
      // every 20 s for the rest of the run while the other could have pulled over: greedy,
      // one-lane main corridor, seed 12).
      ManagedRobot& o = yielder == &r ? *blocker : r;
      if (Driving(o.leg()) && !o.pending() && o.mode() != RobotMode::kPaused) {
        if (const std::optional<controller::Pose2> to = ShuntFor(o, *yielder)) {
          o.yield_for = yielder->id;
          o.yield_pose = o.pose;
          Shunt(o, *yielder, *to, now);
          continue;
        }
      }
      Event(now, yielder->id, yielder->job_id, event::NoPlaceToBackOff{other.id});
      Replan(*yielder, now);
      continue;
    }
    Event(now, yielder->id, yielder->job_id, event::BacksOffTo{other.id, *refuge});
    // A back-off to the refuge goes back to what the yielder does now (or to what it did before
    // a back-off it is on already).
    SendRobot(*yielder, Leg::kBackOff, *refuge, now);
    yielder->progress_time = TimeAt(now);
    if (yielder != &r && r.leg() == Leg::kBackOff) {
      // The other backs off now: r goes back to what it was doing.
      const Errand then = r.back_off()->then;
      Event(now, r.id, r.job_id,
            event::ResumesWhile{then.leg, then.place, yielder->id,
                                event::ResumesWhile::Other::kBacksOff});
      SendRobot(r, then.leg, then.place, now);
    }
  }
}

}  // namespace wardfleet::fleet
