#include "wardfleet/fleet/traffic.hpp"

// SectionTraffic (traffic.hpp): the narrow sections' reservations (sections.hpp) with each robot
// as their client (docs/lifecycle.md, "Narrow sections"): a robot's route as chains of sections,
// asking for the next chain, where it waits when refused, and giving up what it has left.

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

SectionTraffic::SectionTraffic(FleetOps& ops, std::vector<NarrowSection> sections,
                               const SectionSettings& section_settings,
                               const SectionUseSettings& settings)
    : ops_(ops), reservations_(std::move(sections), section_settings), s_(settings) {}

const SectionTraffic::Use& SectionTraffic::use(const std::string& id) const {
  static const Use kNone;
  const auto it = uses_.find(id);
  return it == uses_.end() ? kNone : it->second;
}

SectionTraffic::Use& SectionTraffic::UseOf(const std::string& id) { return uses_[id]; }

void SectionTraffic::Add(const ManagedRobot& r) { uses_.emplace(r.id, Use{}); }

void SectionTraffic::NewLeg(const std::string& id) { UseOf(id).let_first.clear(); }

bool SectionTraffic::Waiting(const std::string& id) const { return use(id).waiting; }

std::string SectionTraffic::KeptOutBy(const std::string& id) const {
  return reservations_.BlockedBy(id);
}

std::string SectionTraffic::KeptOutAt(const std::string& id) const {
  return reservations_.BlockedAt(id);
}

double SectionTraffic::WaitRank(const std::string& id) const { return use(id).rank; }

std::string SectionTraffic::NextArea(const std::string& id) const {
  const Use& u = use(id);
  return u.chain < u.chains.size() ? u.chains[u.chain].passages.front().section : std::string{};
}

bool SectionTraffic::MayLeaveRoute(const std::string& id) const {
  // Not while it is inside a narrow section it holds (a move would leave it unannounced), nor
  // while it holds a chain granted while it waited. A chain it holds but has not entered it gives
  // up (Follow) and asks for again when it resumes; a robot waiting for a chain holds nothing of
  // it.
  const Use& u = use(id);
  if (!u.entered.empty()) return false;
  return !(u.waiting && reservations_.Granted(id) && !reservations_.Claimed(id).empty());
}

bool SectionTraffic::MayTurnBack(const std::string& id) const {
  for (const std::string& section : use(id).entered) {
    for (const std::string& h : reservations_.Holders(section)) {
      if (h != id) return false;
    }
  }
  return true;
}

bool SectionTraffic::GoFirst(const std::string& id) { return reservations_.GrantFirst(id); }

void SectionTraffic::GiveUp(const std::string& id) { reservations_.ReleaseAll(id); }

std::optional<std::vector<std::string>> SectionTraffic::LetGoFirst(const ManagedRobot& holder,
                                                                   const ManagedRobot& waiter) {
  Use& h = UseOf(holder.id);
  if (!(h.asked && h.chain < h.chains.size() && reservations_.Granted(holder.id) &&
        !reservations_.Claimed(holder.id).empty() && h.entered.empty() &&
        !InsideChain(holder, h.chain) && use(waiter.id).waiting && WaitsFor(waiter.id, holder.id) &&
        use(waiter.id).let_first != holder.id)) {
    return std::nullopt;
  }
  reservations_.ReleaseAll(holder.id);
  h.asked = false;
  if (!reservations_.GrantFirst(waiter.id)) return std::nullopt;
  h.let_first = waiter.id;
  return SectionsOf(h.chains[h.chain].passages);
}

bool SectionTraffic::WaitsFor(const std::string& waiter, const std::string& holder) const {
  if (!use(waiter).waiting || reservations_.Granted(waiter)) return false;
  if (reservations_.BlockedBy(waiter) == holder) return true;
  for (const Passage& p : reservations_.Claimed(waiter)) {
    for (const std::string& h : reservations_.Holders(p.section)) {
      if (h == holder) return true;
    }
  }
  return false;
}

void SectionTraffic::Drop(const ManagedRobot& r, bool keep_inside) {
  Use& u = UseOf(r.id);
  u.chains.clear();
  u.chain = 0;
  u.asked = false;
  u.waiting = false;
  std::vector<Passage> keep;
  if (keep_inside && reservations_.Granted(r.id)) {
    for (const Passage& p : reservations_.Claimed(r.id)) {
      const NarrowSection* n = reservations_.Find(p.section);
      if (n != nullptr && map::PolygonContains(n->polygon, {r.pose.x, r.pose.y})) keep.push_back(p);
    }
  }
  if (keep.empty() || !reservations_.Retain(r.id, keep)) {
    reservations_.ReleaseAll(r.id);
    u.entered.clear();
  }
}

