#include "wardfleet/runs/ward_sim.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <utility>

#include "temp_store.hpp"
#include "wardfleet/controller/model.hpp"
#include "wardfleet/fleet/fleet.hpp"
#include "wardfleet/fleet/job_store.hpp"
#include "wardfleet/map/clearance.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/runs/report.hpp"
#include "wardfleet/runs/runner.hpp"

namespace wardfleet::runs {

using controller::ConvexPolygon;
using controller::Input;
using controller::Pose2;
using controller::State;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTs = 0.1;           // s, the coordinator's cycle
constexpr int kCyclesPerSecond = 10;  // of simulated time: 1 / kTs
constexpr int kSubsteps = 10;         // plant steps per cycle
constexpr int kCheckEvery = 2;        // contacts every 20 ms

struct SimRobot {
  std::string id;
  fleet::RobotModel model;
  State x = State::Zero();
  Input u = Input::Zero();
  double soc = 1.0;
  double distance = 0.0;
  bool offline = false;
  bool off_floor = false;  // staff moved it off the floor while it was offline
  Pose2 home;
};

Pose2 PoseOf(const State& x) { return Pose2{x[0], x[1], x[2]}; }

std::vector<std::string> PlacesOf(const map::Facility& f, map::PlaceKind kind) {
  std::vector<std::string> out;
  for (const map::Place& p : f.places) {
    if (p.kind == kind) out.push_back(p.name);
  }
  return out;
}

}  // namespace

