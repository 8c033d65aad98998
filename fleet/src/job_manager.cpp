#include "wardfleet/fleet/job_manager.hpp"

// The robot lifecycle (job_manager.hpp): robots, jobs and their legs, staff actions, allocation,
// charging and the cycle, and the transitions the traffic rules (section_traffic.cpp) and the
// deadlock resolution (pairwise_deadlock.cpp) act through (FleetOps).

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "job_manager_detail.hpp"
#include "wardfleet/controller/checks.hpp"

namespace wardfleet::fleet {

using namespace job_detail;

void JobManagerSettings::Validate() const {
  allocation.Validate();
  constexpr const char* kOwner = "JobManagerSettings";
  controller::RequirePositive(kOwner, "allocation_period", allocation_period);
  controller::RequirePositive(kOwner, "offline_timeout", offline_timeout);
  controller::RequirePositive(kOwner, "standing_at", standing_at);
  section_use.Validate();
  deadlock.Validate();
  if (comfort) comfort->Validate();
  if (!(charge_threshold >= 0.0 && charge_threshold < charge_target && charge_target <= 1.0)) {
    throw std::invalid_argument(
        "job manager settings: charge_threshold = " + std::to_string(charge_threshold) +
        " and charge_target = " + std::to_string(charge_target) +
        " must satisfy 0 <= threshold < target <= 1");
  }
}

JobManager::JobManager(const map::Facility& facility, Coordinator& coordinator, JobStore* store,
                       TravelTimeFn travel, JobManagerSettings settings)
    : facility_(facility),
      solid_(facility),
      coordinator_(coordinator),
      store_(store),
      travel_(std::move(travel)),
      s_(std::move(settings)) {
  s_.Validate();
  if (!travel_) throw std::invalid_argument("job manager: no travel time function");
  FleetOps& ops = *this;
  traffic_ = std::make_unique<SectionTraffic>(
      ops,
      s_.reserve_sections ? NarrowSections(facility, s_.sections) : std::vector<NarrowSection>{},
      s_.sections, s_.section_use);
  deadlock_ = MakePairwiseResolution(ops, *traffic_, s_.deadlock);
}

JobStore& JobManager::Store() const {
  if (store_ == nullptr) {
    throw std::invalid_argument("this fleet has no job store: it takes no jobs");
  }
  return *store_;
}

void JobManager::AddRobot(const std::string& id, const RobotModel& model, const std::string& home) {
  if (store_ == nullptr) {
    throw std::invalid_argument("robot '" + id +
                                "': this fleet has no job store, so no job robots");
  }
  if (robots_.count(id) > 0) throw std::invalid_argument("robot '" + id + "' is added twice");
  map::RequirePlace(facility_, home);
  for (const auto& [other, r] : robots_) {
    if (r.home == home) {
      throw std::invalid_argument("robot '" + id + "': home '" + home + "' is robot '" + other +
                                  "''s home already");
    }
  }
  AddManaged(id, model, home);
}

void JobManager::AddGoToRobot(const std::string& id, const RobotModel& model) {
  if (robots_.count(id) > 0) throw std::invalid_argument("robot '" + id + "' is added twice");
  AddManaged(id, model, "");
}

void JobManager::AddManaged(const std::string& id, const RobotModel& model,
                            const std::string& home) {
  // Asked for section_use.lookahead before a chain, a robot refused it must still be able to stop
  // at its wait pose (half its length plus kSectionClearance before the entry) with a metre to
  // spare.
  const double needed = 0.5 * model.geometry.length + kSectionClearance + 1.0;
  if (s_.reserve_sections && s_.section_use.lookahead < needed) {
    throw std::invalid_argument(
        "SectionUseSettings.lookahead = " + controller::FormatNumber(s_.section_use.lookahead) +
        " m is too short for robot '" + id + "' (" +
        controller::FormatNumber(model.geometry.length) + " m long): at least " +
        controller::FormatNumber(needed) + " m (half its length + 0.6 m + 1 m to stop)");
  }
  coordinator_.AddRobot(id, model);
  ManagedRobot r;
  r.id = id;
  r.kind = model.kind;
  r.length = model.geometry.length;
  r.width = model.geometry.width;
  r.symmetric = std::abs(model.geometry.l_f - model.geometry.l_r) < 1e-9;
  r.home = home;
  // Where it is until it reports: at its home (a robot that takes no jobs has none).
  if (!home.empty()) r.pose = map::RequirePlace(facility_, home).pose;
  const ManagedRobot& added = robots_.emplace(id, std::move(r)).first->second;
  traffic_->Add(added);
  deadlock_->Add(added);
}

void JobManager::GoTo(const std::string& robot_id, const std::string& place, Time at) {
  const double now = Seconds(at);
  ManagedRobot& r = Find(robot_id);
  map::RequirePlace(facility_, place);
  if (!r.job_id.empty()) {
    throw std::invalid_argument("robot " + robot_id + " is doing job " + r.job_id +
                                ": cancel the job before sending it elsewhere");
  }
  r.go_to = place;
  if (auto* paused = std::get_if<mode::Paused>(&r.state)) {
    // Resumed, it goes there.
    paused->was = RobotMode::kWorking;
    paused->resume = Errand{Leg::kGoTo, place};
    return;
  }
  // It goes when it is back (BackInTheFleet), or when it first reports (until then its pose is
  // not known).
  if (r.out_of_service() || !r.last_report) return;
  SetComfort(r, false);
  SetMode(r, RobotMode::kWorking, now);
  SendRobot(r, Leg::kGoTo, place, now);
  allocation_due_ = true;
}

ManagedRobot& JobManager::Find(const std::string& id) {
  auto it = robots_.find(id);
  if (it == robots_.end()) throw std::invalid_argument("unknown robot '" + id + "'");
  return it->second;
}

bool JobManager::ClaimedByOthers(const std::string& id, const map::Place& place) const {
  for (const ManagedRobot& o : OthersOnFloor(id)) {
    if (o.destination() == place.name || Distance(o.pose, place.pose) < 1.0) return true;
  }
  return false;
}

const ManagedRobot& JobManager::Robot(const std::string& id) const {
  auto it = robots_.find(id);
  if (it == robots_.end()) throw std::invalid_argument("unknown robot '" + id + "'");
  return it->second;
}

std::vector<FleetEvent> JobManager::TakeEvents() { return std::exchange(events_, {}); }

void JobManager::Event(double now, const std::string& robot, const std::string& job, EventWhat what,
                       bool alarm) {
  events_.push_back(FleetEvent{TimeAt(now), robot, job, std::move(what), alarm});
}

Job& JobManager::Apply(const std::string& job_id, JobState to, double now, const std::string& cause,
                       const Actor& actor, const std::string& robot_id) {
  // The store first: only a committed change is acted on.
  Job stored = Store().Apply(job_id, to, TimeAt(now), cause, actor, robot_id);
  Job& job = jobs_[job_id];
  job = std::move(stored);
  if (IsFinal(job.state)) open_.erase(job_id);
  Event(now, job.robot_id.empty() ? robot_id : job.robot_id, job_id, event::JobChanged{to, cause});
  return job;
}

const map::Place* JobManager::StandingAt(const ManagedRobot& r) const {
  if (r.takes_no_place()) return nullptr;
  for (const map::Place& p : facility_.places) {
    if (Distance(r.pose, p.pose) < s_.standing_at) return &p;
  }
  return nullptr;
}

bool JobManager::InRoomOf(const ManagedRobot& r, const std::string& place) const {
  if (r.takes_no_place()) return false;
  const map::Place* p = facility_.FindPlace(place);
  if (p == nullptr || p->room.empty()) return false;
  int places = 0;
  for (const map::Place& q : facility_.places) places += q.room == p->room ? 1 : 0;
  if (places != 1) return false;  // a supply room with two pickups takes two robots
  const map::Area* room = facility_.FindRoom(p->room);
  return room != nullptr && map::PolygonContains(room->polygon, {r.pose.x, r.pose.y});
}

void JobManager::SetMode(ManagedRobot& r, RobotMode mode, double now) {
  if (r.mode() == mode) return;
  if (r.mode() == RobotMode::kWorking && r.working_since) {
    r.working_time += now - Seconds(*r.working_since);
    r.working_since.reset();
  }
  if (mode == RobotMode::kWorking) r.working_since = TimeAt(now);
  Event(now, r.id, r.job_id, event::ModeChanged{r.mode(), mode});
  r.state = ModeOf(mode);
}

void JobManager::SendRobot(ManagedRobot& r, Leg leg, std::string place, double now) {
  if (leg != Leg::kBackOff && (leg != r.leg() || place != r.destination())) {
    traffic_->NewLeg(r.id);
  }
  deadlock_->NewLeg(r, leg, TimeAt(now));
  const bool was_waiting = r.pending();
  // The new task, not yet waiting: a leg to a place ends any straight move; a back-off goes back
  // to what it was doing before it (a back-off already), else to what it is doing now.
  r.task = leg == Leg::kBackOff
               ? Task{task::BackingOff{place, false, std::nullopt, r.errand_after_back_off()}}
               : TaskOn(leg, place);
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
      Event(now, r.id, r.job_id, event::HomeTaken{place, other->id, nearest->name});
      SendRobot(r, Leg::kHome, nearest->name, now);
      return;
    }
  }
  if (const ManagedRobot* other = PlaceTakenBy(r, place)) {
    if (!was_waiting) Event(now, r.id, r.job_id, event::PlaceTaken{place, other->id});
    if (auto* g = std::get_if<task::Going>(&r.task)) g->waiting = true;
    if (auto* b = std::get_if<task::BackingOff>(&r.task)) b->waiting = true;
    coordinator_.Stop(r.id);
    DropRoute(r, /*keep_inside=*/true);  // it holds still: only a section it stands in is its own
    return;
  }
  const map::Place& p = map::RequirePlace(facility_, place);
  // Already there (a cart given a job whose pickup is the bay it has just unloaded at): arrived.
  // A route of 0 m was never seen arrived, and the cart stood "driving" for 90 minutes (30 jobs,
  // seed 6). "There" is where the coordinator counts a robot arrived (its goal tolerances), not a
  // tighter rule of its own: with 0.1 m and 0.1 rad here, a cart that had arrived at bay_04 0.1 m
  // off its pose and was sent there again for its next pickup got a 0.1 m docking move, stood 20 s
  // and was counted stuck (generated grid floor, 30 jobs, seed 3).
  const controller::Pose2 goal = GoalAt(r, p);
  const CoordinatorSettings& arrival = coordinator_.settings();
  if (leg != Leg::kBackOff && Distance(r.pose, goal) <= arrival.goal_position_tolerance &&
      std::abs(controller::WrapAngle(r.pose.heading - goal.heading)) <=
          arrival.goal_heading_tolerance) {
    Event(now, r.id, r.job_id, event::Sent{leg, place, 0.0, /*there_already=*/true, std::nullopt});
    coordinator_.Stop(r.id);
    DropRoute(r);
    // It arrives in the next Update (the caller may still move its job on).
    if (auto* g = std::get_if<task::Going>(&r.task)) g->there = true;
    return;
  }
  const planner::Route route = Drive(r, goal, place);
  event::Sent sent{leg, place, route.length, false, std::nullopt};
  if (!route.ok()) sent.no_route = route.status;
  Event(now, r.id, r.job_id, std::move(sent));
  FollowRoute(r, route.ok() ? route.poses : std::vector<controller::Pose2>{}, now);
}