void SectionTraffic::Follow(const ManagedRobot& r, Time now) {
  Use& u = UseOf(r.id);
  u.waiting = false;
  u.chains = reservations_.sections().empty()
                 ? std::vector<SectionChain>{}
                 : Chains(reservations_.sections(), r.route,
                          Passages(reservations_.sections(), r.route), r.length);
  u.chain = 0;
  u.asked = false;
  // What it held or waited for on its last route: a grant is kept when the new route's first chain
  // is due and needs nothing more (a replan, or the send after the grant came), else given up; a
  // request still waiting is asked again with the rank it had, so it keeps its place in the queue.
  std::optional<double> rank;
  if (!reservations_.Claimed(r.id).empty()) {
    if (reservations_.Granted(r.id) && !u.chains.empty() && ChainDue(r, 0) &&
        reservations_.Retain(r.id, u.chains.front().passages)) {
      u.asked = true;
      std::set<std::string> entered;
      for (const Passage& p : u.chains.front().passages) {
        if (u.entered.count(p.section) > 0) entered.insert(p.section);
      }
      u.entered = std::move(entered);
      return;
    }
    if (!reservations_.Granted(r.id)) rank = u.rank;
    reservations_.ReleaseAll(r.id);
  }
  u.entered.clear();
  AskForChain(r, now, rank);
}

bool SectionTraffic::InsideChain(const ManagedRobot& r, std::size_t chain) const {
  const SectionChain& c = use(r.id).chains[chain];
  if (r.route_progress > c.entry_s - 0.5) return true;  // at or past its entry
  for (const Passage& p : c.passages) {
    const NarrowSection* n = reservations_.Find(p.section);
    if (n != nullptr && map::PolygonContains(n->polygon, {r.pose.x, r.pose.y})) return true;
  }
  return false;
}

bool SectionTraffic::ChainDue(const ManagedRobot& r, std::size_t chain) const {
  return r.route_progress >= use(r.id).chains[chain].entry_s - s_.lookahead ||
         InsideChain(r, chain);
}

void SectionTraffic::AskForChain(const ManagedRobot& r, Time now, std::optional<double> rank) {
  Use& u = UseOf(r.id);
  if (u.asked || u.chain >= u.chains.size() || !ChainDue(r, u.chain)) return;
  // One chain at a time: the next only once every section of the last is released.
  if (!reservations_.Claimed(r.id).empty()) return;
  const SectionChain& c = u.chains[u.chain];
  // A robot already inside a section of the chain cannot wait outside it: it goes first.
  u.rank = InsideChain(r, u.chain)       ? kInsideRank
           : rank && *rank > kInsideRank ? *rank
                                         : ops_.Rank(r, now);
  u.asked = true;
  if (reservations_.Request(r.id, r.width, u.rank, c.passages)) {
    ops_.Event(now, r.id, r.job_id,
               event::Reserves{SectionsOf(c.passages), c.entry_s - r.route_progress});
    return;
  }
  // Not granted: it waits on or beside its route before the chain's entry, its half length and
  // 0.6 m short of it or more: its centre outside every section, its footprint clear of the
  // chain's sections and their mouths (KeepOutArea) and off the way of the robots it waits for
  // (WaitPose); or where it stands.
  const std::optional<controller::Pose2> wait = ChainWaitPose(r);
  u.waiting = true;
  // The event names the section where it is kept out (a cart in soiled utility was said to wait
  // for the door, held by a bed that held the side corridor beyond it), else the chain's first.
  const auto [by, at] = reservations_.Blocking(r.id);
  ops_.Event(now, r.id, r.job_id,
             event::WaitsForSection{at.empty() ? c.passages.front().section : at, by,
                                    wait.has_value()});
  if (wait) {
    ops_.Drive(r.id, *wait, "");
  } else {
    ops_.Stop(r.id);
  }
}