std::vector<TimedRequest> JobStream(const map::Facility& f, const WardSimSettings& s) {
  const std::vector<std::string> bays = PlacesOf(f, map::PlaceKind::kBedBay);
  const std::vector<std::string> pickups = PlacesOf(f, map::PlaceKind::kPickup);
  const std::vector<std::string> dropoffs = PlacesOf(f, map::PlaceKind::kDropoff);
  const std::vector<std::string> lifts = PlacesOf(f, map::PlaceKind::kElevatorLobby);
  std::vector<std::string> transfer_to = dropoffs;
  transfer_to.insert(transfer_to.end(), lifts.begin(), lifts.end());
  // Soiled-utility drop-offs take material, not patients; radiology and the lifts take patients.
  std::vector<std::string> patient_to;
  std::vector<std::string> soiled;
  for (const std::string& d : transfer_to) {
    const map::Place* p = f.FindPlace(d);
    const bool utility = p->room.find("utility") != std::string::npos;
    (utility ? soiled : patient_to).push_back(d);
  }
  if (soiled.empty()) soiled = dropoffs;
  const bool can_transfer = s.beds > 0 && bays.size() >= 2;
  const bool can_material = s.carts > 0 && !bays.empty() && (!pickups.empty() || !soiled.empty());
  if (!can_transfer && !can_material) {
    throw std::invalid_argument("facility '" + f.name +
                                "' has no bed bays and pickups for the fleet's jobs");
  }
  std::mt19937 rng(s.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::exponential_distribution<double> gap(1.0 / s.mean_interarrival);
  auto pick = [&](const std::vector<std::string>& v) {
    return v[static_cast<std::size_t>(unit(rng) * static_cast<double>(v.size())) % v.size()];
  };
  std::vector<TimedRequest> out;
  double t = 5.0;
  for (int i = 0; i < s.jobs; ++i) {
    TimedRequest r;
    r.t = t;
    t += gap(rng);
    fleet::JobRequest& q = r.request;
    char id[32];
    std::snprintf(id, sizeof id, "sim-%u-%03d", s.seed, i + 1);
    q.id = id;
    const double p = unit(rng);
    q.priority = p < s.stat_share                    ? fleet::Priority::kStat
                 : p < s.stat_share + s.urgent_share ? fleet::Priority::kUrgent
                                                     : fleet::Priority::kRoutine;
    const bool transfer = can_transfer && (!can_material || unit(rng) < s.transfer_share);
    if (transfer) {
      q.kind = fleet::JobKind::kPatientTransfer;
      q.requester = "ward nurse";
      q.pickup = pick(bays);
      do {
        q.dropoff = !patient_to.empty() && unit(rng) < 0.7 ? pick(patient_to) : pick(bays);
      } while (q.dropoff == q.pickup);
    } else {
      q.kind = fleet::JobKind::kMaterial;
      q.requester = "supply desk";
      if (!pickups.empty() && (soiled.empty() || unit(rng) < 0.6)) {
        q.pickup = pick(pickups);
        q.dropoff = pick(bays);
      } else {
        q.pickup = pick(bays);
        q.dropoff = pick(soiled);
      }
    }
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<std::string> Homes(const map::Facility& f, int n) {
  std::vector<std::string> out = PlacesOf(f, map::PlaceKind::kParking);
  const std::vector<std::string> chargers = PlacesOf(f, map::PlaceKind::kCharger);
  out.insert(out.end(), chargers.begin(), chargers.end());
  if (static_cast<int>(out.size()) < n) {
    throw std::invalid_argument("facility '" + f.name + "' has " + std::to_string(out.size()) +
                                " parking and charger places, fewer than the " + std::to_string(n) +
                                " robots");
  }
  out.resize(static_cast<std::size_t>(n));
  return out;
}

void WardSimSettings::Validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("simulate: " + what); };
  if (beds < 0 || carts < 0 || beds + carts < 1) {
    fail("the fleet needs at least one robot (beds " + std::to_string(beds) + ", carts " +
         std::to_string(carts) + ")");
  }
  if (jobs < 0) fail("jobs = " + std::to_string(jobs) + " is negative");
  if (!(duration > 0.0) || !std::isfinite(duration)) fail("duration must be positive");
  if (!(mean_interarrival > 0.0)) fail("mean_interarrival must be positive");
  for (double share : {transfer_share, urgent_share, stat_share}) {
    if (!(share >= 0.0 && share <= 1.0)) fail("a share is outside [0, 1]");
  }
  if (urgent_share + stat_share > 1.0) fail("urgent_share + stat_share exceed 1");
  if (!(pickup_dwell >= 0.0) || !(dropoff_dwell >= 0.0)) fail("dwell times must be >= 0");
  if (!(initial_soc_min >= 0.0 && initial_soc_min <= 1.0)) fail("initial_soc_min outside [0, 1]");
  if (!(charge_time > 0.0)) fail("charge_time must be positive");
  if (!(deadlock_time > 0.0)) fail("deadlock_time must be positive");
  if (std::isnan(staff_response)) fail("staff_response is not a number");
  manager.Validate();
}

WardSimResult SimulateWard(const map::Facility& facility, const WardSimSettings& s,
                           const WardSimProgressFn& progress) {
  s.Validate();
  const auto wall_start = std::chrono::steady_clock::now();
  const map::WorldMap world(facility);
  const map::ExactClearance walls(facility);
  TempStore store_file(s.store_path);
  fleet::JobStore store(store_file.path());
  fleet::FleetSettings fs;
  fs.jobs = s.manager;
  fs.jobs.greedy = s.greedy;
  fs.coordinator.either_end_leads = s.either_end_leads;
  fs.deadlock_time = s.deadlock_time;
  fleet::Fleet fleet(facility, world, &store, fs);
  const fleet::JobManager& manager = *fleet.jobs();

  // The fleet.
  const int n = s.beds + s.carts;
  const std::vector<std::string> homes = Homes(facility, n);
  std::mt19937 rng(s.seed ^ 0x9e3779b9u);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<SimRobot> robots;
  for (int i = 0; i < n; ++i) {
    SimRobot r;
    const bool bed = i < s.beds;
    char id[32];
    std::snprintf(id, sizeof id, "%s_%d", bed ? "bed" : "cart", bed ? i + 1 : i - s.beds + 1);
    r.id = id;
    r.model = bed ? fleet::RobotModel::Bed() : fleet::RobotModel::Cart();
    const Pose2 home = facility.FindPlace(homes[static_cast<std::size_t>(i)])->pose;
    r.x << home.x, home.y, home.heading, 0.0, 0.0;
    r.soc = s.initial_soc_min + (1.0 - s.initial_soc_min) * unit(rng);
    r.home = home;
    fleet.AddJobRobot(r.id, r.model, homes[static_cast<std::size_t>(i)]);
    robots.push_back(std::move(r));
  }
  if (!s.offline_robot.empty() && manager.robots().count(s.offline_robot) == 0) {
    throw std::invalid_argument("simulate: unknown offline robot '" + s.offline_robot + "'");
  }

  const std::vector<TimedRequest> requests = JobStream(facility, s);
  std::size_t next_request = 0;
  std::set<std::string> accepted;
  WardSimResult out;
  out.facility = facility.name;
  out.seed = s.seed;
  out.greedy = s.greedy;
  out.either_end_leads = s.either_end_leads;

  // Staff confirmations: job id -> the time staff confirm the step it waits on.
  std::map<std::string, double> confirm_at;
  std::mt19937 staff_rng(s.seed * 2654435761u + 7u);
  const fleet::Actor staff{fleet::ActorKind::kStaff, "ward staff"};

  std::set<std::pair<int, int>> contacts;
  out.min_clearance_robots = kInf;
  fleet::StepInput in;
  std::vector<std::string> submitted;  // the request ids of in.actions' SubmitJobs
  std::map<std::string, fleet::Leg> last_leg;
  const double h = kTs / kSubsteps;
  const fleet::EnergyModel& energy = fs.jobs.allocation.energy;

  std::FILE* trace = nullptr;
  if (!s.trace_path.empty()) {
    trace = std::fopen(s.trace_path.c_str(), "w");
    if (trace == nullptr) throw std::invalid_argument("simulate: cannot write " + s.trace_path);
    std::fprintf(trace,
                 "t,robot,x,y,heading_deg,speed,mode,leg,destination,activity,status,guarded,wait,"
                 "yielding_to\n");
  }
  struct TraceCloser {
    std::FILE*& f;
    ~TraceCloser() {
      if (f != nullptr) std::fclose(f);
    }
  } closer{trace};

  // Where the jobs' time goes (issue 17): each job's waits in queues by zone, and where its robot
  // set off for the pickup (the free run's start).
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < robots.size(); ++i) index[robots[i].id] = i;
  std::map<std::string, std::map<std::string, double>> queued;
  std::map<std::string, Pose2> set_off;
  std::map<std::string, fleet::JobState> last_state;

  double t = 0.0;
  const int max_cycles = static_cast<int>(std::ceil(s.duration / kTs));
  int cycle = 0;
  for (; cycle < max_cycles; ++cycle) {
    t = cycle * kTs;
    in.now = fleet::TimeAt(t);
    in.actions.clear();
    in.robots.clear();
    in.seen.clear();
    submitted.clear();
    // Requests due.
    while (next_request < requests.size() && requests[next_request].t <= t + 1e-9) {
      in.actions.push_back(fleet::SubmitJob{requests[next_request].request});
      submitted.push_back(requests[next_request].request.id);
      ++next_request;
    }
    // Staff: a confirmation a dwell after the robot arrived.
    for (const auto& [id, job] : manager.jobs()) {
      const bool waiting =
          job.state == fleet::JobState::kAtPickup || job.state == fleet::JobState::kAtDropoff;
      if (waiting && confirm_at.count(id) == 0) {
        const double mean =
            job.state == fleet::JobState::kAtPickup ? s.pickup_dwell : s.dropoff_dwell;
        confirm_at[id] = t + mean * (0.5 + std::uniform_real_distribution<double>(0, 1)(staff_rng));
      }
    }
    for (auto it = confirm_at.begin(); it != confirm_at.end();) {
      if (it->second > t) {
        ++it;
        continue;
      }
      const std::string id = it->first;
      it = confirm_at.erase(it);
      const fleet::Job& job = manager.jobs().at(id);
      if (job.state == fleet::JobState::kAtPickup || job.state == fleet::JobState::kAtDropoff) {
        in.actions.push_back(fleet::ConfirmJob{id, staff});
      }
    }
    // Offline robot, and the staff who move it off the floor when it stands in the way.
    for (SimRobot& r : robots) {
      const bool off = r.id == s.offline_robot && t >= s.offline_at &&
                       (s.offline_for <= 0.0 || t < s.offline_at + s.offline_for);
      const fleet::ManagedRobot& m = manager.Robot(r.id);
      if (off && !r.off_floor && s.staff_response > 0.0 && m.stranded_since &&
          t >= fleet::Seconds(*m.stranded_since) + s.staff_response) {
        r.off_floor = true;
        r.x[3] = r.x[4] = 0.0;
        r.u.setZero();
        in.actions.push_back(fleet::RemovedFromFloor{r.id, staff});
      }
      if (!off && r.off_floor) {
        // Back online: staff put it at its home first, once nothing stands there.
        const ConvexPolygon at_home =
            ConvexPolygon::Rectangle(r.home, r.model.geometry.length, r.model.geometry.width);
        bool clear = true;
        for (const SimRobot& o : robots) {
          clear = clear && (&o == &r || o.off_floor ||
                            controller::Distance(at_home, ConvexPolygon::Rectangle(
                                                              PoseOf(o.x), o.model.geometry.length,
                                                              o.model.geometry.width))
                                    .distance > 0.3);
        }
        if (clear) {
          r.x << r.home.x, r.home.y, r.home.heading, 0.0, 0.0;
          r.u.setZero();
          r.off_floor = false;
        }
      }
      r.offline = off || r.off_floor;
    }
    for (const SimRobot& r : robots) {
      if (r.off_floor) continue;
      if (r.offline) {
        in.seen.push_back(controller::Obstacle::Box(1000 + static_cast<int>(in.seen.size()),
                                                    PoseOf(r.x), r.model.geometry.length,
                                                    r.model.geometry.width));
        continue;
      }
      in.robots.push_back(fleet::RobotInput{.id = r.id,
                                            .pose = PoseOf(r.x),
                                            .speed = std::max(std::abs(r.x[3]), std::abs(r.x[4])),
                                            .state_of_charge = r.soc,
                                            .fault = false,
                                            .state = r.x,
                                            .previous_input = r.u});
    }
    const fleet::StepOutput& step = fleet.Step(in);
    if (step.jobs_error)
      throw std::runtime_error("simulate: the job lifecycle failed: " + *step.jobs_error);
    // The simulated staff's actions: submissions first, in the order made.
    for (std::size_t a = 0; a < submitted.size(); ++a) {
      const fleet::ActionResult& r = step.results[a];
      if (r.ok()) {
        accepted.insert(r.job->id());
      } else {
        ++out.jobs_rejected;
        out.events.push_back({in.now, "", submitted[a], fleet::event::Rejected{r.error}});
      }
    }
    for (std::size_t a = submitted.size(); a < step.results.size(); ++a) {
      if (!step.results[a].ok()) {
        throw std::runtime_error("simulate: staff action refused: " + step.results[a].error);
      }
    }
    for (const auto& [id, job] : manager.jobs()) {
      const fleet::JobState was = std::exchange(last_state[id], job.state);
      if (job.state != fleet::JobState::kToPickup && job.state != fleet::JobState::kToDropoff) {
        continue;
      }
      const SimRobot& r = robots[index.at(job.robot_id)];
      if (job.state == fleet::JobState::kToPickup && was != job.state) set_off[id] = PoseOf(r.x);
      const fleet::ManagedRobot& m = manager.Robot(r.id);
      std::string zone;
      if (m.pending()) {
        zone = "place " + m.destination();
      } else if (manager.traffic().Waiting(r.id)) {
        // Where it is kept out (a corridor's segments count as the corridor), else what it asks
        // for first.
        zone = manager.traffic().KeptOutAt(r.id);
        if (const fleet::NarrowSection* n = manager.reservations().Find(zone);
            n != nullptr && !n->corridor.empty()) {
          zone = n->corridor;
        }
        if (zone.empty()) zone = manager.traffic().NextArea(r.id);
        if (zone.empty()) zone = "sections";
      }
      if (!zone.empty()) queued[id][zone] += kTs;
    }
    const std::span<const fleet::RobotCommand> commands = step.commands;
    std::size_t c = 0;
    const bool traced = trace != nullptr && cycle % 10 == 0;
    for (SimRobot& r : robots) {
      if (traced) {
        const fleet::ManagedRobot& m = manager.Robot(r.id);
        const bool commanded = !r.offline && c < commands.size();
        std::fprintf(
            trace, "%.1f,%s,%.3f,%.3f,%.1f,%.3f,%s,%s,%s,%s,%s,%d,%s,%s\n", t, r.id.c_str(), r.x[0],
            r.x[1], r.x[2] * 180.0 / 3.14159265358979, std::max(std::abs(r.x[3]), std::abs(r.x[4])),
            fleet::ToString(m.mode()), fleet::ToString(m.leg()), m.destination().c_str(),
            commanded ? fleet::ToString(commands[c].activity) : "-",
            commanded ? controller::ToString(commands[c].status) : "-",
            commanded && commands[c].guarded ? 1 : 0,
            m.pending()                       ? "place"
            : manager.traffic().Waiting(r.id) ? "section"
                                              : "-",
            commanded && !commands[c].yielding_to.empty() ? commands[c].yielding_to.c_str() : "-");
      }
      if (r.offline) {
        // The firmware's watchdog brakes to a standstill, steering held.
        for (int w = 0; w < 2; ++w) {
          const double v = r.x[3 + w];
          r.u[w] =
              -std::clamp(v / kTs, -r.model.emergency_deceleration, r.model.emergency_deceleration);
        }
        continue;
      }
      r.u = commands[c++].input;
    }
    // The plant.
    for (int sub = 0; sub < kSubsteps; ++sub) {
      for (SimRobot& r : robots) {
        const State before = r.x;
        r.x = controller::IntegrateRk4(r.model.geometry, r.x, r.u, h, 1);
        const double d = std::hypot(r.x[0] - before[0], r.x[1] - before[1]);
        r.distance += d;
        r.soc = std::max(0.0, r.soc - energy.per_metre * d - energy.per_second * h);
      }
      if ((sub + 1) % kCheckEvery != 0) continue;
      std::vector<ConvexPolygon> outline;
      for (const SimRobot& r : robots) {
        outline.push_back(
            ConvexPolygon::Rectangle(PoseOf(r.x), r.model.geometry.length, r.model.geometry.width));
      }
      const double tc = t + (sub + 1) * h;
      for (std::size_t i = 0; i < robots.size(); ++i) {
        if (robots[i].off_floor) continue;
        const bool wall = walls.At(outline[i]) <= 0.0;
        const std::pair<int, int> wkey{static_cast<int>(i), -1};
        if (wall && contacts.insert(wkey).second) {
          ++out.collisions;
          if (out.collision_events.size() < 10) {
            out.collision_events.push_back(robots[i].id + " and a wall at " + std::to_string(tc) +
                                           " s");
          }
        } else if (!wall) {
          contacts.erase(wkey);
        }
        for (std::size_t j = i + 1; j < robots.size(); ++j) {
          if (robots[j].off_floor) continue;
          const controller::DistanceResult dr = controller::Distance(outline[i], outline[j]);
          out.min_clearance_robots = std::min(out.min_clearance_robots, dr.distance);
          const std::pair<int, int> key{static_cast<int>(i), static_cast<int>(j)};
          if (dr.overlap && contacts.insert(key).second) {
            ++out.collisions;
            if (out.collision_events.size() < 10) {
              out.collision_events.push_back(robots[i].id + " and " + robots[j].id + " at " +
                                             std::to_string(tc) + " s");
            }
          } else if (!dr.overlap) {
            contacts.erase(key);
          }
        }
      }
    }
    const double t_next = (cycle + 1) * kTs;
    // Charging.
    for (SimRobot& r : robots) {
      const fleet::ManagedRobot& m = manager.Robot(r.id);
      if (m.leg() == fleet::Leg::kCharge) {
        r.soc = std::min(1.0, r.soc + kTs / s.charge_time);
      }
      if (m.leg() == fleet::Leg::kCharge && last_leg[r.id] != fleet::Leg::kCharge) ++out.charges;
      last_leg[r.id] = m.leg();
    }
    for (const fleet::Standstill& st : step.standstills) {
      out.events.push_back(fleet::AsEvent(st));
    }
    out.events.insert(out.events.end(), step.events.begin(), step.events.end());
    if (progress && (cycle + 1) % kCyclesPerSecond == 0) {
      WardSimProgress p{.t = t_next,
                        .duration = s.duration,
                        .jobs_requested = s.jobs,
                        .jobs_submitted = static_cast<int>(next_request),
                        .jobs_completed = 0};
      for (const auto& [id, job] : manager.jobs()) {
        if (job.state == fleet::JobState::kCompleted) ++p.jobs_completed;
      }
      progress(p);
    }
    // Done when every request is in and every job is final.
    if (next_request == requests.size()) {
      bool open = false;
      for (const auto& [id, job] : manager.jobs()) open = open || !fleet::IsFinal(job.state);
      if (!open) {
        ++cycle;
        break;
      }
    }
  }
  t = cycle * kTs;
  out.sim_time = t;

  // The outcome.
  std::vector<double> completion;
  std::vector<FreeRunJob> again;  // the completed jobs to drive again alone (s.free_run)
  for (const std::string& id : accepted) {
    const std::optional<fleet::Job> stored = store.Find(id);
    auto it = manager.jobs().find(id);
    if (!stored || it == manager.jobs().end()) {
      ++out.jobs_lost;
      continue;
    }
    const fleet::Job& job = *stored;
    WardSimJob j;
    j.id = id;
    j.kind = job.request.kind;
    j.priority = job.request.priority;
    j.pickup = job.request.pickup;
    j.dropoff = job.request.dropoff;
    j.state = job.state;
    j.submitted = fleet::Seconds(job.submitted_at);
    for (const fleet::Transition& tr : job.history) {
      if (!tr.robot_id.empty()) j.robot = tr.robot_id;
    }
    if (fleet::IsFinal(job.state)) j.finished = fleet::Seconds(job.history.back().t);
    for (std::size_t k = 0; k + 1 < job.history.size(); ++k) {
      const double d = fleet::Seconds(job.history[k + 1].t) - fleet::Seconds(job.history[k].t);
      switch (job.history[k].to) {
        case fleet::JobState::kQueued:
        case fleet::JobState::kAssigned:
          j.robot_wait += d;
          break;
        case fleet::JobState::kToPickup:
        case fleet::JobState::kToDropoff:
          j.driving += d;
          break;
        case fleet::JobState::kAtPickup:
        case fleet::JobState::kAtDropoff:
          j.dwell += d;
          break;
        default:
          break;
      }
    }
    if (auto q = queued.find(id); q != queued.end()) j.queue_by_zone = q->second;
    for (const auto& [zone, d] : j.queue_by_zone) j.queues += d;
    j.queues = std::min(j.queues, j.driving);
    j.driving -= j.queues;
    switch (job.state) {
      case fleet::JobState::kCompleted:
        ++out.jobs_completed;
        completion.push_back(*j.finished - j.submitted);
        break;
      case fleet::JobState::kFailed:
        ++out.jobs_failed;
        break;
      case fleet::JobState::kCancelled:
        ++out.jobs_cancelled;
        break;
      default:
        ++out.jobs_unfinished;
        break;
    }
    if (s.free_run && j.state == fleet::JobState::kCompleted && set_off.count(id) > 0) {
      again.push_back(FreeRunJob{.request = job.request,
                                 .kind = robots[index.at(j.robot)].model.kind,
                                 .set_off = set_off.at(id)});
    }
    out.jobs.push_back(std::move(j));
  }
  if (s.free_run) {
    const std::map<std::string, FreeRunTime> alone = FreeRuns(facility, world, fs, again);
    for (WardSimJob& j : out.jobs) {
      if (auto a = alone.find(j.id); a != alone.end()) j.free_run = a->second;
    }
  }
  double driving_alone = 0.0, driving_with = 0.0, queues_with = 0.0;
  int done = 0, alone_done = 0;
  for (const WardSimJob& j : out.jobs) {
    if (j.state != fleet::JobState::kCompleted) continue;
    ++done;
    TimeSplit& ts = out.time_split;
    ts.robot_wait += j.robot_wait;
    ts.driving += j.driving;
    ts.queues += j.queues;
    ts.dwell += j.dwell;
    for (const auto& [zone, d] : j.queue_by_zone) out.queue_by_zone[zone] += d;
    if (!j.free_run) continue;
    ++alone_done;
    ts.free_run += j.free_run->driving;
    ts.route += j.free_run->route;
    driving_alone += j.free_run->driving;
    driving_with += j.driving;
    queues_with += j.queues;
  }
  if (done > 0) {
    TimeSplit& ts = out.time_split;
    for (double* v : {&ts.robot_wait, &ts.driving, &ts.queues, &ts.dwell}) *v /= done;
  }
  if (alone_done > 0) {
    out.time_split.free_run /= alone_done;
    out.time_split.route /= alone_done;
    if (driving_alone > 0.0) {
      out.traffic_delay_ratio = driving_with / driving_alone;
      out.travel_delay_ratio = (driving_with + queues_with) / driving_alone;
    }
  }
  out.jobs_total = static_cast<int>(accepted.size());
  if (!completion.empty()) {
    double sum = 0.0;
    for (double c : completion) sum += c;
    out.completion_mean = sum / static_cast<double>(completion.size());
    std::sort(completion.begin(), completion.end());
    out.completion_p95 = QuantileOfSorted(completion, 0.95);
  }
  for (const SimRobot& r : robots) {
    const fleet::ManagedRobot& m = manager.Robot(r.id);
    double working = m.working_time;
    if (m.working_since) working += t - fleet::Seconds(*m.working_since);
    out.utilisation[r.id] = t > 0.0 ? working / t : 0.0;
    out.distance[r.id] = r.distance;
    out.final_soc[r.id] = r.soc;
    out.routes_planned[r.id] = fleet.coordinator().Robot(r.id)->routes_planned;
  }
  out.deadlocks_resolved = manager.deadlocks_resolved();
  out.deadlocks = fleet.standstills().standstills();
  out.long_waits = fleet.standstills().long_waits();
  out.jobs_per_hour = t > 0.0 ? out.jobs_completed * 3600.0 / t : 0.0;
  out.wall_time =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return out;
}