const ManagedRobot* JobManager::PlaceTakenBy(const ManagedRobot& r,
                                             const std::string& place) const {
  if (place.empty()) return nullptr;
  for (const auto& [id, other] : robots_) {
    const map::Place* at = StandingAt(other);
    // A robot backing off (to a refuge, or by a straight move) keeps the place it goes back to: a
    // bed backing out of a squeeze on its way to radiology came back to find it given to a bed
    // in room 17, and the two stood (one-lane main corridor, seed 2).
    const task::BackingOff* back_off = other.back_off();
    const bool returning =
        back_off != nullptr && back_off->then.place == place && !back_off->then.waiting;
    const bool going = (other.destination() == place && !other.pending()) || returning;
    if (id == r.id || (!going && (at == nullptr || at->name != place) && !InRoomOf(other, place))) {
      continue;
    }
    if (other.takes_no_place()) continue;
    return &other;
  }
  return nullptr;
}

void JobManager::Replan(ManagedRobot& r, double now) {
  // A straight move (a shunt, a back-out) has no place to plan to again: the leg it came from.
  if (const task::BackingOff* b = r.back_off(); b != nullptr && b->refuge.empty()) {
    const Errand then = b->then;
    SendRobot(r, then.leg, then.place, now);
    return;
  }
  SendRobot(r, r.leg(), r.destination(), now);
}

