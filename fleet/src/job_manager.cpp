#include "wardfleet/fleet/job_manager.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace wardfleet::fleet {

namespace {
// rad; a robot whose heading changed this much since its last progress has made progress.
constexpr double kStuckTurn = 0.3;
}  // namespace

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

const Actor kSystem{ActorKind::kSystem, "wardfleet"};

bool Driving(Leg leg) {
  return leg == Leg::kHome || leg == Leg::kToPickup || leg == Leg::kToDropoff ||
         leg == Leg::kReturnLoad || leg == Leg::kToCharger || leg == Leg::kBackOff;
}

double Distance(const controller::Pose2& a, const controller::Pose2& b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

// The pose `s` m along a route whose arc length at each pose is `arc`: linear in (x, y), the
// shortest rotation in heading, as the planner validated it.
controller::Pose2 PoseAlong(const std::vector<controller::Pose2>& route,
                            const std::vector<double>& arc, double s) {
  if (s <= 0.0 || route.size() < 2) return route.front();
  for (std::size_t i = 0; i + 1 < route.size(); ++i) {
    if (s > arc[i + 1]) continue;
    const double len = arc[i + 1] - arc[i];
    const double t = len > 1e-9 ? (s - arc[i]) / len : 0.0;
    const controller::Pose2& a = route[i];
    const controller::Pose2& b = route[i + 1];
    return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y),
            controller::WrapAngle(a.heading + t * controller::WrapAngle(b.heading - a.heading))};
  }
  return route.back();
}

// Section names for events; a run of one corridor's segments as one: corridor_side/3-9.
std::string Names(const std::vector<Passage>& passages) {
  std::string out;
  for (std::size_t i = 0; i < passages.size();) {
    const std::string& name = passages[i].section;
    const std::size_t slash = name.rfind('/');
    std::size_t j = i + 1;
    if (slash != std::string::npos) {
      const std::string stem = name.substr(0, slash + 1);
      while (j < passages.size() && passages[j].section.rfind(stem, 0) == 0 &&
             passages[j].section.find('/', stem.size()) == std::string::npos) {
        ++j;
      }
    }
    out += (out.empty() ? "" : ", ") + name;
    if (j > i + 1) out += "-" + passages[j - 1].section.substr(slash + 1);
    i = j;
  }
  return out;
}

// Rank of a robot already inside a section it asks for: ahead of every waiting robot.
constexpr double kInsideRank = -1e300;

// Shunts (straight back-offs): s a robot waits at the end for the other to move on; m, the
// lengths tried; m, what it keeps from the walls on the way and from the other robots at the end;
// m, how much farther from the other it must end.
constexpr double kShuntWait = 15.0;
constexpr double kShuntLengths[] = {1.0, 1.5, 2.0, 2.5, 3.0};
// Making way clear of the other's next kShuntSweep m of route, by kShuntSweepClearance m: first
// sideways by one of kSidestepLengths m (the dock's sideways leg), else along its axis.
constexpr double kSidestepLengths[] = {0.3, 0.5, 0.7, 0.9, 1.2};
constexpr double kShuntSweep = 6.0;
// Above the coordinator's robot_clearance (0.2 m), which the other's MPC keeps from it: a cart
// that made way by 0.15 m in soiled utility stood where the cart coming in still could not pass
// (one-lane main corridor, seed 12).
constexpr double kShuntSweepClearance = 0.35;
constexpr double kShuntWallClearance = 0.1;
constexpr double kShuntRobotClearance = 0.3;
constexpr double kShuntPathClearance = 0.2;  // above the coordinator's dock_clearance (0.15 m)
// Backing out of a squeeze (a robot stuck with no robot near): tried when it stands closer than
// kBackOutNearWall m to a wall; m, the straight moves tried; m, how much farther from the walls
// it must end.
constexpr double kBackOutNearWall = 0.15;
constexpr double kBackOutLengths[] = {0.5, 0.8, 1.2};
constexpr double kBackOutGain = 0.05;
constexpr double kShuntGain = 0.8;

// m; a robot waiting for a chain keeps its footprint this far from the chain's sections, and a
// corridor section counts kMouthDepth longer at each end: a robot leaving it turns there. A cart
// waiting at the corner of the cross corridor's mouth (its centre 0.4 m outside) stood in the way
// of the cart it waited for, which had to turn out past it (30 jobs, seed 1).
constexpr double kWaitClearance = 0.1;
// m and rad; a robot sent to a place this close to its pose (and heading) is there already.
constexpr double kAlreadyThere = 0.1;
constexpr double kAlreadyThereTurn = 0.1;
// m; a robot this close to a place's pose stands at it.
constexpr double kStandingAt = 1.0;
// m along a stuck robot's route, and m from the footprint swept along it: a robot there is what it
// waits for.
constexpr double kBlockerLookahead = 4.0;
constexpr double kBlockerClearance = 0.2;
// m; a robot stands in a door (SectionReservations::SetOccupied) when its footprint reaches this
// close to the door's wall line within the opening.
constexpr double kOpeningDepth = 0.3;
// A wait pose keeps this far (m) from the swept path of the routes of the robots it waits for
// and of those within kWaitSweepRange m that pass by (of either, the part within that range) and
// from the robots standing there, on its route or beside it by one of kWaitOffsets (m, to its
// left).
constexpr double kWaitSweepClearance = 0.3;
constexpr double kWaitSweepRange = 15.0;
constexpr double kWaitOffsets[] = {0.0, -0.3, 0.3, -0.6, 0.6, -0.9, 0.9, -1.05, 1.05};
constexpr double kMouthDepth = 1.5;
// m; a waiting robot in the way picks another wait pose only when it keeps this much farther from
// the others' way.
constexpr double kWaitRepickGain = 0.1;

// The area a robot waiting for `section` keeps out of (a corridor's polygon lengthened by
// kMouthDepth at both ends along its axis; a door's or a junction's polygon as it is).
controller::ConvexPolygon KeepOutArea(const NarrowSection& section) {
  std::vector<controller::Vec2> v = section.polygon;
  if (!section.door && !section.junction) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const controller::Vec2& p : v) {
      lo = std::min(lo, section.axis.dot(p));
      hi = std::max(hi, section.axis.dot(p));
    }
    for (controller::Vec2& p : v) {
      const double a = section.axis.dot(p);
      if (a < 0.5 * (lo + hi)) p -= kMouthDepth * section.axis;
      else p += kMouthDepth * section.axis;
    }
  }
  return controller::ConvexPolygon::FromVertices(v);
}

// How far (m) `footprint` keeps from the nearest of `sweep`, at most `cap` (0 where they overlap).
double ClearanceTo(const controller::ConvexPolygon& footprint,
                   const std::vector<controller::ConvexPolygon>& sweep, double cap) {
  double c = cap;
  for (const controller::ConvexPolygon& o : sweep) {
    const controller::DistanceResult d = controller::Distance(footprint, o);
    c = std::min(c, d.overlap ? 0.0 : d.distance);
  }
  return c;
}

}  // namespace

const char* ToString(RobotMode mode) {
  switch (mode) {
    case RobotMode::kIdle: return "idle";
    case RobotMode::kWorking: return "working";
    case RobotMode::kCharging: return "charging";
    case RobotMode::kPaused: return "paused";
    case RobotMode::kError: return "error";
    case RobotMode::kOffline: return "offline";
  }
  return "?";
}

const char* ToString(Leg leg) {
  switch (leg) {
    case Leg::kNone: return "none";
    case Leg::kHome: return "home";
    case Leg::kToPickup: return "to_pickup";
    case Leg::kAtPickup: return "at_pickup";
    case Leg::kToDropoff: return "to_dropoff";
    case Leg::kAtDropoff: return "at_dropoff";
    case Leg::kReturnLoad: return "return_load";
    case Leg::kAtReturn: return "at_return";
    case Leg::kToCharger: return "to_charger";
    case Leg::kCharge: return "charge";
    case Leg::kBackOff: return "back_off";
  }
  return "?";
}

void JobManagerSettings::Validate() const {
  allocation.Validate();
  auto positive = [](const char* name, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("job manager settings: ") + name + " = " +
                                  std::to_string(v) + " must be positive and finite");
    }
  };
  positive("allocation_period", allocation_period);
  positive("offline_timeout", offline_timeout);
  positive("stuck_time", stuck_time);
  positive("stuck_distance", stuck_distance);
  positive("wait_for_range", wait_for_range);
  positive("section_lookahead", section_lookahead);
  if (comfort) comfort->Validate();
  if (!(charge_threshold >= 0.0 && charge_threshold < charge_target && charge_target <= 1.0)) {
    throw std::invalid_argument("job manager settings: charge_threshold = " +
                                std::to_string(charge_threshold) + " and charge_target = " +
                                std::to_string(charge_target) +
                                " must satisfy 0 <= threshold < target <= 1");
  }
}