std::optional<controller::Pose2> SectionTraffic::ChainWaitPose(const ManagedRobot& r,
                                                               double* sweep_clearance) const {
  const Use& u = use(r.id);
  if (u.chain >= u.chains.size()) return std::nullopt;
  // A robot at a place waits there: a place is where a robot stands out of the others' way, and
  // the place stays its own (PlaceTakenBy) until it leaves. A cart loaded at clean_pickup_02
  // drove to a wait pose by the door; the place counted free, another cart was sent to it and
  // granted the door, and the two stood in the room for the rest of the run (ward, seed 3, either
  // end leading).
  if (ops_.StandingAt(r) != nullptr) return std::nullopt;
  const SectionChain& c = u.chains[u.chain];
  std::vector<controller::ConvexPolygon> keep_out;
  for (const Passage& p : c.passages) {
    if (const NarrowSection* n = reservations_.Find(p.section))
      keep_out.push_back(KeepOutArea(*n, s_.mouth_depth));
  }
  // And every corridor's mouth and junction near it, not only the chain's: a bed that had just
  // come out of the middle cross corridor waited mid-turn in its mouth, across the main corridor,
  // for the junctions ahead (30 jobs, seed 8).
  for (const NarrowSection& n : reservations_.sections()) {
    if (n.door) continue;
    bool near = false;
    for (const controller::Vec2& v : n.polygon) {
      near = near || std::hypot(v.x() - r.pose.x, v.y() - r.pose.y) < s_.wait_sweep_range;
    }
    if (near) keep_out.push_back(KeepOutArea(n, s_.mouth_depth));
  }
  const double stop_s = c.entry_s - (0.5 * r.length + kSectionClearance);
  return WaitPose(r, c, keep_out, stop_s, sweep_clearance);
}

std::vector<controller::ConvexPolygon> SectionTraffic::WaitSweep(const ManagedRobot& r,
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
  for (const ManagedRobot& o : OthersOnFloorOf(ops_.robots(), r.id)) {
    const bool near = Distance(o.pose, r.pose) <= s_.wait_sweep_range;
    const bool stands = !Driving(o.leg()) || o.pending() || use(o.id).waiting || o.route.size() < 2;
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
      if (Distance(q, r.pose) > s_.wait_sweep_range) continue;  // where it could meet the waiter
      sweep.push_back(controller::ConvexPolygon::Rectangle(q, o.length, o.width));
    }
  }
  return sweep;
}

std::optional<controller::Pose2> SectionTraffic::BetterWaitPose(const ManagedRobot& r,
                                                                double min_move) const {
  const Use& u = use(r.id);
  if (u.chain >= u.chains.size()) return std::nullopt;
  double clearance = 0.0;
  const std::optional<controller::Pose2> wait = ChainWaitPose(r, &clearance);
  if (!wait || Distance(*wait, r.pose) <= min_move) return std::nullopt;
  const double here = ClearanceTo(controller::ConvexPolygon::Rectangle(r.pose, r.length, r.width),
                                  WaitSweep(r, u.chains[u.chain]), s_.wait_sweep_clearance);
  if (clearance < here + s_.wait_repick_gain) return std::nullopt;
  return wait;
}