bool JobManager::AnyHeading(const ManagedRobot& r, const map::Place& p) const {
  return p.kind == map::PlaceKind::kParking && r.symmetric;
}

controller::Pose2 JobManager::GoalAt(const ManagedRobot& r, const map::Place& p) const {
  // A parking place asks no heading of a robot that drives the same either way round: it parks
  // facing the way it comes (the direction from where it is to the place's approach, or to the
  // place), or, from within 2 m, the way it faces. A cart told to park out of a bed's way in the
  // alcove beside it first turned round in the one-lane corridor, into the junction the bed held,
  // and the two stood for good (e2e crossing, session 18). A charger keeps its heading (its
  // contacts are on one side), and so does every other kind of place.
  controller::Pose2 goal = p.pose;
  if (!AnyHeading(r, p)) return goal;
  const controller::Vec2 to = (p.approach ? *p.approach : controller::Vec2(p.pose.x, p.pose.y)) -
                              controller::Vec2(r.pose.x, r.pose.y);
  const controller::Vec2 axis(std::cos(p.pose.heading), std::sin(p.pose.heading));
  const double way = to.norm() > 2.0
                         ? to.dot(axis)
                         : std::cos(controller::WrapAngle(r.pose.heading - p.pose.heading));
  if (way < 0.0) goal.heading = controller::WrapAngle(p.pose.heading + M_PI);
  return goal;
}

controller::Pose2 JobManager::GoalAt(const ManagedRobot& r, const std::string& place) const {
  return GoalAt(r, map::RequirePlace(facility_, place));
}