JobManager::JobManager(const map::Facility& facility, Coordinator& coordinator, JobStore& store,
                       TravelTimeFn travel, JobManagerSettings settings)
    : facility_(facility),
      solid_(facility),
      coordinator_(coordinator),
      store_(store),
      travel_(std::move(travel)),
      s_(std::move(settings)),
      reservations_(s_.reserve_sections ? NarrowSections(facility, s_.sections)
                                        : std::vector<NarrowSection>{},
                    s_.sections) {
  s_.Validate();
  if (!travel_) throw std::invalid_argument("job manager: no travel time function");
}

void JobManager::AddRobot(const std::string& id, const RobotModel& model,
                          const std::string& home) {
  if (robots_.count(id) > 0) throw std::invalid_argument("robot '" + id + "' is added twice");
  const map::Place& place = map::RequirePlace(facility_, home);
  for (const auto& [other, r] : robots_) {
    if (r.home == home) {
      throw std::invalid_argument("robot '" + id + "': home '" + home + "' is robot '" + other +
                                  "''s home already");
    }
  }
  // Asked for section_lookahead before a chain, a robot refused it must still be able to stop at
  // its wait pose (half its length plus kSectionClearance before the entry) with a metre to spare.
  const double needed = 0.5 * model.geometry.length + kSectionClearance + 1.0;
  if (s_.reserve_sections && s_.section_lookahead < needed) {
    throw std::invalid_argument("job manager settings: section_lookahead = " +
                                std::to_string(s_.section_lookahead) + " m is too short for robot '" +
                                id + "' (" + std::to_string(model.geometry.length) +
                                " m long): at least " + std::to_string(needed) +
                                " m (half its length + 0.6 m + 1 m to stop)");
  }
  coordinator_.AddRobot(id, model);
  ManagedRobot r;
  r.id = id;
  r.kind = model.kind;
  r.length = model.geometry.length;
  r.width = model.geometry.width;
  r.home = home;
  r.pose = r.progress_pose = place.pose;
  robots_.emplace(id, std::move(r));
}

ManagedRobot& JobManager::Find(const std::string& id) {
  auto it = robots_.find(id);
  if (it == robots_.end()) throw std::invalid_argument("unknown robot '" + id + "'");
  return it->second;
}

const ManagedRobot& JobManager::Robot(const std::string& id) const {
  auto it = robots_.find(id);
  if (it == robots_.end()) throw std::invalid_argument("unknown robot '" + id + "'");
  return it->second;
}

std::vector<FleetEvent> JobManager::TakeEvents() { return std::exchange(events_, {}); }

void JobManager::Event(double now, const std::string& robot, const std::string& job,
                       std::string what, bool alarm) {
  events_.push_back(FleetEvent{TimeAt(now), robot, job, std::move(what), alarm});
}

Job& JobManager::Apply(const std::string& job_id, JobState to, double now,
                       const std::string& cause, const Actor& actor,
                       const std::string& robot_id) {
  // The store first: only a committed change is acted on.
  Job stored = store_.Apply(job_id, to, now, cause, actor, robot_id);
  Job& job = jobs_[job_id];
  job = std::move(stored);
  if (IsFinal(job.state)) open_.erase(job_id);
  Event(now, job.robot_id.empty() ? robot_id : job.robot_id, job_id,
        std::string("job ") + ToString(to) + ": " + cause);
  return job;
}

const map::Place* JobManager::StandingAt(const ManagedRobot& r) const {
  if (r.removed || (r.mode == RobotMode::kOffline && r.leg == Leg::kNone)) {
    return nullptr;  // out of the fleet
  }
  for (const map::Place& p : facility_.places) {
    if (Distance(r.pose, p.pose) < kStandingAt) return &p;
  }
  return nullptr;
}

bool JobManager::InRoomOf(const ManagedRobot& r, const std::string& place) const {
  if (r.removed || (r.mode == RobotMode::kOffline && r.leg == Leg::kNone)) return false;
  const map::Place* p = facility_.FindPlace(place);
  if (p == nullptr || p->room.empty()) return false;
  int places = 0;
  for (const map::Place& q : facility_.places) places += q.room == p->room ? 1 : 0;
  if (places != 1) return false;  // a supply room with two pickups takes two robots
  const map::Area* room = facility_.FindRoom(p->room);
  return room != nullptr && map::PolygonContains(room->polygon, {r.pose.x, r.pose.y});
}

void JobManager::SetMode(ManagedRobot& r, RobotMode mode, double now) {
  if (r.mode == mode) return;
  if (r.mode == RobotMode::kWorking && r.working_since >= 0.0) {
    r.working_time += now - r.working_since;
    r.working_since = -1.0;
  }
  if (mode == RobotMode::kWorking) r.working_since = now;
  Event(now, r.id, r.job_id, std::string("mode ") + ToString(r.mode) + " -> " + ToString(mode));
  r.mode = mode;
}

void JobManager::SendRobot(ManagedRobot& r, Leg leg, const std::string& place, double now) {
  r.there_already = false;
  r.shunt.reset();  // a leg to a place ends any straight back-off
  r.shunt_until = -1.0;
  if (leg != Leg::kBackOff) r.yield_for.clear();
  if (leg != Leg::kBackOff && (leg != r.leg || place != r.destination)) r.let_first.clear();
  r.leg = leg;
  r.destination = place;
  r.progress_pose = r.pose;
  r.progress_time = now;
  // A destination another robot is going to or standing at waits (a bay holds one bed; a bed
  // sent to the bay a bed with its patient was leaving stood in the door, neither getting by).
  // One that waits for it too is not going there: two robots waiting for bay_01, each for the
  // other, stood for an hour, and every robot needing the door one of them stood in with them.
  if (const ManagedRobot* other = PlaceTakenBy(r, place); other != nullptr && leg == Leg::kHome) {
    // Home is only where it parks: another free parking or charging place will do. A cart
    // standing in bay_06 waited for its home charger, where the bed waiting for bay_06 stood
    // (30 jobs, seed 8).
    const map::Place* nearest = nullptr;
    for (const map::Place& p : facility_.places) {
      if ((p.kind != map::PlaceKind::kParking && p.kind != map::PlaceKind::kCharger) ||
          PlaceTakenBy(r, p.name) != nullptr) {
        continue;
      }
      if (nearest == nullptr || Distance(p.pose, r.pose) < Distance(nearest->pose, r.pose)) {
        nearest = &p;
      }
    }
    if (nearest != nullptr) {
      Event(now, r.id, r.job_id,
            "home " + place + " is taken by " + other->id + ": parks at " + nearest->name);
      SendRobot(r, Leg::kHome, nearest->name, now);
      return;
    }
  }
  if (const ManagedRobot* other = PlaceTakenBy(r, place)) {
    if (!r.pending) Event(now, r.id, r.job_id, "waits: " + place + " is taken by " + other->id);
    r.pending = true;
    coordinator_.Stop(r.id);
    DropRoute(r, /*keep_inside=*/true);  // it holds still: only a section it stands in is its own
    return;
  }
  r.pending = false;
  const map::Place& p = map::RequirePlace(facility_, place);
  // Already there (a cart given a job whose pickup is the bay it has just unloaded at): arrived.
  // A route of 0 m was never seen arrived, and the cart stood "driving" for 90 minutes (30 jobs,
  // seed 6).
  if (leg != Leg::kBackOff && Distance(r.pose, p.pose) < kAlreadyThere &&
      std::abs(controller::WrapAngle(r.pose.heading - p.pose.heading)) < kAlreadyThereTurn) {
    Event(now, r.id, r.job_id, std::string(ToString(leg)) + " " + place + " (there already)");
    coordinator_.Stop(r.id);
    DropRoute(r);
    r.there_already = true;  // arrives in the next Update (the caller may still move its job on)
    return;
  }
  const planner::Route route = Drive(r, p.pose, place);
  Event(now, r.id, r.job_id,
        std::string(ToString(leg)) + " " + place +
            (route.ok() ? " (" + Fmt(route.length) + " m)"
                        : std::string(": no route yet (") + planner::ToString(route.status) +
                              "), retrying"));
  FollowRoute(r, route.ok() ? route.poses : std::vector<controller::Pose2>{}, now);
}

const ManagedRobot* JobManager::PlaceTakenBy(const ManagedRobot& r, const std::string& place) const {
  if (place.empty()) return nullptr;
  for (const auto& [id, other] : robots_) {
    const map::Place* at = StandingAt(other);
    // A robot backing off (to a refuge, or by a straight move) keeps the place it goes back to: a
    // bed backing out of a squeeze on its way to radiology came back to find it given to a bed
    // in room 17, and the two stood (one-lane main corridor, seed 2).
    const bool returning =
        other.leg == Leg::kBackOff && other.resume_destination == place && !other.resume_pending;
    const bool going = (other.destination == place && !other.pending) || returning;
    if (id == r.id || (!going && (at == nullptr || at->name != place) && !InRoomOf(other, place))) {
      continue;
    }
    if (other.mode == RobotMode::kOffline && other.leg == Leg::kNone) continue;
    return &other;
  }
  return nullptr;
}