std::optional<controller::Pose2> SectionTraffic::WaitPose(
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
  const double rightmost = *std::min_element(s_.wait_offsets.begin(), s_.wait_offsets.end());
  for (double s = stop_s; s > r.route_progress + 0.5; s -= 0.25) {
    if (stop_s - s > best_cost) break;  // farther back cannot beat what was found
    const controller::Pose2 q = PoseAlong(r.route, r.route_s, s);
    for (const double offset : s_.wait_offsets) {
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
        ok = ok && !d.overlap && d.distance >= s_.wait_clearance;
      }
      // A pose its route may end at (the planner's margin to the walls): one only
      // wait_clearance from a wall was picked 1.05 m to a cart's right in a 3 m corridor, the
      // planner refused it as a goal, and the cart stood where it was (four-way crossing).
      if (!ok || (offset != 0.0 && ops_.solid().At(p, r.length, r.width) < s_.wait_clearance) ||
          !ops_.CanStandAt(r.id, p))
        continue;
      const double clearance = ClearanceTo(footprint, sweep, s_.wait_sweep_clearance);
      const double cost = clearance >= s_.wait_sweep_clearance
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

void SectionTraffic::ReleaseLeft(const ManagedRobot& r) {
  Use& u = UseOf(r.id);
  const std::vector<Passage> held = reservations_.Claimed(r.id);
  if (held.empty() || !reservations_.Granted(r.id)) return;
  for (const Passage& p : held) {
    const NarrowSection* n = reservations_.Find(p.section);
    if (n != nullptr && map::PolygonContains(n->polygon, {r.pose.x, r.pose.y})) {
      u.entered.insert(p.section);
      continue;
    }
    const bool entered = u.entered.count(p.section) > 0;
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
      left = !d.overlap && d.distance >= s_.wait_clearance;
    }
    if (left) {
      reservations_.Release(r.id, p.section);
      u.entered.erase(p.section);
    }
  }
  if (reservations_.Claimed(r.id).empty() && u.asked) {
    u.asked = false;  // the chain is done: the next is asked for when it is due
    ++u.chain;
  }
}

void SectionTraffic::Observe(Time /*now*/) {
  // Where every robot stands, whatever its mode: a section is granted to nobody else while a robot
  // that does not hold it stands in it (a bed sent back down the side corridor was granted the
  // segment the bed behind it stood in, and both stood for the rest of the run).
  if (shapes_.size() != reservations_.sections().size()) {
    // A door's section reaches 1.5 m either side, across half the 3 m main corridor: a robot
    // driving or waiting along the corridor in front of a door is not in it. Only its opening
    // counts (0.3 m either side of the wall).
    shapes_.clear();
    for (const NarrowSection& n : reservations_.sections()) {
      if (!n.door) {
        shapes_.push_back(controller::ConvexPolygon::FromVertices(n.polygon));
        continue;
      }
      const controller::Vec2 along(-n.axis.y(), n.axis.x());
      const controller::Vec2 a = 0.5 * n.width * along, d = s_.opening_depth * n.axis;
      const std::vector<controller::Vec2> opening{n.center - a - d, n.center + a - d,
                                                  n.center + a + d, n.center - a + d};
      shapes_.push_back(controller::ConvexPolygon::FromVertices(opening));
    }
  }
  for (const auto& [id, r] : ops_.robots()) {
    std::vector<std::string> in;
    const controller::ConvexPolygon footprint =
        controller::ConvexPolygon::Rectangle(r.pose, r.length, r.width);
    const double reach = 0.5 * std::hypot(r.length, r.width);
    for (std::size_t i = 0; i < shapes_.size() && r.on_floor(); ++i) {
      const NarrowSection& n = reservations_.sections()[i];
      bool near = false;
      for (std::size_t k = 0; k < n.polygon.size() && !near; ++k) {
        const controller::Vec2& a = n.polygon[k];
        const controller::Vec2& b = n.polygon[(k + 1) % n.polygon.size()];
        near = controller::PointSegmentDistance({r.pose.x, r.pose.y}, {a, b}) < reach;
      }
      near = near || map::PolygonContains(n.polygon, {r.pose.x, r.pose.y});
      if (near && controller::Distance(footprint, shapes_[i]).overlap) in.push_back(n.name);
    }
    reservations_.SetOccupied(id, r.width, std::move(in), r.out_of_service());
  }
}

void SectionTraffic::Advance(const ManagedRobot& r, bool on_leg, Time now) {
  ReleaseLeft(r);
  if (on_leg) AskForChain(r, now);
}

void SectionTraffic::Grant(Time /*now*/) {
  // Every waiting robot granted since it asked: here, or in another robot's Request (which grants
  // what it can too: a cart granted that way stood waiting for the rest of the run, holding what
  // it had been granted).
  reservations_.GrantWaiting();
}

void SectionTraffic::SendGranted(Time now) {
  for (const auto& [id, r] : ops_.robots()) {
    Use& u = UseOf(id);
    if (!u.waiting || reservations_.Claimed(id).empty() || !reservations_.Granted(id)) continue;
    u.waiting = false;
    if (r.mode() == RobotMode::kPaused || r.out_of_service() || r.destination().empty()) continue;
    std::vector<std::string> names = SectionsOf(reservations_.Claimed(id));
    const std::string place = r.destination();
    const planner::Route route = ops_.Drive(id, ops_.GoalAt(r, place), place);
    ops_.Event(now, id, r.job_id, event::Granted{std::move(names), place});
    ops_.FollowRoute(id, route.ok() ? route.poses : std::vector<controller::Pose2>{}, now);
    ops_.ProgressFrom(id, now);
  }
}

}  // namespace wardfleet::fleet