RouteEnds JobManager::EndsFor(const ManagedRobot& r, const std::string& place) const {
  RouteEnds ends;
  if (r.comfort) ends.lead = s_.patient_lead;  // a patient aboard
  if (!place.empty()) {
    const map::Place& p = map::RequirePlace(facility_, place);
    if (p.approach)
      ends.enter_via = controller::Pose2{p.approach->x(), p.approach->y(), GoalAt(r, p).heading};
  }
  // Standing in a place with an approach: on the straight line between the two (within a few
  // decimetres and degrees), and not at the approach already.
  constexpr double kOffLine = 0.35, kOffHeading = 0.35, kAtApproach = 0.15;
  for (const map::Place& q : facility_.places) {
    if (!q.approach) continue;
    const controller::Vec2 a(q.pose.x, q.pose.y), b = *q.approach, here(r.pose.x, r.pose.y);
    const controller::Vec2 ab = b - a;
    const double t = std::clamp((here - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    // Parked either way round at a place that asks no heading: out at the heading it has.
    double heading = q.pose.heading;
    if (AnyHeading(r, q) && std::abs(controller::WrapAngle(r.pose.heading - heading)) > M_PI / 2) {
      heading = controller::WrapAngle(heading + M_PI);
    }
    if ((a + t * ab - here).norm() > kOffLine || (b - here).norm() < kAtApproach ||
        std::abs(controller::WrapAngle(r.pose.heading - heading)) > kOffHeading) {
      continue;
    }
    ends.leave_via = controller::Pose2{b.x(), b.y(), heading};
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

void JobManager::SetComfort(ManagedRobot& r, bool on) {
  on = on && s_.comfort.has_value() && r.kind == RobotKind::kBed;
  if (on == r.comfort) return;
  r.comfort = on;
  coordinator_.SetDriveLimits(r.id, on ? s_.comfort : std::nullopt);
}

void JobManager::Free(ManagedRobot& r, double now) {
  SetComfort(r, false);
  r.job_id.clear();
  allocation_due_ = true;
  if (r.go_to) {
    // A go-to not yet done (it was offline, in error, or charging when sent): it goes there now.
    SetMode(r, RobotMode::kWorking, now);
    SendRobot(r, Leg::kGoTo, *r.go_to, now);
    return;
  }
  SetMode(r, RobotMode::kIdle, now);
  if (!r.takes_jobs()) {
    // No home: it stays where it is.
    r.task = task::Standing{r.destination()};
    coordinator_.Stop(r.id);
    DropRoute(r);
    return;
  }
  const map::Place& home = map::RequirePlace(facility_, r.home);
  if (Distance(r.pose, home.pose) < 0.5) {
    r.task = task::Standing{r.home};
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
        const bool patient = job.request.kind == JobKind::kPatientTransfer;
        const std::string what =
            why + (patient ? " with the patient aboard" : " with the load aboard");
        Apply(job.id(), JobState::kFailed, now, what, kSystem);
        Event(now, r.id, job.id(), event::LoadAboardAlarm{why, patient, r.pose}, true);
      } else {
        Apply(job.id(), JobState::kQueued, now, why, kSystem);
      }
    } else if (r.leg() == Leg::kReturnLoad || r.leg() == Leg::kAtReturn) {
      Event(now, r.id, r.job_id, event::ReturningLoadAlarm{why}, true);
    }
  }
  if (robots_.count(r.id) > 0) SetComfort(r, false);
  r.job_id.clear();
  r.task = task::Standing{};
  DropRoute(r);
  allocation_due_ = true;
}

void JobManager::AlarmIfInTheWay(ManagedRobot& r, const std::string& what, double now) {
  for (const map::Place& p : facility_.places) {
    const bool aside = p.kind == map::PlaceKind::kParking || p.kind == map::PlaceKind::kCharger;
    if (aside && Distance(r.pose, p.pose) < s_.standing_at) return;
  }
  // Where: the narrow sections it stands in (as the last cycle found them), else its zone or room.
  std::vector<std::string> where = traffic_->reservations().Occupied(r.id);
  const map::Area* zone = facility_.ZoneAt({r.pose.x, r.pose.y});
  if (where.empty() && zone != nullptr) where = {zone->name};
  for (const map::Area& room : facility_.rooms) {
    if (where.empty() && map::PolygonContains(room.polygon, {r.pose.x, r.pose.y})) {
      where = {room.name};
    }
  }
  r.stranded_since = TimeAt(now);
  Event(now, r.id, "", event::InTheWayAlarm{what, r.pose, std::move(where)}, true);
  events_.back().in_the_way = true;
}

void JobManager::BackInTheFleet(ManagedRobot& r, bool on_floor, double now) {
  if (on_floor) r.removed = false;
  r.stranded_since.reset();
  SetMode(r, RobotMode::kIdle, now);
  Free(r, now);
}

void JobManager::Removed(const std::string& robot_id, const Actor& actor, Time at) {
  const double now = Seconds(at);
  ManagedRobot& r = Find(robot_id);
  if (!r.out_of_service()) {
    throw std::invalid_argument("robot " + robot_id + " is " + ToString(r.mode()) +
                                ": only a robot offline or in error is removed from the floor");
  }
  if (r.removed) return;
  r.removed = true;
  r.stranded_since.reset();
  Event(now, r.id, "", event::Removed{r.pose, actor.name});
  allocation_due_ = true;
}

int JobManager::Recover(Time at) {
  const double now = Seconds(at);
  int resumed = 0;
  const bool held = std::exchange(jobs_held_, false);
  const std::vector<Job> unfinished =
      store_ != nullptr ? store_->LoadUnfinished() : std::vector<Job>{};
  for (Job stored : unfinished) {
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
        r.task = task::Staying{Leg::kAtPickup, job.request.pickup};
        break;
      case JobState::kToDropoff:
        SetComfort(r, job.request.kind == JobKind::kPatientTransfer);
        SendRobot(r, Leg::kToDropoff, job.request.dropoff, now);
        break;
      case JobState::kAtDropoff:
        SetComfort(r, job.request.kind == JobKind::kPatientTransfer);
        r.task = task::Staying{Leg::kAtDropoff, job.request.dropoff};
        break;
      default:
        break;
    }
    Event(now, r.id, id, event::JobResumed{job.state});
  }
  if (held) {
    // What their first report would have done, had they not been held (Update): the robots with
    // no job that joined away from their home go home. Sent home before, a bed whose job waited
    // at the pickup drove home while its job said at_pickup.
    for (auto& [id, r] : robots_) {
      if (r.takes_jobs() && r.last_report && r.mode() == RobotMode::kIdle &&
          r.leg() == Leg::kNone && r.job_id.empty()) {
        Free(r, now);
      }
    }
  }
  allocation_due_ = true;
  return resumed;
}

std::optional<Job> JobManager::FindJob(const std::string& id) const {
  if (id.empty()) return std::nullopt;
  if (const auto it = jobs_.find(id); it != jobs_.end()) return it->second;
  return store_ != nullptr ? store_->Find(id) : std::nullopt;
}

JobStore::SubmitResult JobManager::Submit(const JobRequest& request, Time at) {
  const double now = Seconds(at);
  JobStore& store = Store();
  std::vector<RobotKind> kinds;
  for (const auto& [id, r] : robots_) {
    if (r.takes_jobs()) kinds.push_back(r.kind);
  }
  ValidateRequest(request, facility_, at, kinds);
  JobStore::SubmitResult result = store.Submit(request, at);
  if (result.created) {
    const std::string id = result.job.id();
    jobs_[id] = result.job;
    open_.insert(id);
    allocation_due_ = true;
    Event(now, "", id,
          event::Submitted{request.kind, request.pickup, request.dropoff, request.priority,
                           request.requester});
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
    Job done =
        Apply(job_id, JobState::kToDropoff, now,
              std::string(transfer ? "patient aboard" : "loaded") + ", confirmed by " + actor.name,
              actor);
    SetComfort(*r, transfer);  // the patient is aboard
    SendRobot(*r, Leg::kToDropoff, done.request.dropoff, now);
    return done;
  }
  if (job.state == JobState::kAtDropoff && r != nullptr) {
    Job done = Apply(
        job_id, JobState::kCompleted, now,
        std::string(transfer ? "handed over" : "unloaded") + ", confirmed by " + actor.name, actor);
    Free(*r, now);
    return done;
  }
  if (job.state == JobState::kCancelled && r != nullptr && r->leg() == Leg::kAtReturn) {
    Event(now, r->id, job_id, event::LoadTakenOff{transfer, r->destination(), actor.name});
    Free(*r, now);
    return job;
  }
  std::string waiting = "it is not waiting for a confirmation";
  if (job.state == JobState::kCancelled && r != nullptr && r->leg() == Leg::kReturnLoad) {
    waiting = "its robot is still taking the load back to " + r->destination();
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
  if (r.mode() == RobotMode::kPaused) return;
  mode::Paused paused{r.mode(), std::nullopt, false};
  if (task::BackingOff* b = r.back_off()) {
    // A back-off keeps the leg it returns to: resumed, the robot goes back to that leg (before,
    // the pause overwrote it with the back-off, and a shunt's has no place to resume to).
    b->move.reset();
  } else {
    paused.resume = Errand{r.leg(), r.destination()};
  }
  SetMode(r, RobotMode::kPaused, now);
  r.state = std::move(paused);
  coordinator_.Stop(r.id);
}

void JobManager::Resume(const std::string& robot_id, Time at) {
  const double now = Seconds(at);
  ManagedRobot& r = Find(robot_id);
  const mode::Paused* paused = r.paused();
  if (paused == nullptr) return;
  // What it goes back to: the errand it was on, or its back-off's.
  const Errand resume = paused->resume ? *paused->resume : r.errand_after_back_off();
  SetMode(r, paused->was, now);
  if (Driving(resume.leg)) {
    SendRobot(r, resume.leg, resume.place, now);
  } else {
    r.task = TaskOn(resume.leg, resume.place);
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
    if (r.mode() == RobotMode::kPaused || r.mode() == RobotMode::kOffline) continue;
    Pause(id, at);
    std::get<mode::Paused>(r.state).by_emergency = true;
    stopped.push_back(id);
  }
  Event(now, "", "", event::EmergencyStop{zone, static_cast<int>(stopped.size())}, true);
  return stopped;
}

std::vector<std::string> JobManager::ReleaseEmergency(Time at) {
  std::vector<std::string> released;
  for (auto& [id, r] : robots_) {
    if (const mode::Paused* p = r.paused(); p != nullptr && p->by_emergency) {
      Resume(id, at);
      released.push_back(id);
    }
  }
  return released;
}

void JobManager::OnArrival(ManagedRobot& r, double now) {
  if (traffic_->Waiting(r.id)) return;  // at its waiting pose, not at its destination
  if (auto* g = std::get_if<task::Going>(&r.task)) g->there = false;
  DropRoute(r);
  switch (r.leg()) {
    case Leg::kToPickup:
      r.task = task::Staying{Leg::kAtPickup, r.destination()};
      Apply(r.job_id, JobState::kAtPickup, now, "arrived at " + r.destination(), kSystem);
      break;
    case Leg::kToDropoff:
      r.task = task::Staying{Leg::kAtDropoff, r.destination()};
      Apply(r.job_id, JobState::kAtDropoff, now, "arrived at " + r.destination(), kSystem);
      break;
    case Leg::kReturnLoad:
      r.task = task::Staying{Leg::kAtReturn, r.destination()};
      Event(now, r.id, r.job_id, event::BackWithLoad{r.destination()});
      break;
    case Leg::kHome:
      r.task = task::Standing{r.destination()};
      Event(now, r.id, "", event::Parked{r.destination()});
      break;
    case Leg::kGoTo:
      // It stays there (its destination: the place is its own) until sent on.
      r.task = task::Standing{r.destination()};
      r.go_to.reset();
      SetMode(r, RobotMode::kIdle, now);
      allocation_due_ = true;
      Event(now, r.id, "", event::Arrived{r.destination()});
      break;
    case Leg::kToCharger:
      r.task = task::Staying{Leg::kCharge, r.destination()};
      Event(now, r.id, "", event::ChargingAt{r.destination()});
      break;
    case Leg::kBackOff: {
      task::BackingOff& b = *r.back_off();
      const Errand then = b.then;
      if (b.move) {
        // At the shunt's end: it waits until the robot it made way for has moved on (1 m), at
        // most deadlock.shunt_wait, then resumes.
        StraightMove& move = *b.move;
        auto it = robots_.find(move.made_way_for);
        const bool moved = it == robots_.end() || Distance(it->second.pose, move.other_pose) > 1.0;
        if (!move.wait_until) move.wait_until = TimeAt(now + s_.deadlock.shunt_wait);
        if (!moved && now < Seconds(*move.wait_until)) {
          deadlock_->ProgressFrom(r, TimeAt(now));  // waiting, not stuck
          return;
        }
        Event(now, r.id, r.job_id,
              event::BackOffDone{move.made_way_for, /*backed_off_to=*/"", then.leg, then.place});
        SendRobot(r, then.leg, then.place, now);
        break;
      }
      // At the refuge: the refuge is free again, and it goes back to its errand.
      Event(now, r.id, r.job_id,
            event::BackOffDone{/*made_way_for=*/"", b.refuge, then.leg, then.place});
      SendRobot(r, then.leg, then.place, now);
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
    if (ClaimedByOthers(r.id, p)) continue;
    const double d = Distance(r.pose, p.pose);
    if (d < best_d) {
      best_d = d;
      best = p.name;
    }
  }
  return best;
}

void JobManager::AllocateJobs(double now) {
  if (jobs_held_) return;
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
    if (a->request.priority != b->request.priority)
      return a->request.priority > b->request.priority;
    if (a->submitted_at != b->submitted_at) return a->submitted_at < b->submitted_at;
    return a->id() < b->id();
  });
  std::set<std::string> pickups;
  for (const auto& [rid, r] : robots_) {
    pickups.insert(r.destination());
    // Where a working robot stands (an idle one may take the job there itself, and is sent away
    // otherwise: the robot sent there waits for it in SendRobot).
    if (r.mode() == RobotMode::kIdle) continue;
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
    if (!r.takes_jobs() || r.mode() != RobotMode::kIdle || r.pending()) continue;
    if (r.leg() != Leg::kNone && r.leg() != Leg::kHome) continue;
    // On its way home inside an area it holds with another robot, it leaves that area the way it
    // goes before it takes a job: sent elsewhere from there, a bed turned back inside the one-lane
    // corridor against the cart granted behind it, waited there for the way back, and the two
    // stood (ward, seed 8, either end leading).
    if (r.leg() == Leg::kHome && !traffic_->MayTurnBack(id)) continue;
    idle.push_back(IdleRobot{id, r.kind, r.pose, r.state_of_charge});
  }
  if (queued.empty() || idle.empty()) return;
  const AllocationResult result =
      s_.greedy ? AllocateGreedy(TimeAt(now), queued, idle, facility_, travel_, s_.allocation)
                : Allocate(TimeAt(now), queued, idle, facility_, travel_, s_.allocation);
  for (const Assignment& a : result.assignments) {
    ManagedRobot& r = robots_.at(a.robot_id);
    const Job& job = jobs_.at(a.job_id);
    Apply(a.job_id, JobState::kAssigned, now,
          "allocated (pickup in " + FormatFixed(a.estimate.to_pickup, 1) + " s, done in " +
              FormatFixed(Seconds(a.estimate.completion) - now, 1) + " s)",
          Actor{ActorKind::kSystem, "allocator"}, a.robot_id);
    r.job_id = a.job_id;
    SetMode(r, RobotMode::kWorking, now);
    const std::string pickup = job.request.pickup;
    SendRobot(r, Leg::kToPickup, pickup, now);
    Apply(a.job_id, JobState::kToPickup, now, "to " + pickup, kSystem);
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
    const bool first_report = !r.last_report;
    r.pose = report.pose;
    r.state_of_charge = report.state_of_charge;
    r.last_report = TimeAt(now);
    if (first_report && r.mode() == RobotMode::kIdle && r.leg() == Leg::kNone && r.job_id.empty() &&
        !report.fault && (r.go_to || (r.takes_jobs() && !jobs_held_))) {
      // A robot that joins where it stands, not at its home (the server found it in a corridor):
      // it goes home, out of the others' way (a go-to robot sent before it reported goes there).
      // Idle in a one-lane corridor, it kept a cart from its first job for good (`wardfleet demo
      // --jobs 1 --seed 7`).
      Free(r, now);
    }
    if (r.mode() == RobotMode::kOffline) {
      Event(now, r.id, "", event::BackOnline{});
      BackInTheFleet(r, /*on_floor=*/!report.fault, now);
    }
    if (report.fault && r.mode() != RobotMode::kError) {
      coordinator_.Stop(r.id);
      TakeBack(r, "robot " + r.id + " reports a fault", now);
      SetMode(r, RobotMode::kError, now);
      if (!r.removed) AlarmIfInTheWay(r, r.id + " reports a fault", now);
    } else if (!report.fault && r.mode() == RobotMode::kError) {
      Event(now, r.id, "", event::FaultCleared{});
      BackInTheFleet(r, /*on_floor=*/true, now);
    }
  }
  if (first_update_ < 0.0) first_update_ = now;
  for (auto& [id, r] : robots_) {
    const double since = r.last_report ? Seconds(*r.last_report) : first_update_;
    if (r.mode() != RobotMode::kOffline && now - since > s_.offline_timeout) {
      coordinator_.Stop(id);
      TakeBack(r, "robot " + id + " offline (no report for " + FormatFixed(now - since, 1) + " s)",
               now);
      const bool was_error = r.mode() == RobotMode::kError;
      SetMode(r, RobotMode::kOffline, now);
      if (!was_error && !r.removed) AlarmIfInTheWay(r, id + " offline", now);
    }
  }
  // Arrivals, and sends that waited for their place.
  for (auto& [id, r] : robots_) {
    if (r.out_of_service() || r.mode() == RobotMode::kPaused) continue;
    if (r.pending()) {
      Replan(r, now);
      continue;
    }
    if (!Driving(r.leg())) continue;
    const std::optional<RobotView> view = coordinator_.Robot(id);
    if (r.there_already() || (view && view->activity == Activity::kArrived)) OnArrival(r, now);
  }
  // Charging: leave when charged; idle robots low on battery go to a charger.
  for (auto& [id, r] : robots_) {
    if (r.leg() == Leg::kCharge && r.state_of_charge >= s_.charge_target) {
      Event(now, id, "", event::Charged{r.state_of_charge});
      Free(r, now);
    } else if (r.mode() == RobotMode::kIdle && (r.leg() == Leg::kNone || r.leg() == Leg::kHome) &&
               r.state_of_charge < s_.charge_threshold && !(jobs_held_ && r.takes_jobs())) {
      const map::Place* home = facility_.FindPlace(r.home);
      if (home != nullptr && home->kind == map::PlaceKind::kCharger) {
        // Its home is a charger: it charges there. Standing at it, at once; on its way to it, when
        // it arrives (it goes on as to a charger: before, it arrived "parked" in mode charging
        // and stood there for good, charging never, given no job again: 30 jobs, seed 5, cart_2
        // at 3065 s). Anywhere else (its home taken, or standing elsewhere), at a free charger.
        auto* going = std::get_if<task::Going>(&r.task);
        if (std::holds_alternative<task::Standing>(r.task) &&
            Distance(r.pose, home->pose) < s_.standing_at) {
          r.task = task::Staying{Leg::kCharge, home->name};
          SetMode(r, RobotMode::kCharging, now);
          continue;
        }
        if (going != nullptr && going->leg == Leg::kHome && going->place == home->name) {
          going->leg = Leg::kToCharger;
          SetMode(r, RobotMode::kCharging, now);
          continue;
        }
      }
      if (const std::optional<std::string> charger = FreeCharger(r)) {
        SetMode(r, RobotMode::kCharging, now);
        SendRobot(r, Leg::kToCharger, *charger, now);
      }
    }
  }
  WatchTraffic(now);
  AllocateJobs(now);
  deadlock_->WatchProgress(at);
}

void JobManager::WatchTraffic(double now) {
  const Time at = TimeAt(now);
  traffic_->Observe(at);
  for (auto& [id, r] : robots_) {
    if (r.out_of_service()) continue;
    const bool on_leg = Driving(r.leg()) && !r.pending() && r.mode() != RobotMode::kPaused;
    if (on_leg && !traffic_->Waiting(id)) {
      // A route the coordinator planned on its own (the robot strayed from its route, or a
      // failed plan came through on a retry): the robot follows the new route.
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
    traffic_->Advance(r, on_leg, at);
  }
  traffic_->Grant(at);
  deadlock_->ResolveWaits(at);
  traffic_->SendGranted(at);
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
  r.route = poses;
  r.route_s.assign(poses.size(), 0.0);
  for (std::size_t i = 1; i < poses.size(); ++i) {
    r.route_s[i] = r.route_s[i - 1] + Distance(poses[i], poses[i - 1]);
  }
  r.route_index = 0;
  r.route_progress = 0.0;
  r.route_pose = r.pose;
  traffic_->Follow(r, TimeAt(now));
}

void JobManager::DropRoute(ManagedRobot& r, bool keep_inside) {
  r.route.clear();
  r.route_s.clear();
  r.route_index = 0;
  r.route_progress = 0.0;
  traffic_->Drop(r, keep_inside);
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

void JobManager::MoveStraight(ManagedRobot& r, const controller::Pose2& to,
                              const std::string& for_id, const controller::Pose2& for_pose,
                              double now) {
  // for_id empty: nobody to wait for at its end, it resumes at once.
  r.task = task::BackingOff{"", false, StraightMove{to, for_id, for_pose, std::nullopt},
                            r.errand_after_back_off()};
  deadlock_->ProgressFrom(r, TimeAt(now));
  const controller::Pose2 from = r.pose;
  coordinator_.SendTo(r.id, from, to, RouteEnds{to, to});
  FollowRoute(r, {from, to}, now);
}

// FleetOps: the lifecycle's facts and transitions, for the traffic rules and the deadlock
// resolution.

std::optional<RobotView> JobManager::View(const std::string& id) const {
  return coordinator_.Robot(id);
}

std::optional<double> JobManager::OpenJobWeight(const std::string& job_id) const {
  const auto it = jobs_.find(job_id);
  if (it == jobs_.end() || IsFinal(it->second.state)) return std::nullopt;
  return Weight(it->second);
}

void JobManager::Send(const std::string& id, Leg leg, const std::string& place, Time now) {
  SendRobot(Find(id), leg, place, Seconds(now));
}

void JobManager::Free(const std::string& id, Time now) { Free(Find(id), Seconds(now)); }

void JobManager::Replan(const std::string& id, Time now) { Replan(Find(id), Seconds(now)); }

void JobManager::MoveStraight(const std::string& id, const controller::Pose2& to,
                              const std::string& for_id, const controller::Pose2& for_pose,
                              Time now) {
  MoveStraight(Find(id), to, for_id, for_pose, Seconds(now));
}

void JobManager::StepAsideAndComeBack(const std::string& id, const controller::Pose2& to,
                                      const std::string& for_id, const controller::Pose2& for_pose,
                                      Time now) {
  ManagedRobot& r = Find(id);
  r.go_to = r.destination();
  r.task = task::Going{Leg::kGoTo, r.destination()};
  SetMode(r, RobotMode::kWorking, Seconds(now));
  MoveStraight(r, to, for_id, for_pose, Seconds(now));
}

void JobManager::StayAt(const std::string& id, const std::string& place, Time /*now*/) {
  ManagedRobot& r = Find(id);
  coordinator_.Stop(id);
  DropRoute(r);
  r.task = task::Standing{place};
}

planner::Route JobManager::Drive(const std::string& id, const controller::Pose2& goal,
                                 const std::string& place) {
  return Drive(Find(id), goal, place);
}

void JobManager::DriveOut(const std::string& id, const std::string& place) {
  ManagedRobot& r = Find(id);
  Drive(r, GoalAt(r, place), place);
  DropRoute(r, /*keep_inside=*/true);
  if (const std::optional<RobotView> view = coordinator_.Robot(id)) {
    r.routes_seen = view->routes_planned;
  }
}

void JobManager::Stop(const std::string& id) { coordinator_.Stop(id); }

void JobManager::FollowRoute(const std::string& id, const std::vector<controller::Pose2>& poses,
                             Time now) {
  FollowRoute(Find(id), poses, Seconds(now));
}

void JobManager::ProgressFrom(const std::string& id, Time now) {
  deadlock_->ProgressFrom(Find(id), now);
}

void JobManager::Event(Time now, const std::string& robot, const std::string& job, EventWhat what) {
  Event(Seconds(now), robot, job, std::move(what));
}

}  // namespace wardfleet::fleet