void JobManager::Replan(ManagedRobot& r, double now) {
  // A straight move (a shunt, a back-out) has no place to plan to again: the leg it came from.
  if (r.leg == Leg::kBackOff && r.destination.empty()) {
    r.shunt.reset();
    SendRobot(r, r.resume_leg, r.resume_destination, now);
    return;
  }
  SendRobot(r, r.leg, r.destination, now);
}

RouteEnds JobManager::EndsFor(const ManagedRobot& r, const std::string& place) const {
  RouteEnds ends;
  if (!place.empty()) {
    const map::Place& p = map::RequirePlace(facility_, place);
    if (p.approach) ends.enter_via = controller::Pose2{p.approach->x(), p.approach->y(), p.pose.heading};
  }
  // Standing in a place with an approach: on the straight line between the two (within a few
  // decimetres and degrees), and not at the approach already.
  constexpr double kOffLine = 0.35, kOffHeading = 0.35, kAtApproach = 0.15;
  for (const map::Place& q : facility_.places) {
    if (!q.approach) continue;
    const controller::Vec2 a(q.pose.x, q.pose.y), b = *q.approach, here(r.pose.x, r.pose.y);
    const controller::Vec2 ab = b - a;
    const double t = std::clamp((here - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    if ((a + t * ab - here).norm() > kOffLine || (b - here).norm() < kAtApproach ||
        std::abs(controller::WrapAngle(r.pose.heading - q.pose.heading)) > kOffHeading) {
      continue;
    }
    ends.leave_via = controller::Pose2{b.x(), b.y(), q.pose.heading};
    break;
  }
  return ends;
}

planner::Route JobManager::Drive(ManagedRobot& r, const controller::Pose2& goal,
                                 const std::string& place) {
  return coordinator_.SendTo(r.id, r.pose, goal, EndsFor(r, place));
}

double JobManager::Weight(const Job& job) const {
  return s_.allocation.Weight(job.request.priority) + (LoadAboard(job) ? 0.5 : 0.0);
}

double JobManager::Rank(const ManagedRobot& r, double now) const {
  // Lower goes first: the job's weight (a load aboard counts more), then who asked first.
  double weight = 0.0;
  if (auto it = jobs_.find(r.job_id); it != jobs_.end() && !IsFinal(it->second.state)) {
    weight = Weight(it->second);
  }
  return -weight * 1e7 + now;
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
                 : Chains(reservations_.sections(), poses, Passages(reservations_.sections(), poses),
                          r.length);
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
  return r.route_progress >= r.chains[chain].entry_s - s_.section_lookahead ||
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
          "reserves " + Names(c.passages) + " (" + Fmt(c.entry_s - r.route_progress) + " m ahead)");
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
        "waits for " + c.passages.front().section + (by.empty() ? "" : " (held by " + by + ")") +
            (wait ? " before its entry" : " where it is"));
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
    if (const NarrowSection* n = reservations_.Find(p.section)) keep_out.push_back(KeepOutArea(*n));
  }
  // And every corridor's mouth and junction near it, not only the chain's: a bed that had just
  // come out of the middle cross corridor waited mid-turn in its mouth, across the main corridor,
  // for the junctions ahead (30 jobs, seed 8).
  for (const NarrowSection& n : reservations_.sections()) {
    if (n.door) continue;
    bool near = false;
    for (const controller::Vec2& v : n.polygon) {
      near = near || std::hypot(v.x() - r.pose.x, v.y() - r.pose.y) < kWaitSweepRange;
    }
    if (near) keep_out.push_back(KeepOutArea(n));
  }
  const double stop_s = c.entry_s - (0.5 * r.length + kSectionClearance);
  return WaitPose(r, c, keep_out, stop_s, sweep_clearance);
}

std::vector<controller::ConvexPolygon> JobManager::WaitSweep(const ManagedRobot& r,
                                                             const SectionChain& chain) const {
  // What it must keep off: the rest of the route, where it comes within kWaitSweepRange, of every
  // other robot that holds or asks for a section of the chain, however far it is now (a cart
  // waiting in clean supply for its door stood right where the cart coming in through it, 40 m
  // away when the pose was picked, had to go: one-lane main corridor, seed 18), and of every
  // other robot within kWaitSweepRange that drives by; and the footprint of every other robot
  // within that range that stands (waiting for a section or a place, at a place, idle). A wait
  // pose on a route makes its robot
  // stop for the waiter (a cart waiting at the cross corridor's mouth for the cart coming up it,
  // which had to turn out past it; a bed waiting before the lobby door for the bed coming out);
  // two waiters side by side in the 3 m corridor closed it to the bed coming out of the junction
  // they waited for (30 jobs, seed 5).
  std::vector<controller::ConvexPolygon> sweep;
  for (const auto& [id, o] : robots_) {
    if (id == r.id || o.removed) continue;
    const bool near = Distance(o.pose, r.pose) <= kWaitSweepRange;
    const bool stands = !Driving(o.leg) || o.pending || o.section_wait || o.route.size() < 2;
    if (stands) {
      if (near) sweep.push_back(controller::ConvexPolygon::Rectangle(o.pose, o.length, o.width));
      continue;
    }
    bool claims = false;
    for (const Passage& mine : chain.passages) {
      for (const Passage& theirs : reservations_.Claimed(id)) {
        claims = claims || theirs.section == mine.section;
      }
    }
    if (!near && !claims) continue;
    for (double s = o.route_progress; s <= o.route_s.back(); s += 0.5) {
      const controller::Pose2 q = PoseAlong(o.route, o.route_s, s);
      if (Distance(q, r.pose) > kWaitSweepRange) continue;  // where it could meet the waiter
      sweep.push_back(controller::ConvexPolygon::Rectangle(q, o.length, o.width));
    }
  }
  return sweep;
}

std::optional<controller::Pose2> JobManager::BetterWaitPose(const ManagedRobot& r) const {
  if (r.chain >= r.chains.size()) return std::nullopt;
  double clearance = 0.0;
  const std::optional<controller::Pose2> wait = ChainWaitPose(r, &clearance);
  if (!wait || Distance(*wait, r.pose) <= s_.stuck_distance) return std::nullopt;
  const double here = ClearanceTo(controller::ConvexPolygon::Rectangle(r.pose, r.length, r.width),
                                  WaitSweep(r, r.chains[r.chain]), kWaitSweepClearance);
  if (clearance < here + kWaitRepickGain) return std::nullopt;
  return wait;
}