namespace {

double Round(double v, double unit) { return std::round(v / unit) * unit; }

nlohmann::json TimeSplitJson(const TimeSplit& t, bool with_free_run) {
  nlohmann::json j = {{"robot_wait", Round(t.robot_wait, 0.1)}, {"driving", Round(t.driving, 0.1)},
                      {"free_run", nlohmann::json()},           {"route", nlohmann::json()},
                      {"queues", Round(t.queues, 0.1)},         {"dwell", Round(t.dwell, 0.1)}};
  if (with_free_run) {
    j["free_run"] = Round(t.free_run, 0.1);
    j["route"] = Round(t.route, 0.1);
  }
  return j;
}

nlohmann::json JobTimeSplitJson(const WardSimJob& job) {
  TimeSplit t{.robot_wait = job.robot_wait,
              .driving = job.driving,
              .queues = job.queues,
              .dwell = job.dwell};
  if (job.free_run) {
    t.free_run = job.free_run->driving;
    t.route = job.free_run->route;
  }
  return TimeSplitJson(t, job.free_run.has_value());
}

// Longest first.
nlohmann::json ByZoneJson(const std::map<std::string, double>& by_zone) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& [zone, d] : LongestFirst(by_zone)) {
    j.push_back({{"zone", zone}, {"s", Round(d, 0.1)}});
  }
  return j;
}

}  // namespace

