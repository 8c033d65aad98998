#include "wardfleet/fleet/job_manager.hpp"

// The job manager as a client of the narrow sections' reservations (sections.hpp;
// docs/lifecycle.md, "Narrow sections"): a robot's route as chains of sections, asking for the
// next chain, where it waits when refused, and giving up what it has left.

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "job_manager_detail.hpp"
#include "wardfleet/controller/checks.hpp"

namespace wardfleet::fleet {

using namespace job_detail;

void SectionUseSettings::Validate() const {
  constexpr const char* kOwner = "SectionUseSettings";
  controller::RequirePositive(kOwner, "lookahead", lookahead);
  controller::RequirePositive(kOwner, "wait_clearance", wait_clearance);
  controller::RequirePositive(kOwner, "mouth_depth", mouth_depth);
  controller::RequirePositive(kOwner, "wait_sweep_clearance", wait_sweep_clearance);
  controller::RequirePositive(kOwner, "wait_sweep_range", wait_sweep_range);
  if (wait_offsets.empty()) {
    throw std::invalid_argument("SectionUseSettings.wait_offsets is empty: expected one or more");
  }
  controller::RequireEachIn(kOwner, "wait_offsets", wait_offsets, -10.0, 10.0);
  controller::RequirePositive(kOwner, "wait_repick_gain", wait_repick_gain);
  controller::RequirePositive(kOwner, "opening_depth", opening_depth);
}

void JobManager::DropRoute(ManagedRobot& r, bool keep_inside) {
  r.route.clear();
  r.route_s.clear();
  r.chains.clear();
  r.chain = 0;
  r.chain_asked = false;
  r.route_index = 0;
  r.route_progress = 0.0;
  r.section_wait = false;
  std::vector<Passage> keep;
  if (keep_inside && reservations_.Granted(r.id)) {
    for (const Passage& p : reservations_.Claimed(r.id)) {
      const NarrowSection* n = reservations_.Find(p.section);
      if (n != nullptr && map::PolygonContains(n->polygon, {r.pose.x, r.pose.y})) keep.push_back(p);
    }
  }
  if (keep.empty() || !reservations_.Retain(r.id, keep)) {
    reservations_.ReleaseAll(r.id);
    r.sections_entered.clear();
  }
}

void JobManager::FollowRoute(ManagedRobot& r, const std::vector<controller::Pose2>& poses,
                             double now) {
  if (const std::optional<RobotView> view = coordinator_.Robot(r.id)) {
    r.routes_seen = view->routes_planned;
  }
  if (poses.empty()) {
    // No route (yet): it holds still, keeping only a section it stands in.
    DropRoute(r, /*keep_inside=*/true);
    return;
  }
  r.section_wait = false;
  r.route = poses;
  r.route_s.assign(poses.size(), 0.0);
  for (std::size_t i = 1; i < poses.size(); ++i) {
    r.route_s[i] = r.route_s[i - 1] + Distance(poses[i], poses[i - 1]);
  }
  r.route_index = 0;
  r.route_progress = 0.0;
  r.route_pose = r.pose;
  r.chains = reservations_.sections().empty()
                 ? std::vector<SectionChain>{}
                 : Chains(reservations_.sections(), poses,
                          Passages(reservations_.sections(), poses), r.length);
  r.chain = 0;
  r.chain_asked = false;
  // What it held or waited for on its last route: a grant is kept when the new route's first chain
  // is due and needs nothing more (a replan, or the send after the grant came), else given up; a
  // request still waiting is asked again with the rank it had, so it keeps its place in the queue.
  std::optional<double> rank;
  if (!reservations_.Claimed(r.id).empty()) {
    if (reservations_.Granted(r.id) && !r.chains.empty() && ChainDue(r, 0) &&
        reservations_.Retain(r.id, r.chains.front().passages)) {
      r.chain_asked = true;
      std::set<std::string> entered;
      for (const Passage& p : r.chains.front().passages) {
        if (r.sections_entered.count(p.section) > 0) entered.insert(p.section);
      }
      r.sections_entered = std::move(entered);
      return;
    }
    if (!reservations_.Granted(r.id)) rank = r.chain_rank;
    reservations_.ReleaseAll(r.id);
  }
  r.sections_entered.clear();
  AskForChain(r, now, rank);
}

bool JobManager::InsideChain(const ManagedRobot& r, std::size_t chain) const {
  const SectionChain& c = r.chains[chain];
  if (r.route_progress > c.entry_s - 0.5) return true;  // at or past its entry
  for (const Passage& p : c.passages) {
    const NarrowSection* n = reservations_.Find(p.section);
    if (n != nullptr && map::PolygonContains(n->polygon, {r.pose.x, r.pose.y})) return true;
  }
  return false;
}

bool JobManager::ChainDue(const ManagedRobot& r, std::size_t chain) const {
  return r.route_progress >= r.chains[chain].entry_s - s_.section_use.lookahead ||
         InsideChain(r, chain);
}

void JobManager::AskForChain(ManagedRobot& r, double now, std::optional<double> rank) {
  if (r.chain_asked || r.chain >= r.chains.size() || !ChainDue(r, r.chain)) return;
  // One chain at a time: the next only once every section of the last is released.
  if (!reservations_.Claimed(r.id).empty()) return;
  const SectionChain& c = r.chains[r.chain];
  // A robot already inside a section of the chain cannot wait outside it: it goes first.
  r.chain_rank = InsideChain(r, r.chain)       ? kInsideRank
                 : rank && *rank > kInsideRank ? *rank
                                               : Rank(r, now);
  r.chain_asked = true;
  if (reservations_.Request(r.id, r.width, r.chain_rank, c.passages)) {
    Event(now, r.id, r.job_id,
          event::Reserves{SectionsOf(c.passages), c.entry_s - r.route_progress});
    return;
  }
  // Not granted: it waits on or beside its route before the chain's entry, its half length and
  // 0.6 m short of it or more: its centre outside every section, its footprint clear of the
  // chain's sections and their mouths (KeepOutArea) and off the way of the robots it waits for
  // (WaitPose); or where it stands.
  const std::optional<controller::Pose2> wait = ChainWaitPose(r);
  r.section_wait = true;
  const std::string by = reservations_.BlockedBy(r.id);
  Event(now, r.id, r.job_id,
        event::WaitsForSection{c.passages.front().section, by, wait.has_value()});
  if (wait) {
    Drive(r, *wait, "");
  } else {
    coordinator_.Stop(r.id);
  }
}

std::optional<controller::Pose2> JobManager::ChainWaitPose(const ManagedRobot& r,
                                                           double* sweep_clearance) const {
  if (r.chain >= r.chains.size()) return std::nullopt;
  const SectionChain& c = r.chains[r.chain];
  std::vector<controller::ConvexPolygon> keep_out;
  for (const Passage& p : c.passages) {
    if (const NarrowSection* n = reservations_.Find(p.section))
      keep_out.push_back(KeepOutArea(*n, s_.section_use.mouth_depth));
  }
  // And every corridor's mouth and junction near it, not only the chain's: a bed that had just
  // come out of the middle cross corridor waited mid-turn in its mouth, across the main corridor,
  // for the junctions ahead (30 jobs, seed 8).
  for (const NarrowSection& n : reservations_.sections()) {
    if (n.door) continue;
    bool near = false;
    for (const controller::Vec2& v : n.polygon) {
      near =
          near || std::hypot(v.x() - r.pose.x, v.y() - r.pose.y) < s_.section_use.wait_sweep_range;
    }
    if (near) keep_out.push_back(KeepOutArea(n, s_.section_use.mouth_depth));
  }
  const double stop_s = c.entry_s - (0.5 * r.length + kSectionClearance);
  return WaitPose(r, c, keep_out, stop_s, sweep_clearance);
}

std::vector<controller::ConvexPolygon> JobManager::WaitSweep(const ManagedRobot& r,
                                                             const SectionChain& chain) const {
  // What it must keep off: the rest of the route, where it comes within
  // section_use.wait_sweep_range, of every other robot that holds or asks for a section of the
  // chain, however far it is now (a cart waiting in clean supply for its door stood right where the
  // cart coming in through it, 40 m away when the pose was picked, had to go: one-lane main
  // corridor, seed 18), and of every other robot within section_use.wait_sweep_range that drives
  // by; and the footprint of every other robot within that range that stands (waiting for a section
  // or a place, at a place, idle). A wait pose on a route makes its robot stop for the waiter (a
  // cart waiting at the cross corridor's mouth for the cart coming up it, which had to turn out
  // past it; a bed waiting before the lobby door for the bed coming out); two waiters side by side
  // in the 3 m corridor closed it to the bed coming out of the junction they waited for (30 jobs,
  // seed 5).
  std::vector<controller::ConvexPolygon> sweep;
  for (const ManagedRobot& o : OthersOnFloor(r.id)) {
    const bool near = Distance(o.pose, r.pose) <= s_.section_use.wait_sweep_range;
    const bool stands = !Driving(o.leg()) || o.pending() || o.section_wait || o.route.size() < 2;
    if (stands) {
      if (near) sweep.push_back(controller::ConvexPolygon::Rectangle(o.pose, o.length, o.width));
      continue;
    }
    bool claims = false;
    for (const Passage& mine : chain.passages) {
      for (const Passage& theirs : reservations_.Claimed(o.id)) {
        claims = claims || theirs.section == mine.section;
      }
    }
    if (!near && !claims) continue;
    for (double s = o.route_progress; s <= o.route_s.back(); s += 0.5) {
      const controller::Pose2 q = PoseAlong(o.route, o.route_s, s);
      if (Distance(q, r.pose) > s_.section_use.wait_sweep_range)
        continue;  // where it could meet the waiter
      sweep.push_back(controller::ConvexPolygon::Rectangle(q, o.length, o.width));
    }
  }
  return sweep;
}

std::optional<controller::Pose2> JobManager::BetterWaitPose(const ManagedRobot& r) const {
  if (r.chain >= r.chains.size()) return std::nullopt;
  double clearance = 0.0;
  const std::optional<controller::Pose2> wait = ChainWaitPose(r, &clearance);
  if (!wait || Distance(*wait, r.pose) <= s_.deadlock.stuck_distance) return std::nullopt;
  const double here =
      ClearanceTo(controller::ConvexPolygon::Rectangle(r.pose, r.length, r.width),
                  WaitSweep(r, r.chains[r.chain]), s_.section_use.wait_sweep_clearance);
  if (clearance < here + s_.section_use.wait_repick_gain) return std::nullopt;
  return wait;
}

std::optional<controller::Pose2> JobManager::WaitPose(
    const ManagedRobot& r, const SectionChain& chain,
    const std::vector<controller::ConvexPolygon>& keep_out, double stop_s,
    double* sweep_clearance) const {
  const std::vector<controller::ConvexPolygon> sweep = WaitSweep(r, chain);
  // Candidates on its route from stop_s back towards it, on the route or beside it, each with its
  // centre outside every section, its footprint section_use.wait_clearance clear of the chain's
  // keep-out areas and of the walls. The best: clear of the above by
  // section_use.wait_sweep_clearance, nearest the entry and to its right (the side the traffic
  // rules keep to: 1 m farther back counts as much as 1 m farther right, so that a wide corridor
  // keeps a lane free beside it); when none is clear, the one farthest from the above.
  std::optional<controller::Pose2> best;
  double best_cost = kInf, best_clearance = 0.0;
  const double rightmost =
      *std::min_element(s_.section_use.wait_offsets.begin(), s_.section_use.wait_offsets.end());
  for (double s = stop_s; s > r.route_progress + 0.5; s -= 0.25) {
    if (stop_s - s > best_cost) break;  // farther back cannot beat what was found
    const controller::Pose2 q = PoseAlong(r.route, r.route_s, s);
    for (const double offset : s_.section_use.wait_offsets) {
      const controller::Pose2 p{q.x - offset * std::sin(q.heading),
                                q.y + offset * std::cos(q.heading), q.heading};
      bool ok = true;
      for (const NarrowSection& n : reservations_.sections()) {
        ok = ok && !map::PolygonContains(n.polygon, {p.x, p.y});
      }
      if (!ok) continue;
      const controller::ConvexPolygon footprint =
          controller::ConvexPolygon::Rectangle(p, r.length, r.width);
      for (const controller::ConvexPolygon& area : keep_out) {
        const controller::DistanceResult d = controller::Distance(footprint, area);
        ok = ok && !d.overlap && d.distance >= s_.section_use.wait_clearance;
      }
      if (!ok || (offset != 0.0 && solid_.At(p, r.length, r.width) < s_.section_use.wait_clearance))
        continue;
      const double clearance = ClearanceTo(footprint, sweep, s_.section_use.wait_sweep_clearance);
      const double cost = clearance >= s_.section_use.wait_sweep_clearance
                              ? (stop_s - s) + (offset - rightmost)
                              : 1000.0 - 100.0 * clearance + (stop_s - s) + (offset - rightmost);
      if (cost < best_cost) {
        best_cost = cost;
        best = p;
        best_clearance = clearance;
      }
    }
  }
  if (sweep_clearance != nullptr) *sweep_clearance = best ? best_clearance : 0.0;
  return best;
}

void JobManager::TrackProgress(ManagedRobot& r) {
  if (r.route.size() < 2) return;
  // Searched forward from the last progress only, over a window a little longer than the robot
  // moved since (so a route that passes the same spot twice is followed the right way round);
  // the whole rest of the route when that finds nothing near. A robot farther than 2 m from its
  // route keeps its progress: the coordinator replans it (replan_offset), and the new route is
  // taken up then.
  const double moved = Distance(r.pose, r.route_pose);
  r.route_pose = r.pose;
  auto nearest = [&](double window, std::size_t& index, double& s) {
    double best = kInf;
    for (std::size_t i = r.route_index; i + 1 < r.route.size(); ++i) {
      if (r.route_s[i] > r.route_progress + window) break;
      const controller::Pose2& a = r.route[i];
      const controller::Pose2& b = r.route[i + 1];
      const double len = r.route_s[i + 1] - r.route_s[i];
      double t = 0.0;
      if (len > 1e-9) {
        t = ((r.pose.x - a.x) * (b.x - a.x) + (r.pose.y - a.y) * (b.y - a.y)) / (len * len);
        t = std::clamp(t, 0.0, 1.0);
      }
      double at = r.route_s[i] + t * len;
      if (at < r.route_progress) {  // never back along the route
        at = r.route_progress;
        t = len > 1e-9 ? (at - r.route_s[i]) / len : 0.0;
      }
      const double d =
          std::hypot(a.x + t * (b.x - a.x) - r.pose.x, a.y + t * (b.y - a.y) - r.pose.y);
      if (d < best) {
        best = d;
        index = i;
        s = at;
      }
    }
    return best;
  };
  std::size_t index = r.route_index;
  double s = r.route_progress;
  if (nearest(2.0 * moved + 1.0, index, s) > 2.0 && nearest(kInf, index, s) > 2.0) return;
  r.route_index = index;
  r.route_progress = s;
}

void JobManager::ReleaseLeft(ManagedRobot& r) {
  const std::vector<Passage> held = reservations_.Claimed(r.id);
  if (held.empty() || !reservations_.Granted(r.id)) return;
  for (const Passage& p : held) {
    const NarrowSection* n = reservations_.Find(p.section);
    if (n != nullptr && map::PolygonContains(n->polygon, {r.pose.x, r.pose.y})) {
      r.sections_entered.insert(p.section);
      continue;
    }
    const bool entered = r.sections_entered.count(p.section) > 0;
    // Left for good: out of it after being inside, near the end of its passage (a route that
    // leaves a section and comes back into it keeps it), or well past its end along the route
    // even if its centre never was inside (its rear is out too). A corridor's segment is given up
    // only once the whole footprint is out: the next segment is no wall between it and a robot
    // granted the one behind.
    bool left = r.route.empty() ? entered
                                : (entered && r.route_progress >= p.exit_s - 1.0) ||
                                      r.route_progress > p.exit_s + 0.5 * r.length + 0.5;
    if (left && n != nullptr && n->segment > 0) {
      const controller::DistanceResult d =
          controller::Distance(controller::ConvexPolygon::Rectangle(r.pose, r.length, r.width),
                               controller::ConvexPolygon::FromVertices(n->polygon));
      left = !d.overlap && d.distance >= s_.section_use.wait_clearance;
    }
    if (left) {
      reservations_.Release(r.id, p.section);
      r.sections_entered.erase(p.section);
    }
  }
  if (reservations_.Claimed(r.id).empty() && r.chain_asked) {
    r.chain_asked = false;  // the chain is done: the next is asked for when it is due
    ++r.chain;
  }
}

void JobManager::WatchSections(double now) {
  // Where every robot stands, whatever its mode: a section is granted to nobody else while a robot
  // that does not hold it stands in it (a bed sent back down the side corridor was granted the
  // segment the bed behind it stood in, and both stood for the rest of the run).
  if (section_shapes_.size() != reservations_.sections().size()) {
    // A door's section reaches 1.5 m either side, across half the 3 m main corridor: a robot
    // driving or waiting along the corridor in front of a door is not in it. Only its opening
    // counts (0.3 m either side of the wall).
    section_shapes_.clear();
    for (const NarrowSection& n : reservations_.sections()) {
      if (!n.door) {
        section_shapes_.push_back(controller::ConvexPolygon::FromVertices(n.polygon));
        continue;
      }
      const controller::Vec2 along(-n.axis.y(), n.axis.x());
      const controller::Vec2 a = 0.5 * n.width * along, d = s_.section_use.opening_depth * n.axis;
      const std::vector<controller::Vec2> opening{n.center - a - d, n.center + a - d,
                                                  n.center + a + d, n.center - a + d};
      section_shapes_.push_back(controller::ConvexPolygon::FromVertices(opening));
    }
  }
  for (const auto& [id, r] : robots_) {
    std::vector<std::string> in;
    const controller::ConvexPolygon footprint =
        controller::ConvexPolygon::Rectangle(r.pose, r.length, r.width);
    const double reach = 0.5 * std::hypot(r.length, r.width);
    for (std::size_t i = 0; i < section_shapes_.size() && r.on_floor(); ++i) {
      const NarrowSection& n = reservations_.sections()[i];
      bool near = false;
      for (std::size_t k = 0; k < n.polygon.size() && !near; ++k) {
        const controller::Vec2& a = n.polygon[k];
        const controller::Vec2& b = n.polygon[(k + 1) % n.polygon.size()];
        near = controller::PointSegmentDistance({r.pose.x, r.pose.y}, {a, b}) < reach;
      }
      near = near || map::PolygonContains(n.polygon, {r.pose.x, r.pose.y});
      if (near && controller::Distance(footprint, section_shapes_[i]).overlap) in.push_back(n.name);
    }
    reservations_.SetOccupied(id, r.width, std::move(in), r.out_of_service());
  }
  for (auto& [id, r] : robots_) {
    if (r.out_of_service()) continue;
    const bool on_leg = Driving(r.leg()) && !r.pending() && r.mode() != RobotMode::kPaused;
    if (on_leg && !r.section_wait) {
      // A route the coordinator planned on its own (the robot strayed from its route, or a
      // failed plan came through on a retry): the chains follow the new route.
      const std::optional<RobotView> view = coordinator_.Robot(id);
      if (view && view->routes_planned != r.routes_seen) {
        std::vector<controller::Pose2> poses;
        if (const planner::Trajectory* ref = coordinator_.Reference(id)) {
          for (const controller::ReferencePoint& q : ref->points) {
            if (poses.empty() || std::hypot(q.x - poses.back().x, q.y - poses.back().y) > 0.05 ||
                std::abs(controller::WrapAngle(q.heading - poses.back().heading)) > 0.05) {
              poses.push_back({q.x, q.y, q.heading});
            }
          }
        }
        Event(now, id, r.job_id, event::FollowsNewRoute{});
        FollowRoute(r, poses, now);
      }
    }
    TrackProgress(r);
    ReleaseLeft(r);
    if (on_leg) AskForChain(r, now);
  }
  // Every waiting robot granted since it asked: here, or in another robot's Request (which grants
  // what it can too: a cart granted that way stood waiting for the rest of the run, holding what
  // it had been granted).
  reservations_.GrantWaiting();
  BreakWaitCycles(now);
  ParkIdleKeepers(now);
  for (auto& [id, r] : robots_) {
    if (!r.section_wait || reservations_.Claimed(id).empty() || !reservations_.Granted(id))
      continue;
    r.section_wait = false;
    if (r.mode() == RobotMode::kPaused || r.out_of_service() || r.destination().empty()) continue;
    std::vector<std::string> names = SectionsOf(reservations_.Claimed(id));
    const planner::Route route =
        Drive(r, map::RequirePlace(facility_, r.destination()).pose, r.destination());
    Event(now, id, r.job_id, event::Granted{std::move(names), r.destination()});
    FollowRoute(r, route.ok() ? route.poses : std::vector<controller::Pose2>{}, now);
    r.progress_pose = r.pose;
    r.progress_time = TimeAt(now);
  }
}

}  // namespace wardfleet::fleet