std::optional<controller::Pose2> JobManager::WaitPose(
    const ManagedRobot& r, const SectionChain& chain,
    const std::vector<controller::ConvexPolygon>& keep_out, double stop_s,
    double* sweep_clearance) const {
  const std::vector<controller::ConvexPolygon> sweep = WaitSweep(r, chain);
  // Candidates on its route from stop_s back towards it, on the route or beside it, each with its
  // centre outside every section, its footprint kWaitClearance clear of the chain's keep-out
  // areas and of the walls. The best: clear of the above by kWaitSweepClearance, nearest the
  // entry and to its right (the side the traffic rules keep to: 1 m farther back counts as much
  // as 1 m farther right, so that a wide corridor keeps a lane free beside it); when none is
  // clear, the one farthest from the above.
  std::optional<controller::Pose2> best;
  double best_cost = kInf, best_clearance = 0.0;
  const double rightmost = *std::min_element(std::begin(kWaitOffsets), std::end(kWaitOffsets));
  for (double s = stop_s; s > r.route_progress + 0.5; s -= 0.25) {
    if (stop_s - s > best_cost) break;  // farther back cannot beat what was found
    const controller::Pose2 q = PoseAlong(r.route, r.route_s, s);
    for (const double offset : kWaitOffsets) {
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
        ok = ok && !d.overlap && d.distance >= kWaitClearance;
      }
      if (!ok || (offset != 0.0 && solid_.At(p, r.length, r.width) < kWaitClearance)) continue;
      const double clearance = ClearanceTo(footprint, sweep, kWaitSweepClearance);
      const double cost = clearance >= kWaitSweepClearance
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
      const double d = std::hypot(a.x + t * (b.x - a.x) - r.pose.x, a.y + t * (b.y - a.y) - r.pose.y);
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
    bool left =
        r.route.empty() ? entered
                        : (entered && r.route_progress >= p.exit_s - 1.0) ||
                              r.route_progress > p.exit_s + 0.5 * r.length + 0.5;
    if (left && n != nullptr && n->segment > 0) {
      const controller::DistanceResult d =
          controller::Distance(controller::ConvexPolygon::Rectangle(r.pose, r.length, r.width),
                               controller::ConvexPolygon::FromVertices(n->polygon));
      left = !d.overlap && d.distance >= kWaitClearance;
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
      const controller::Vec2 a = 0.5 * n.width * along, d = kOpeningDepth * n.axis;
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
    for (std::size_t i = 0; i < section_shapes_.size() && !r.removed; ++i) {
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
    reservations_.SetOccupied(id, r.width, std::move(in),
                              r.mode == RobotMode::kOffline || r.mode == RobotMode::kError);
  }
  for (auto& [id, r] : robots_) {
    if (r.mode == RobotMode::kOffline || r.mode == RobotMode::kError) continue;
    const bool on_leg = Driving(r.leg) && !r.pending && r.mode != RobotMode::kPaused;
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
        Event(now, id, r.job_id, "replanned by the coordinator: narrow sections follow the new route");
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
  for (auto& [id, r] : robots_) {
    if (!r.section_wait || reservations_.Claimed(id).empty() || !reservations_.Granted(id)) continue;
    r.section_wait = false;
    if (r.mode == RobotMode::kPaused || r.mode == RobotMode::kOffline ||
        r.mode == RobotMode::kError || r.destination.empty()) {
      continue;
    }
    const std::string names = Names(reservations_.Claimed(id));
    const planner::Route route =
        Drive(r, map::RequirePlace(facility_, r.destination).pose, r.destination);
    Event(now, id, r.job_id, "granted " + names + ": on to " + r.destination);
    FollowRoute(r, route.ok() ? route.poses : std::vector<controller::Pose2>{}, now);
    r.progress_pose = r.pose;
    r.progress_time = now;
  }
}

void JobManager::SetComfort(ManagedRobot& r, bool on) {
  on = on && s_.comfort.has_value() && r.kind == RobotKind::kBed;
  if (on == r.comfort) return;
  r.comfort = on;
  coordinator_.SetDriveLimits(r.id, on ? s_.comfort : std::nullopt);
}

void JobManager::Free(ManagedRobot& r, double now) {
  SetComfort(r, false);
  r.job_id.clear();
  SetMode(r, RobotMode::kIdle, now);
  allocation_due_ = true;
  const map::Place& home = map::RequirePlace(facility_, r.home);
  if (Distance(r.pose, home.pose) < 0.5) {
    r.leg = Leg::kNone;
    r.destination = r.home;
    coordinator_.Stop(r.id);
    DropRoute(r);
    return;
  }
  SendRobot(r, Leg::kHome, r.home, now);
}

void JobManager::TakeBack(ManagedRobot& r, const std::string& why, double now) {
  if (!r.job_id.empty()) {
    auto it = jobs_.find(r.job_id);
    if (it != jobs_.end() && !IsFinal(it->second.state)) {
      const Job& job = it->second;
      if (LoadAboard(job)) {
        const std::string what = why + (job.request.kind == JobKind::kPatientTransfer
                                            ? " with the patient aboard"
                                            : " with the load aboard");
        Apply(job.id(), JobState::kFailed, now, what, kSystem);
        Event(now, r.id, job.id(), "alarm: " + what + " at (" + Fmt(r.pose.x) + ", " +
                                       Fmt(r.pose.y) + "): staff must take over",
              true);
      } else {
        Apply(job.id(), JobState::kQueued, now, why, kSystem);
      }
    } else if (r.leg == Leg::kReturnLoad || r.leg == Leg::kAtReturn) {
      Event(now, r.id, r.job_id,
            "alarm: " + why + " returning cancelled job " + r.job_id + "'s load: staff must take over",
            true);
    }
  }
  if (robots_.count(r.id) > 0) SetComfort(r, false);
  r.job_id.clear();
  r.leg = Leg::kNone;
  r.destination.clear();
  r.pending = false;
  DropRoute(r);
  allocation_due_ = true;
}

void JobManager::AlarmIfInTheWay(ManagedRobot& r, const std::string& what, double now) {
  for (const map::Place& p : facility_.places) {
    const bool aside = p.kind == map::PlaceKind::kParking || p.kind == map::PlaceKind::kCharger;
    if (aside && Distance(r.pose, p.pose) < kStandingAt) return;
  }
  // Where: the narrow sections it stands in (as the last cycle found them), else its zone or room.
  std::string where;
  for (const std::string& section : reservations_.Occupied(r.id)) {
    where += (where.empty() ? " in " : ", ") + section;
  }
  const map::Area* zone = facility_.ZoneAt({r.pose.x, r.pose.y});
  if (where.empty() && zone != nullptr) where = " in " + zone->name;
  for (const map::Area& room : facility_.rooms) {
    if (where.empty() && map::PolygonContains(room.polygon, {r.pose.x, r.pose.y})) {
      where = " in " + room.name;
    }
  }
  r.stranded_since = now;
  Event(now, r.id, "",
        "alarm: " + what + " at (" + Fmt(r.pose.x) + ", " + Fmt(r.pose.y) + ")" + where +
            ", in the others' way: staff to move it off the floor, then confirm with "
            "`wardfleet removed " + r.id + "`",
        true);
  events_.back().in_the_way = true;
}

void JobManager::BackInTheFleet(ManagedRobot& r, bool on_floor, double now) {
  if (on_floor) r.removed = false;
  r.stranded_since = -1.0;
  SetMode(r, RobotMode::kIdle, now);
  Free(r, now);
}

void JobManager::Removed(const std::string& robot_id, const Actor& actor, Time at) {
  const double now = Seconds(at);
  ManagedRobot& r = Find(robot_id);
  if (r.mode != RobotMode::kOffline && r.mode != RobotMode::kError) {
    throw std::invalid_argument("robot " + robot_id + " is " + ToString(r.mode) +
                                ": only a robot offline or in error is removed from the floor");
  }
  if (r.removed) return;
  r.removed = true;
  r.stranded_since = -1.0;
  Event(now, r.id, "",
        "removed from the floor at (" + Fmt(r.pose.x) + ", " + Fmt(r.pose.y) + ") by " +
            actor.name);
  allocation_due_ = true;
}

int JobManager::Recover(Time at) {
  const double now = Seconds(at);
  int resumed = 0;
  for (Job& stored : store_.LoadUnfinished()) {
    const std::string id = stored.id();
    jobs_[id] = std::move(stored);
    open_.insert(id);
    ++resumed;
    Job& job = jobs_[id];
    if (job.state == JobState::kQueued) continue;
    auto rit = robots_.find(job.robot_id);
    if (rit == robots_.end()) {
      // The robot is not in this fleet any more.
      ManagedRobot ghost;
      ghost.id = job.robot_id;
      ghost.job_id = id;
      TakeBack(ghost, "robot " + job.robot_id + " is not in the fleet after the restart", now);
      continue;
    }
    ManagedRobot& r = rit->second;
    r.job_id = id;
    SetMode(r, RobotMode::kWorking, now);
    switch (job.state) {
      case JobState::kAssigned:
        SendRobot(r, Leg::kToPickup, job.request.pickup, now);
        Apply(id, JobState::kToPickup, now, "resumed after a restart: to " + job.request.pickup,
              kSystem);
        break;
      case JobState::kToPickup:
        SendRobot(r, Leg::kToPickup, job.request.pickup, now);
        break;
      case JobState::kAtPickup:
        r.leg = Leg::kAtPickup;
        r.destination = job.request.pickup;
        break;
      case JobState::kToDropoff:
        SetComfort(r, job.request.kind == JobKind::kPatientTransfer);
        SendRobot(r, Leg::kToDropoff, job.request.dropoff, now);
        break;
      case JobState::kAtDropoff:
        SetComfort(r, job.request.kind == JobKind::kPatientTransfer);
        r.leg = Leg::kAtDropoff;
        r.destination = job.request.dropoff;
        break;
      default:
        break;
    }
    Event(now, r.id, id, std::string("resumed after a restart in ") + ToString(job.state));
  }
  allocation_due_ = true;
  return resumed;
}

std::optional<Job> JobManager::FindJob(const std::string& id) const {
  if (id.empty()) return std::nullopt;
  if (const auto it = jobs_.find(id); it != jobs_.end()) return it->second;
  return store_.Find(id);
}

JobStore::SubmitResult JobManager::Submit(const JobRequest& request, Time at) {
  const double now = Seconds(at);
  std::vector<RobotKind> kinds;
  for (const auto& [id, r] : robots_) kinds.push_back(r.kind);
  ValidateRequest(request, facility_, now, kinds);
  JobStore::SubmitResult result = store_.Submit(request, now);
  if (result.created) {
    const std::string id = result.job.id();
    jobs_[id] = result.job;
    open_.insert(id);
    allocation_due_ = true;
    Event(now, "", id,
          std::string("submitted: ") + ToString(request.kind) + " " + request.pickup + " -> " +
              request.dropoff + " (" + ToString(request.priority) + ", " + request.requester + ")");
  } else if (jobs_.count(result.job.id()) == 0) {
    // A repeat of a job stored before this manager started (and not recovered: finished).
    jobs_[result.job.id()] = result.job;
  }
  return result;
}

Job JobManager::Cancel(const std::string& job_id, const Actor& actor, Time at) {
  const double now = Seconds(at);
  auto it = jobs_.find(job_id);
  if (it == jobs_.end()) throw std::invalid_argument("unknown job '" + job_id + "'");
  if (IsFinal(it->second.state)) {
    throw std::invalid_argument("job '" + job_id + "' is " + ToString(it->second.state) +
                                " already: it cannot be cancelled");
  }
  const std::string robot_id = it->second.robot_id;
  Job job = Apply(job_id, JobState::kCancelled, now, "cancelled by " + actor.name, actor);
  auto rit = robots_.find(robot_id);
  if (rit != robots_.end() && rit->second.job_id == job_id) {
    ManagedRobot& r = rit->second;
    if (const std::optional<std::string> back = ReturnPlaceAfterCancel(job)) {
      SendRobot(r, Leg::kReturnLoad, *back, now);
    } else {
      Free(r, now);
    }
  }
  allocation_due_ = true;
  return job;
}

Job JobManager::Confirm(const std::string& job_id, const Actor& actor, Time at) {
  const double now = Seconds(at);
  auto it = jobs_.find(job_id);
  if (it == jobs_.end()) throw std::invalid_argument("unknown job '" + job_id + "'");
  const Job& job = it->second;
  const bool transfer = job.request.kind == JobKind::kPatientTransfer;
  auto rit = robots_.find(job.robot_id);
  ManagedRobot* r = rit != robots_.end() && rit->second.job_id == job_id ? &rit->second : nullptr;
  if (job.state == JobState::kAtPickup && r != nullptr) {
    Job done = Apply(job_id, JobState::kToDropoff, now,
                     std::string(transfer ? "patient aboard" : "loaded") + ", confirmed by " +
                         actor.name,
                     actor);
    SetComfort(*r, transfer);  // the patient is aboard
    SendRobot(*r, Leg::kToDropoff, done.request.dropoff, now);
    return done;
  }
  if (job.state == JobState::kAtDropoff && r != nullptr) {
    Job done = Apply(job_id, JobState::kCompleted, now,
                     std::string(transfer ? "handed over" : "unloaded") + ", confirmed by " +
                         actor.name,
                     actor);
    Free(*r, now);
    return done;
  }
  if (job.state == JobState::kCancelled && r != nullptr && r->leg == Leg::kAtReturn) {
    Event(now, r->id, job_id,
          std::string(transfer ? "patient" : "load") + " back at " + r->destination +
              ", taken off (confirmed by " + actor.name + ")");
    Free(*r, now);
    return job;
  }
  std::string waiting = "it is not waiting for a confirmation";
  if (job.state == JobState::kCancelled && r != nullptr && r->leg == Leg::kReturnLoad) {
    waiting = "its robot is still taking the load back to " + r->destination;
  } else if (job.state == JobState::kToPickup || job.state == JobState::kAssigned) {
    waiting = "the robot is not at the pickup yet";
  } else if (job.state == JobState::kToDropoff) {
    waiting = "the robot is not at the drop-off yet";
  }
  throw std::invalid_argument("job '" + job_id + "' is " + ToString(job.state) + ": " + waiting);
}

void JobManager::Pause(const std::string& robot_id, Time at) {
  const double now = Seconds(at);
  ManagedRobot& r = Find(robot_id);
  if (r.mode == RobotMode::kPaused) return;
  r.resume_mode = r.mode;
  if (r.leg == Leg::kBackOff) {
    // A back-off keeps the leg it returns to: resumed, the robot goes back to that leg (before,
    // the pause overwrote it with the back-off, and a shunt's has no place to resume to).
    r.shunt.reset();
  } else {
    r.resume_leg = r.leg;
    r.resume_destination = r.destination;
  }
  SetMode(r, RobotMode::kPaused, now);
  coordinator_.Stop(r.id);
}

void JobManager::Resume(const std::string& robot_id, Time at) {
  const double now = Seconds(at);
  ManagedRobot& r = Find(robot_id);
  if (r.mode != RobotMode::kPaused) return;
  r.paused_by_emergency = false;
  SetMode(r, r.resume_mode, now);
  if (Driving(r.resume_leg)) {
    SendRobot(r, r.resume_leg, r.resume_destination, now);
  } else {
    r.leg = r.resume_leg;
    r.destination = r.resume_destination;
  }
  allocation_due_ = true;
}

std::vector<std::string> JobManager::EmergencyStop(const std::string& zone, Time at) {
  const double now = Seconds(at);
  const map::Area* area = nullptr;
  if (!zone.empty()) {
    area = facility_.FindRoom(zone);
    if (area == nullptr) {
      for (const map::Area& z : facility_.zones) {
        if (z.name == zone) area = &z;
      }
    }
    if (area == nullptr) {
      throw std::invalid_argument("emergency stop: unknown room or zone '" + zone +
                                  "' in facility '" + facility_.name + "'");
    }
  }
  std::vector<std::string> stopped;
  for (auto& [id, r] : robots_) {
    if (area != nullptr && !map::PolygonContains(area->polygon, {r.pose.x, r.pose.y})) continue;
    if (r.mode == RobotMode::kPaused || r.mode == RobotMode::kOffline) continue;
    Pause(id, at);
    r.paused_by_emergency = true;
    stopped.push_back(id);
  }
  Event(now, "", "",
        "emergency stop" + (zone.empty() ? std::string(" of the fleet") : " in " + zone) + ": " +
            std::to_string(stopped.size()) + " robots",
        true);
  return stopped;
}

std::vector<std::string> JobManager::ReleaseEmergency(Time at) {
  std::vector<std::string> released;
  for (auto& [id, r] : robots_) {
    if (r.mode == RobotMode::kPaused && r.paused_by_emergency) {
      Resume(id, at);
      released.push_back(id);
    }
  }
  return released;
}

void JobManager::OnArrival(ManagedRobot& r, double now) {
  if (r.section_wait) return;  // at its waiting pose, not at its destination
  r.there_already = false;
  DropRoute(r);
  switch (r.leg) {
    case Leg::kToPickup:
      r.leg = Leg::kAtPickup;
      Apply(r.job_id, JobState::kAtPickup, now, "arrived at " + r.destination, kSystem);
      break;
    case Leg::kToDropoff:
      r.leg = Leg::kAtDropoff;
      Apply(r.job_id, JobState::kAtDropoff, now, "arrived at " + r.destination, kSystem);
      break;
    case Leg::kReturnLoad:
      r.leg = Leg::kAtReturn;
      Event(now, r.id, r.job_id, "back at " + r.destination + " with cancelled job " + r.job_id +
                                     "'s load: waiting for staff to take it off");
      break;
    case Leg::kHome:
      r.leg = Leg::kNone;
      Event(now, r.id, "", "parked at " + r.destination);
      break;
    case Leg::kToCharger:
      r.leg = Leg::kCharge;
      Event(now, r.id, "", "charging at " + r.destination);
      break;
    case Leg::kBackOff: {
      if (r.shunt) {
        // At the shunt's end: it waits until the robot it made way for has moved on (1 m), at
        // most kShuntWait, then resumes.
        auto it = robots_.find(r.shunt_for);
        const bool moved = it == robots_.end() || Distance(it->second.pose, r.shunt_other_pose) > 1.0;
        if (r.shunt_until < 0.0) r.shunt_until = now + kShuntWait;
        if (!moved && now < r.shunt_until) {
          r.progress_pose = r.pose;  // waiting, not stuck
          r.progress_time = now;
          return;
        }
        Event(now, r.id, r.job_id,
              (r.shunt_for.empty() ? std::string("backed out") : "made way for " + r.shunt_for) +
                  ": resumes " + ToString(r.resume_leg) + " " + r.resume_destination);
        r.shunt.reset();
        r.shunt_for.clear();
        r.shunt_until = -1.0;
        SendRobot(r, r.resume_leg, r.resume_destination, now);
        break;
      }
      Event(now, r.id, r.job_id, "backed off to " + r.destination + ": resumes " +
                                     ToString(r.resume_leg) + " " + r.resume_destination);
      const Leg leg = r.resume_leg;
      const std::string place = r.resume_destination;
      r.destination.clear();  // the back-off place is free again
      SendRobot(r, leg, place, now);
      break;
    }
    default:
      break;
  }
}

std::optional<std::string> JobManager::FreeCharger(const ManagedRobot& r) const {
  std::optional<std::string> best;
  double best_d = kInf;
  for (const map::Place& p : facility_.places) {
    if (p.kind != map::PlaceKind::kCharger) continue;
    // A charger is free when no other robot goes to it or stands on it (a robot whose home is a
    // charger lends it while it is away; back home it waits until it is free again).
    bool taken = false;
    for (const auto& [id, other] : robots_) {
      if (id != r.id && !other.removed &&
          (other.destination == p.name || Distance(other.pose, p.pose) < 1.0)) {
        taken = true;
      }
    }
    if (taken) continue;
    const double d = Distance(r.pose, p.pose);
    if (d < best_d) {
      best_d = d;
      best = p.name;
    }
  }
  return best;
}

void JobManager::AllocateJobs(double now) {
  if (!allocation_due_ && now - last_allocation_ < s_.allocation_period) return;
  allocation_due_ = false;
  last_allocation_ = now;
  std::vector<const Job*> waiting;
  for (const std::string& id : open_) {
    const Job& job = jobs_.at(id);
    if (job.state == JobState::kQueued) waiting.push_back(&job);
  }
  // A pickup another robot is at or going to waits until it is free, and of several jobs from one
  // pickup only the first (priority, then submission) is offered.
  std::stable_sort(waiting.begin(), waiting.end(), [](const Job* a, const Job* b) {
    if (a->request.priority != b->request.priority) return a->request.priority > b->request.priority;
    if (a->submitted_at != b->submitted_at) return a->submitted_at < b->submitted_at;
    return a->id() < b->id();
  });
  std::set<std::string> pickups;
  for (const auto& [rid, r] : robots_) {
    pickups.insert(r.destination);
    // Where a working robot stands (an idle one may take the job there itself, and is sent away
    // otherwise: the robot sent there waits for it in SendRobot).
    if (r.mode == RobotMode::kIdle) continue;
    if (const map::Place* at = StandingAt(r)) pickups.insert(at->name);
    for (const map::Place& p : facility_.places) {
      if (InRoomOf(r, p.name)) pickups.insert(p.name);
    }
  }
  std::vector<Job> queued;
  for (const Job* job : waiting) {
    if (pickups.insert(job->request.pickup).second) queued.push_back(*job);
  }
  std::vector<IdleRobot> idle;
  for (const auto& [id, r] : robots_) {
    if (r.mode != RobotMode::kIdle || r.pending) continue;
    if (r.leg != Leg::kNone && r.leg != Leg::kHome) continue;
    idle.push_back(IdleRobot{id, r.kind, r.pose, r.state_of_charge});
  }
  if (queued.empty() || idle.empty()) return;
  const AllocationResult result =
      s_.greedy ? AllocateGreedy(now, queued, idle, facility_, travel_, s_.allocation)
                : Allocate(now, queued, idle, facility_, travel_, s_.allocation);
  for (const Assignment& a : result.assignments) {
    ManagedRobot& r = robots_.at(a.robot_id);
    const Job& job = jobs_.at(a.job_id);
    Apply(a.job_id, JobState::kAssigned, now,
          "allocated (pickup in " + Fmt(a.estimate.to_pickup) + " s, done in " +
              Fmt(a.estimate.completion - now) + " s)",
          Actor{ActorKind::kSystem, "allocator"}, a.robot_id);
    r.job_id = a.job_id;
    SetMode(r, RobotMode::kWorking, now);
    const std::string pickup = job.request.pickup;
    SendRobot(r, Leg::kToPickup, pickup, now);
    Apply(a.job_id, JobState::kToPickup, now, "to " + pickup, kSystem);
  }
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
  // What the other will sweep next: kShuntSweep m of its route from where it is (nothing when it
  // has no route).
  std::vector<controller::ConvexPolygon> sweep;
  if (other.route.size() >= 2) {
    const double end = std::min(other.route_s.back(), other.route_progress + kShuntSweep);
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
  // seed 8) and by kShuntRobotClearance where it ends.
  auto feasible = [&](const controller::Vec2& dir, double length) {
    for (int i = 1;; ++i) {
      const double d = std::min(0.2 * i, length);
      const controller::Vec2 q = here + d * dir;
      const controller::Pose2 pose{q.x(), q.y(), r.pose.heading};
      if (solid_.At(pose, r.length, r.width) < kShuntWallClearance ||
          !ClearOfRobots(r, pose, kShuntPathClearance)) {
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
           ClearOfRobots(r, to, kShuntRobotClearance);
  };
  // Best: the shortest move that takes its footprint kShuntSweepClearance clear of the other's
  // way, sideways (pulling over to a wall of a wide corridor: a move along its axis only shifts a
  // head-on meeting by metres) or along its axis. Where none does, the move along its axis that
  // takes it farthest from the other, by kShuntGain at least.
  std::optional<controller::Pose2> best;
  double best_length = kInf;
  if (!sweep.empty() && sweep_clearance(r.pose) < kShuntSweepClearance) {
    for (const controller::Vec2& dir : {side, controller::Vec2(-side), axis, controller::Vec2(-axis)}) {
      const bool across = dir.dot(axis) == 0.0;
      for (const double length : across ? std::span<const double>(kSidestepLengths)
                                        : std::span<const double>(kShuntLengths)) {
        if (length >= best_length) break;
        const controller::Vec2 end = here + length * dir;
        const controller::Pose2 to{end.x(), end.y(), r.pose.heading};
        if (sweep_clearance(to) < kShuntSweepClearance || !feasible(dir, length)) continue;
        best = to;
        best_length = length;
        break;
      }
    }
    if (best) return best;
  }
  double best_gain = kShuntGain;
  for (const controller::Vec2& dir : {axis, controller::Vec2(-axis)}) {
    for (const double length : kShuntLengths) {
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
  Event(now, r.id, r.job_id,
        "deadlock with " + other.id + ": makes way, " + Fmt(std::abs(by)) + " m " +
            (sideways ? (by >= 0.0 ? "to its left" : "to its right")
                      : (by >= 0.0 ? "ahead" : "back")));
  MoveStraight(r, to, other.id, other.pose, now);
}

void JobManager::MoveStraight(ManagedRobot& r, const controller::Pose2& to,
                              const std::string& for_id, const controller::Pose2& for_pose,
                              double now) {
  if (r.leg != Leg::kBackOff) {
    r.resume_leg = r.leg;
    r.resume_destination = r.destination;
    r.resume_pending = r.pending;
  }
  r.leg = Leg::kBackOff;
  r.destination.clear();
  r.pending = false;
  r.shunt = to;
  r.shunt_for = for_id;  // empty: nobody to wait for at its end, it resumes at once
  r.shunt_other_pose = for_pose;
  r.shunt_until = -1.0;
  r.progress_pose = r.pose;
  r.progress_time = now;
  const controller::Pose2 from = r.pose;
  coordinator_.SendTo(r.id, from, to, RouteEnds{to, to});
  FollowRoute(r, {from, to}, now);
}

void JobManager::BreakWaitCycles(double now) {
  // Waiting: for a chain of sections (kept out by BlockedBy) or for a place (kept out by the robot
  // that takes it, PlaceTakenBy). A cart waiting for clean_pickup_02 stood with its corner in the
  // junction that the cart going there waited for (30 jobs, seed 9, with the main corridor's
  // parking junctions): a cycle through a place.
  auto waiting = [&](const ManagedRobot& x) {
    return x.section_wait || (x.pending && Driving(x.leg));
  };
  auto keeper = [&](const ManagedRobot& x) -> ManagedRobot* {
    std::string id;
    if (x.section_wait) {
      id = reservations_.BlockedBy(x.id);
    } else if (const ManagedRobot* o = PlaceTakenBy(x, x.destination)) {
      id = o->id;
    }
    auto it = robots_.find(id);
    return it == robots_.end() ? nullptr : &it->second;
  };
  for (auto& [id, r] : robots_) {
    if (!waiting(r)) {
      r.wait_since = -1.0;
    } else if (r.wait_since < 0.0) {
      r.wait_since = now;
    }
  }
  auto weight = [&](const ManagedRobot& x) {
    auto it = jobs_.find(x.job_id);
    return it == jobs_.end() || IsFinal(it->second.state) ? 0.0 : Weight(it->second);
  };
  for (auto& [id, r] : robots_) {
    if (!r.section_wait || now - r.wait_since < s_.stuck_time) continue;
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
    std::string others;
    for (ManagedRobot* m : cycle) {
      if (m != first) others += (others.empty() ? "" : ", ") + m->id;
      m->wait_since = now;
    }
    // A robot of the cycle waiting for a place keeps the section it stands in (SendRobot): that
    // grant is what keeps `first` out, so it goes (the robot stands still; the stuck watch moves
    // it if it is in the way). A bed at lift_a in the lift lobby junction waited for bay_12, where
    // the cart waiting for the lobby stood, for an hour (greedy, one-lane main corridor, seed 13).
    for (ManagedRobot* m : cycle) {
      if (m->pending && m != first) reservations_.ReleaseAll(m->id);
    }
    if (first == nullptr || !reservations_.GrantFirst(first->id)) continue;
    ++deadlocks_resolved_;
    Event(now, first->id, first->job_id, "waits in a cycle with " + others + ": goes first");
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
  for (const auto& [id, o] : robots_) {
    if (id == r.id || o.removed) continue;
    const controller::DistanceResult d = controller::Distance(
        footprint, controller::ConvexPolygon::Rectangle(o.pose, o.length, o.width));
    if (d.overlap || d.distance < clearance) return false;
  }
  return true;
}

std::optional<controller::Pose2> JobManager::BackOut(const ManagedRobot& r) const {
  if (r.pending || r.section_wait || r.shunt) return std::nullopt;
  const double here_clear = solid_.At(r.pose, r.length, r.width);
  if (here_clear >= kBackOutNearWall) return std::nullopt;
  const controller::Vec2 axis(std::cos(r.pose.heading), std::sin(r.pose.heading));
  // The way it was going: along its route from where it is.
  double ahead = 1.0;
  if (r.route.size() >= 2) {
    const controller::Pose2 next = PoseAlong(r.route, r.route_s, r.route_progress + 0.5);
    ahead = (next.x - r.pose.x) * axis.x() + (next.y - r.pose.y) * axis.y() >= 0.0 ? 1.0 : -1.0;
  }
  for (const double sign : {-ahead, ahead}) {
    for (const double length : kBackOutLengths) {
      bool ok = true;
      controller::Pose2 end = r.pose;
      for (int i = 1; ok; ++i) {
        const double d = std::min(0.1 * i, length);
        end = {r.pose.x + sign * d * axis.x(), r.pose.y + sign * d * axis.y(), r.pose.heading};
        ok = solid_.At(end, r.length, r.width) > 0.0;
        if (d >= length) break;
      }
      // Out of the squeeze: clearly farther from the walls where it ends, and clear of robots.
      ok = ok && solid_.At(end, r.length, r.width) >= here_clear + kBackOutGain;
      if (ok && ClearOfRobots(r, end, kShuntRobotClearance)) return end;
    }
  }
  return std::nullopt;
}

void JobManager::Unstick(ManagedRobot& r, const controller::Pose2& to, double now) {
  Event(now, r.id, r.job_id,
        "stuck for " + Fmt(s_.stuck_time) + " s against a wall: backs out " +
            Fmt(Distance(r.pose, to)) + " m straight, then replans");
  MoveStraight(r, to, "", r.shunt_other_pose, now);
}

ManagedRobot* JobManager::FirstOnRoute(const ManagedRobot& r) {
  if (r.route.size() < 2) return nullptr;
  const double end = std::min(r.route_s.back(), r.route_progress + kBlockerLookahead);
  for (double s = r.route_progress; s <= end; s += 0.25) {
    const controller::ConvexPolygon swept =
        controller::ConvexPolygon::Rectangle(PoseAlong(r.route, r.route_s, s), r.length, r.width);
    for (auto& [oid, o] : robots_) {
      if (oid == r.id || o.removed || Distance(r.pose, o.pose) > s_.wait_for_range) continue;
      const controller::DistanceResult d = controller::Distance(
          swept, controller::ConvexPolygon::Rectangle(o.pose, o.length, o.width));
      if (d.overlap || d.distance < kBlockerClearance) return &o;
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
    if (r.section_wait && !r.pending && Driving(r.leg) && r.mode != RobotMode::kPaused &&
        r.mode != RobotMode::kOffline && r.mode != RobotMode::kError) {
      const std::optional<RobotView> view = coordinator_.Robot(id);
      const bool on_way = view && (view->activity == Activity::kDriving ||
                                   view->activity == Activity::kTurning ||
                                   view->activity == Activity::kNoRoute);
      if (!on_way || Distance(r.pose, r.progress_pose) > s_.stuck_distance) {
        r.progress_pose = r.pose;
        r.progress_time = now;
        continue;
      }
      if (now - r.progress_time < s_.stuck_time) continue;
      r.progress_pose = r.pose;
      r.progress_time = now;
      if (const std::optional<controller::Pose2> wait = BetterWaitPose(r)) {
        Event(now, id, r.job_id,
              "does not get to its wait pose: waits for " +
                  r.chains[r.chain].passages.front().section + " elsewhere");
        Drive(r, *wait, "");
      } else {
        coordinator_.Stop(id);  // waits where it stands
      }
      continue;
    }
    if (!Driving(r.leg) || r.pending || r.section_wait || r.mode == RobotMode::kPaused ||
        r.mode == RobotMode::kOffline || r.mode == RobotMode::kError) {
      r.progress_pose = r.moved_pose = r.pose;
      r.progress_time = r.moved_time = now;
      continue;
    }
    if (Distance(r.pose, r.moved_pose) > s_.stuck_distance) {
      r.moved_pose = r.pose;
      r.moved_time = now;
    }
    // Progress: it moved, or turned (a turn in place moves the C.G. by millimetres), but turning
    // alone only for 2 stuck_time: a cart in clean supply swung +-35 degrees in place for the rest
    // of the run, never stuck (greedy, 30 jobs, seed 17).
    const bool turned =
        std::abs(controller::WrapAngle(r.pose.heading - r.progress_pose.heading)) > kStuckTurn &&
        now - r.moved_time < 2.0 * s_.stuck_time;
    if (Distance(r.pose, r.progress_pose) > s_.stuck_distance || turned) {
      r.progress_pose = r.pose;
      r.progress_time = now;
      continue;
    }
    if (now - r.progress_time < s_.stuck_time) continue;
    // Stuck while it has no job, at a parking or charging place: it stays there, out of the way
    // (an idle bed docking out of charger_01 to back off, and the bed with a patient in front of
    // the alcove, held each other for an hour: 30 jobs, seed 4).
    if (const map::Place* at = StandingAt(r);
        at != nullptr && r.job_id.empty() &&
        (at->kind == map::PlaceKind::kParking || at->kind == map::PlaceKind::kCharger)) {
      bool free = true;
      for (const auto& [oid, o] : robots_) {
        free = free && (oid == id || (o.destination != at->name && StandingAt(o) != at));
      }
      if (free) {
        Event(now, id, "", "stuck: stays at " + at->name + ", out of the way");
        coordinator_.Stop(id);
        DropRoute(r);
        r.shunt.reset();
        r.leg = Leg::kNone;
        r.destination = at->name;
        r.progress_pose = r.pose;
        r.progress_time = now;
        continue;
      }
    }
    // Stuck. What does it wait for? The first robot within wait_for_range on the next metres of
    // its route (a bed granted the lobby door stood before the bed in it, and backed off for a
    // cart beside it, the nearest, every 20 s); else the nearest.
    ManagedRobot* blocker = nullptr;
    double nearest = s_.wait_for_range;
    for (auto& [oid, o] : robots_) {
      if (oid == id || o.removed) continue;
      const double d = Distance(r.pose, o.pose);
      if (d < nearest) {
        nearest = d;
        blocker = &o;
      }
    }
    ManagedRobot* ahead = FirstOnRoute(r);
    if (ahead != nullptr) blocker = ahead;
    r.progress_pose = r.pose;
    r.progress_time = now;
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
      Event(now, id, r.job_id, "stuck for " + Fmt(s_.stuck_time) + " s with no robot near: replans");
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
    const bool can_yield = Driving(blocker->leg) && !blocker->pending && !blocker->section_wait &&
                           blocker->mode != RobotMode::kPaused;
    const bool r_back_off_failed = r.leg == Leg::kBackOff && blocker->leg != Leg::kBackOff;
    const bool blocker_back_off_failed =
        blocker->leg == Leg::kBackOff && blocker->yield_for == r.id &&
        Distance(blocker->pose, blocker->yield_pose) < s_.stuck_distance;
    if (!blocker_back_off_failed && can_yield &&
        (weight(*blocker) < weight(r) || r_back_off_failed)) {
      yielder = blocker;
    }
    // A blocker waiting for a section that r holds or stands in is in the way of the robot it waits
    // for: it makes way, whatever its job (it holds nothing to give up; r yielding would still
    // stand in the section). A cart waiting at the cross corridor's mouth held a bed coming up it
    // for ten minutes, the bed backing off to the same charger behind the cart every 20 s.
    if (blocker->section_wait && !blocker->pending && Driving(blocker->leg) &&
        blocker->mode != RobotMode::kPaused && WaitsFor(*blocker, r.id)) {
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
        !InsideChain(r, r.chain) && blocker->section_wait && !blocker->pending &&
        WaitsFor(*blocker, r.id) && blocker->let_first != r.id) {
      reservations_.ReleaseAll(r.id);
      r.chain_asked = false;
      if (reservations_.GrantFirst(blocker->id)) {
        r.let_first = blocker->id;
        ++deadlocks_resolved_;
        Event(now, id, r.job_id,
              "stuck behind " + blocker->id + ", which waits for " +
                  Names(r.chains[r.chain].passages) + ": lets it go first");
        continue;
      }
    }
    // A blocker that waits (for a section or a place) and stands in r's way makes way where a
    // straight move takes it off r's way: it makes no progress where it stands anyway. A cart
    // waiting for the junction before parking_01 held the bed docking out of it for an hour, the
    // bed "backing off" every 20 s from inside the alcove (30 jobs, seed 5).
    const bool blocker_waits = (blocker->section_wait || blocker->pending) &&
                               Driving(blocker->leg) && blocker->mode != RobotMode::kPaused;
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
          w.section_wait && !w.pending ? BetterWaitPose(w) : std::nullopt;
      if (wait) {
        ++deadlocks_resolved_;
        Event(now, w.id, w.job_id,
              "deadlock with " + r.id + ": waits for " + w.chains[w.chain].passages.front().section +
                  " off its way");
        Drive(w, *wait, "");
        continue;
      }
    }
    if (yielder == &r && blocker_back_off_failed) {
      // r takes its turn: the blocker goes back to what it was doing.
      Event(now, blocker->id, blocker->job_id,
            "resumes " + std::string(ToString(blocker->resume_leg)) + " " +
                blocker->resume_destination + " while " + r.id + " yields");
      SendRobot(*blocker, blocker->resume_leg, blocker->resume_destination, now);
    }
    const ManagedRobot& other = yielder == &r ? *blocker : r;
    yielder->yield_for = other.id;
    yielder->yield_pose = yielder->pose;
    // Make way by a straight move where one does (no turn, which the other may stand in the way
    // of: beds sent to a parking place behind them stood for an hour, each in the other's sweep).
    if (const std::optional<controller::Pose2> to = ShuntFor(*yielder, other)) {
      ++deadlocks_resolved_;
      Shunt(*yielder, other, *to, now);
      if (yielder != &r && r.leg == Leg::kBackOff) {
        Event(now, r.id, r.job_id, "resumes " + std::string(ToString(r.resume_leg)) + " " +
                                       r.resume_destination + " while " + yielder->id + " makes way");
        r.shunt.reset();
        SendRobot(r, r.resume_leg, r.resume_destination, now);
      }
      continue;
    }
    // Back off to the nearest free parking-like place at least 4 m from the other robot.
    std::optional<std::string> refuge;
    double best = kInf;
    for (const map::Place& p : facility_.places) {
      if (p.kind != map::PlaceKind::kParking && p.kind != map::PlaceKind::kCharger) continue;
      bool taken = false;
      for (const auto& [oid, o] : robots_) {
        if (oid != yielder->id && !o.removed &&
            (o.destination == p.name || Distance(o.pose, p.pose) < 1.0)) {
          taken = true;
        }
      }
      if (taken || Distance(p.pose, other.pose) < 4.0) continue;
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
      if (yielder->leg == Leg::kBackOff && yielder->destination == p.name) continue;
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
      if (Driving(o.leg) && !o.pending && o.mode != RobotMode::kPaused) {
        if (const std::optional<controller::Pose2> to = ShuntFor(o, *yielder)) {
          o.yield_for = yielder->id;
          o.yield_pose = o.pose;
          Shunt(o, *yielder, *to, now);
          continue;
        }
      }
      Event(now, yielder->id, yielder->job_id,
            "deadlock with " + other.id + ": no free place to back off to, replans");
      Replan(*yielder, now);
      continue;
    }
    Event(now, yielder->id, yielder->job_id,
          "deadlock with " + other.id + ": backs off to " + *refuge);
    if (yielder->leg != Leg::kBackOff) {
      yielder->resume_leg = yielder->leg;
      yielder->resume_destination = yielder->destination;
      yielder->resume_pending = yielder->pending;
    }
    yielder->shunt.reset();
    SendRobot(*yielder, Leg::kBackOff, *refuge, now);
    yielder->progress_time = now;
    if (yielder != &r && r.leg == Leg::kBackOff) {
      // The other backs off now: r goes back to what it was doing.
      Event(now, r.id, r.job_id, "resumes " + std::string(ToString(r.resume_leg)) + " " +
                                     r.resume_destination + " while " + yielder->id + " backs off");
      r.shunt.reset();
      SendRobot(r, r.resume_leg, r.resume_destination, now);
    }
  }
}

void JobManager::Update(Time at, std::span<const RobotReport> reports) {
  const double now = Seconds(at);
  unknown_reports_.clear();
  for (const RobotReport& report : reports) {
    auto it = robots_.find(report.id);
    if (it == robots_.end()) {
      unknown_reports_.push_back(report.id);
      continue;
    }
    ManagedRobot& r = it->second;
    const bool first_report = r.last_report < 0.0;
    r.pose = report.pose;
    r.state_of_charge = report.state_of_charge;
    r.last_report = now;
    if (first_report && r.mode == RobotMode::kIdle && r.leg == Leg::kNone && r.job_id.empty() &&
        !report.fault) {
      // A robot that joins where it stands, not at its home (the server found it in a corridor):
      // it goes home, out of the others' way. Idle in a one-lane corridor, it kept a cart from its
      // first job for good (`wardfleet demo --jobs 1 --seed 7`).
      Free(r, now);
    }
    if (r.mode == RobotMode::kOffline) {
      Event(now, r.id, "", "back online");
      BackInTheFleet(r, /*on_floor=*/!report.fault, now);
    }
    if (report.fault && r.mode != RobotMode::kError) {
      coordinator_.Stop(r.id);
      TakeBack(r, "robot " + r.id + " reports a fault", now);
      SetMode(r, RobotMode::kError, now);
      if (!r.removed) AlarmIfInTheWay(r, r.id + " reports a fault", now);
    } else if (!report.fault && r.mode == RobotMode::kError) {
      Event(now, r.id, "", "fault cleared");
      BackInTheFleet(r, /*on_floor=*/true, now);
    }
  }
  if (first_update_ < 0.0) first_update_ = now;
  for (auto& [id, r] : robots_) {
    const double since = r.last_report >= 0.0 ? r.last_report : first_update_;
    if (r.mode != RobotMode::kOffline && now - since > s_.offline_timeout) {
      coordinator_.Stop(id);
      TakeBack(r, "robot " + id + " offline (no report for " + Fmt(now - since) + " s)", now);
      const bool was_error = r.mode == RobotMode::kError;
      SetMode(r, RobotMode::kOffline, now);
      if (!was_error && !r.removed) AlarmIfInTheWay(r, id + " offline", now);
    }
  }
  // Arrivals, and sends that waited for their place.
  for (auto& [id, r] : robots_) {
    if (r.mode == RobotMode::kOffline || r.mode == RobotMode::kPaused ||
        r.mode == RobotMode::kError) {
      continue;
    }
    if (r.pending) {
      Replan(r, now);
      continue;
    }
    if (!Driving(r.leg)) continue;
    const std::optional<RobotView> view = coordinator_.Robot(id);
    if (r.there_already || (view && view->activity == Activity::kArrived)) OnArrival(r, now);
  }
  // Charging: leave when charged; idle robots low on battery go to a charger.
  for (auto& [id, r] : robots_) {
    if (r.leg == Leg::kCharge && r.state_of_charge >= s_.charge_target) {
      Event(now, id, "", "charged (" + Fmt(100.0 * r.state_of_charge) + " %)");
      Free(r, now);
    } else if (r.mode == RobotMode::kIdle && (r.leg == Leg::kNone || r.leg == Leg::kHome) &&
               r.state_of_charge < s_.charge_threshold) {
      const map::Place* home = facility_.FindPlace(r.home);
      if (home != nullptr && home->kind == map::PlaceKind::kCharger) {
        // Its home is a charger: it charges there.
        if (r.leg == Leg::kNone) r.leg = Leg::kCharge;
        SetMode(r, RobotMode::kCharging, now);
        continue;
      }
      if (const std::optional<std::string> charger = FreeCharger(r)) {
        SetMode(r, RobotMode::kCharging, now);
        SendRobot(r, Leg::kToCharger, *charger, now);
      }
    }
  }
  WatchSections(now);
  AllocateJobs(now);
  WatchProgress(now);
}

}  // namespace wardfleet::fleet