std::vector<std::pair<std::string, double>> LongestFirst(
    const std::map<std::string, double>& by_zone) {
  std::vector<std::pair<std::string, double>> v(by_zone.begin(), by_zone.end());
  std::stable_sort(v.begin(), v.end(),
                   [](const auto& a, const auto& b) { return a.second > b.second; });
  return v;
}

nlohmann::json WardSimJson(const WardSimResult& r, bool with_jobs) {
  const auto round = Round;
  nlohmann::json utilisation = nlohmann::json::object();
  for (const auto& [id, u] : r.utilisation) utilisation[id] = round(u, 0.001);
  nlohmann::json distance = nlohmann::json::object();
  for (const auto& [id, d] : r.distance) distance[id] = round(d, 0.1);
  nlohmann::json soc = nlohmann::json::object();
  for (const auto& [id, v] : r.final_soc) soc[id] = round(v, 0.001);
  nlohmann::json routes = nlohmann::json::object();
  for (const auto& [id, n] : r.routes_planned) routes[id] = n;
  nlohmann::json j = {
      {"facility", r.facility},
      {"seed", r.seed},
      {"allocation", r.greedy ? "greedy" : "assignment"},
      {"either_end_leads", r.either_end_leads},
      {"jobs_total", r.jobs_total},
      {"jobs_completed", r.jobs_completed},
      {"jobs_failed", r.jobs_failed},
      {"jobs_cancelled", r.jobs_cancelled},
      {"jobs_unfinished", r.jobs_unfinished},
      {"jobs_lost", r.jobs_lost},
      {"jobs_rejected", r.jobs_rejected},
      {"deadlocks", r.deadlocks},
      {"deadlocks_resolved", r.deadlocks_resolved},
      {"long_waits", r.long_waits},
      {"collisions", r.collisions},
      {"collision_events", r.collision_events},
      {"min_clearance_robots", Finite(round(r.min_clearance_robots, 0.001))},
      {"completion_time_s",
       {{"mean", round(r.completion_mean, 0.1)}, {"p95", round(r.completion_p95, 0.1)}}},
      {"utilisation", utilisation},
      {"distance_m", distance},
      {"final_state_of_charge", soc},
      {"charges", r.charges},
      {"routes_planned", routes},
      {"jobs_per_hour", round(r.jobs_per_hour, 0.01)},
      {"time_split_s", TimeSplitJson(r.time_split, r.traffic_delay_ratio.has_value())},
      {"traffic_delay_ratio", r.traffic_delay_ratio
                                  ? nlohmann::json(round(*r.traffic_delay_ratio, 0.001))
                                  : nlohmann::json()},
      {"travel_delay_ratio", r.travel_delay_ratio
                                 ? nlohmann::json(round(*r.travel_delay_ratio, 0.001))
                                 : nlohmann::json()},
      {"queue_s_by_zone", ByZoneJson(r.queue_by_zone)},
      {"sim_time_s", round(r.sim_time, 0.1)},
      {"wall_time_s", round(r.wall_time, 0.01)},
  };
  if (with_jobs) {
    nlohmann::json jobs = nlohmann::json::array();
    for (const WardSimJob& job : r.jobs) {
      jobs.push_back({{"id", job.id},
                      {"kind", fleet::ToString(job.kind)},
                      {"priority", fleet::ToString(job.priority)},
                      {"pickup", job.pickup},
                      {"dropoff", job.dropoff},
                      {"robot", job.robot},
                      {"state", fleet::ToString(job.state)},
                      {"submitted_s", round(job.submitted, 0.1)},
                      {"finished_s",
                       job.finished ? nlohmann::json(round(*job.finished, 0.1)) : nlohmann::json()},
                      {"time_split_s", JobTimeSplitJson(job)},
                      {"queue_s_by_zone", ByZoneJson(job.queue_by_zone)}});
    }
    j["jobs"] = jobs;
  }
  return j;
}

}  // namespace wardfleet::runs
