#include "wardfleet/runs/fleet_runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <stdexcept>
#include <utility>

#include "wardfleet/controller/model.hpp"
#include "wardfleet/fleet/fleet.hpp"
#include "wardfleet/map/clearance.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/runs/report.hpp"

namespace wardfleet::runs {

using controller::ConvexPolygon;
using controller::Input;
using controller::Obstacle;
using controller::Pose2;
using controller::State;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::size_t kMaxEvents = 10;

struct Robot {
  const FleetRobotSpec* spec;
  fleet::RobotModel model;
  State x = State::Zero();
  Input u = Input::Zero();
  bool departed = false;
  FleetRobotSummary summary;
};

Pose2 PoseOf(const State& x) { return Pose2{x[0], x[1], x[2]}; }

double Fmt1(double v) { return std::round(v * 10.0) / 10.0; }

std::string At(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f s", t);
  return buf;
}

// Contacts that are ongoing, by pair, so that one touch counts once. A pair is a robot's index
// and what it touches: another robot's index, kWall, or kObstacle + the obstacle's index. The
// label is made only when a contact begins (this runs every 10 ms of the plant).
class ContactLog {
 public:
  static constexpr int kWall = -1;
  static constexpr int kObstacle = 1'000'000;

  template <class Label>
  void Observe(int robot, int other, bool overlap, double t, const Label& label,
               FleetRunSummary* summary) {
    const std::pair<int, int> pair{robot, other};
    const bool was = ongoing_.count(pair) > 0;
    if (overlap && !was) {
      ongoing_.insert(pair);
      ++summary->collisions;
      if (summary->collision_events.size() < kMaxEvents) {
        summary->collision_events.push_back(label() + " at " + At(t));
      }
    } else if (!overlap && was) {
      ongoing_.erase(pair);
    }
  }

 private:
  std::set<std::pair<int, int>> ongoing_;
};

}  // namespace

FleetRunResult RunFleetScenario(const Scenario& scenario) {
  if (!scenario.is_fleet()) {
    throw std::invalid_argument("scenario '" + scenario.name +
                                "' has no robots: not a fleet scenario");
  }
  const map::Facility facility = scenario.facility_path.empty()
                                     ? map::DefaultFacility()
                                     : map::LoadFacility(scenario.facility_path);
  const map::WorldMap world(facility);
  const map::ExactClearance walls(facility);

  fleet::FleetSettings settings;
  settings.coordinator.mpc = scenario.controller;
  settings.coordinator.speed.sample_time = scenario.controller.sample_time;
  fleet::Fleet fleet(facility, world, /*store=*/nullptr, settings);

  FleetRunResult result;
  result.scenario = scenario;
  FleetRunSummary& sum = result.summary;
  sum.scenario = scenario.name;
  sum.min_clearance_robots = sum.min_clearance_people = sum.min_clearance_walls = kInf;

  std::vector<Robot> robots;
  robots.reserve(scenario.robots.size());
  for (const FleetRobotSpec& spec : scenario.robots) {
    Robot r;
    r.spec = &spec;
    r.model = fleet::RobotModel::Of(fleet::ParseRobotKind(spec.kind));
    r.x << spec.start.x, spec.start.y, spec.start.heading, 0.0, 0.0;
    r.summary.id = spec.id;
    r.summary.kind = spec.kind;
    r.summary.min_clearance_robots = r.summary.min_clearance_people = kInf;
    r.summary.min_clearance_walls = kInf;
    // A robot sent to a place is the lifecycle's, as `serve --goal` robots are: the traffic rules
    // and the deadlock resolution drive it with the coordinator. One sent to a pose is the
    // coordinator's alone (docs/scenario-format.md, "Fleet scenarios").
    if (spec.goal_place.empty()) {
      fleet.AddRobot(spec.id, r.model);
    } else {
      fleet.AddGoToRobot(spec.id, r.model);
    }
    robots.push_back(std::move(r));
  }
  sum.goals_total = static_cast<int>(robots.size());

  const double ts = scenario.controller.sample_time;
  const int substeps = scenario.plant.substeps;
  const double h = ts / substeps;
  const int check_every = std::max(1, static_cast<int>(std::lround(0.01 / h)));  // every 10 ms
  ContactLog contacts;
  std::vector<double> cycle_us;
  fleet::StepInput in;
  in.robots.resize(robots.size());

  auto measure = [&](double t) {
    std::vector<ConvexPolygon> outline(robots.size());
    for (std::size_t i = 0; i < robots.size(); ++i) {
      outline[i] = ConvexPolygon::Rectangle(PoseOf(robots[i].x), robots[i].model.geometry.length,
                                            robots[i].model.geometry.width);
    }
    const std::vector<Obstacle> people = ObstaclesAt(scenario, t);
    for (std::size_t i = 0; i < robots.size(); ++i) {
      FleetRobotSummary& ri = robots[i].summary;
      const double wall = walls.At(outline[i]);
      ri.min_clearance_walls = std::min(ri.min_clearance_walls, wall);
      const int ii = static_cast<int>(i);
      contacts.Observe(
          ii, ContactLog::kWall, wall <= 0.0, t, [&] { return ri.id + " and a wall"; }, &sum);
      for (std::size_t j = i + 1; j < robots.size(); ++j) {
        const controller::DistanceResult d = controller::Distance(outline[i], outline[j]);
        ri.min_clearance_robots = std::min(ri.min_clearance_robots, d.distance);
        FleetRobotSummary& rj = robots[j].summary;
        rj.min_clearance_robots = std::min(rj.min_clearance_robots, d.distance);
        contacts.Observe(
            ii, static_cast<int>(j), d.overlap, t, [&] { return ri.id + " and " + rj.id; }, &sum);
      }
      for (std::size_t k = 0; k < people.size(); ++k) {
        const controller::DistanceResult d =
            controller::Distance(outline[i], people[k].shape.Transformed(people[k].pose));
        ri.min_clearance_people = std::min(ri.min_clearance_people, d.distance);
        const int obstacle = people[k].id - 1;  // its index in scenario.obstacles
        contacts.Observe(
            ii, ContactLog::kObstacle + obstacle, d.overlap, t,
            [&] {
              return ri.id + " and " + scenario.obstacles[static_cast<std::size_t>(obstacle)].name;
            },
            &sum);
      }
    }
  };

  double t = 0.0;
  measure(t);
  const int max_cycles = static_cast<int>(std::ceil(scenario.end.max_time / ts));
  for (int cycle = 0; cycle < max_cycles; ++cycle) {
    t = cycle * ts;
    in.now = fleet::TimeAt(t);
    in.actions.clear();
    // Departures: each robot is sent from where it stands at its depart time.
    std::vector<Robot*> departing;
    for (Robot& r : robots) {
      if (r.departed || t + 1e-9 < r.spec->depart_time) continue;
      r.departed = true;
      if (r.spec->goal_place.empty()) {
        in.actions.push_back(fleet::GoTo{r.spec->id, PoseOf(r.x), r.spec->goal, {}});
      } else {
        in.actions.push_back(fleet::GoToPlace{r.spec->id, r.spec->goal_place});
      }
      departing.push_back(&r);
    }
    for (std::size_t i = 0; i < robots.size(); ++i) {
      const Robot& r = robots[i];
      in.robots[i] = fleet::RobotInput{.id = r.spec->id,
                                       .pose = PoseOf(r.x),
                                       .speed = std::max(std::abs(r.x[3]), std::abs(r.x[4])),
                                       .state = r.x,
                                       .previous_input = r.u};
    }
    const std::vector<Obstacle> people = ObstaclesAt(scenario, t);
    in.seen = people;

    const auto start = std::chrono::steady_clock::now();
    const fleet::StepOutput& step = fleet.Step(in);
    const auto stop = std::chrono::steady_clock::now();
    cycle_us.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
    for (std::size_t a = 0; a < departing.size(); ++a) {
      const fleet::ActionResult& sent = step.results[a];
      if (!sent.ok())
        throw std::invalid_argument("scenario '" + scenario.name + "': " + sent.error);
      FleetRobotSummary& summary = departing[a]->summary;
      if (sent.route) {
        summary.route_status = planner::ToString(sent.route->status);
        summary.route_length = sent.route->length;
      } else {  // the lifecycle's: its leg's route (not a wait pose's on the way)
        const fleet::ManagedRobot& m = fleet.lifecycle().Robot(summary.id);
        summary.route_status = m.route_s.empty() ? "none" : "ok";
        summary.route_length = m.route_s.empty() ? 0.0 : m.route_s.back();
      }
    }
    const std::span<const fleet::RobotCommand> commands = step.commands;

    FleetFrame frame;
    frame.t = t;
    for (std::size_t i = 0; i < robots.size(); ++i) {
      Robot& r = robots[i];
      const fleet::RobotCommand& cmd = commands[i];
      r.u = cmd.input;
      if (controller::IsFallback(cmd.status)) ++r.summary.fallback_steps;
      if (cmd.keeping_right) ++r.summary.keep_right_steps;
      frame.robots.push_back(r.x);
      frame.inputs.push_back(cmd.input);
      frame.activity.push_back(fleet::ToString(cmd.activity));
      frame.status.push_back(controller::ToString(cmd.status));
      frame.note.push_back(!cmd.yielding_to.empty() ? "yield:" + cmd.yielding_to
                           : cmd.keeping_right      ? "keep_right"
                                                    : "");
    }
    for (const Obstacle& p : people) frame.obstacles.push_back(p.shape.Transformed(p.pose));
    result.frames.push_back(std::move(frame));

    // The plant, inputs held over the period.
    for (int s = 0; s < substeps; ++s) {
      for (Robot& r : robots) {
        const State before = r.x;
        r.x = controller::IntegrateRk4(r.model.geometry, r.x, r.u, h, 1);
        r.summary.distance += std::hypot(r.x[0] - before[0], r.x[1] - before[1]);
        r.summary.max_speed = std::max({r.summary.max_speed, std::abs(r.x[3]), std::abs(r.x[4])});
      }
      if ((s + 1) % check_every == 0) measure(t + (s + 1) * h);
    }
    t = (cycle + 1) * ts;
    ++sum.cycles;

    bool all_arrived = true;
    for (Robot& r : robots) {
      if (!r.departed) {
        all_arrived = false;
        continue;
      }
      // The lifecycle's robot has arrived when its errand is done (a wait pose before a narrow
      // section is the coordinator's arrival too, not the robot's); the coordinator's at its goal.
      bool arrived = false;
      if (r.spec->goal_place.empty()) {
        arrived = fleet.coordinator().Robot(r.spec->id)->activity == fleet::Activity::kArrived;
      } else {
        const fleet::ManagedRobot& m = fleet.lifecycle().Robot(r.spec->id);
        arrived = !m.go_to && m.mode() == fleet::RobotMode::kIdle;
      }
      if (arrived && !r.summary.reached) {
        r.summary.reached = true;
        r.summary.time_to_goal = t - r.spec->depart_time;
      }
      all_arrived = all_arrived && r.summary.reached;
    }
    if (all_arrived) break;
  }

  sum.time = t;
  sum.cycle_time_us = Stats(cycle_us);
  for (Robot& r : robots) {
    const std::optional<fleet::RobotView> view = fleet.coordinator().Robot(r.spec->id);
    r.summary.replans = view->replans;
    if (!r.summary.reached) r.summary.time_to_goal = t - r.spec->depart_time;
    sum.goals_reached += r.summary.reached ? 1 : 0;
    sum.min_clearance_robots = std::min(sum.min_clearance_robots, r.summary.min_clearance_robots);
    sum.min_clearance_people = std::min(sum.min_clearance_people, r.summary.min_clearance_people);
    sum.min_clearance_walls = std::min(sum.min_clearance_walls, r.summary.min_clearance_walls);
    sum.robots.push_back(r.summary);
  }
  return result;
}

void WriteFleetCsv(const FleetRunResult& run, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error("cannot write " + path);
  std::fprintf(
      f, "t,robot,x,y,heading_deg,v_f,v_r,a_f,a_r,delta_f_deg,delta_r_deg,activity,status,rule\n");
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  for (const FleetFrame& frame : run.frames) {
    for (std::size_t i = 0; i < frame.robots.size(); ++i) {
      const State& x = frame.robots[i];
      const Input& u = frame.inputs[i];
      std::fprintf(f, "%.2f,%s,%.4f,%.4f,%.2f,%.4f,%.4f,%.4f,%.4f,%.2f,%.2f,%s,%s,%s\n", frame.t,
                   run.scenario.robots[i].id.c_str(), x[0], x[1], x[2] * kDeg, x[3], x[4], u[0],
                   u[1], u[2] * kDeg, u[3] * kDeg, frame.activity[i].c_str(),
                   frame.status[i].c_str(), frame.note[i].c_str());
    }
  }
  const bool ok = std::fflush(f) == 0;
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error("cannot write " + path);
}

nlohmann::json FleetSummaryJson(const FleetRunSummary& s) {
  // Infinite clearances (no other robot, no person) are written as null (Finite).
  auto clearance = [](double v) { return Finite(std::round(v * 1000.0) / 1000.0); };
  nlohmann::json robots = nlohmann::json::array();
  for (const FleetRobotSummary& r : s.robots) {
    robots.push_back({{"id", r.id},
                      {"kind", r.kind},
                      {"route_status", r.route_status},
                      {"route_length", Fmt1(r.route_length)},
                      {"reached", r.reached},
                      {"time_to_goal", Fmt1(r.time_to_goal)},
                      {"distance", Fmt1(r.distance)},
                      {"min_clearance_robots", clearance(r.min_clearance_robots)},
                      {"min_clearance_people", clearance(r.min_clearance_people)},
                      {"min_clearance_walls", clearance(r.min_clearance_walls)},
                      {"max_speed", std::round(r.max_speed * 1000.0) / 1000.0},
                      {"fallback_steps", r.fallback_steps},
                      {"replans", r.replans},
                      {"keep_right_steps", r.keep_right_steps}});
  }
  return {{"scenario", s.scenario},
          {"collisions", s.collisions},
          {"collision_events", s.collision_events},
          {"min_clearance_robots", clearance(s.min_clearance_robots)},
          {"min_clearance_people", clearance(s.min_clearance_people)},
          {"min_clearance_walls", clearance(s.min_clearance_walls)},
          {"goals_reached", s.goals_reached},
          {"goals_total", s.goals_total},
          {"time", Fmt1(s.time)},
          {"cycles", s.cycles},
          {"cycle_time_us",
           {{"median", std::round(s.cycle_time_us.median)},
            {"p99", std::round(s.cycle_time_us.p99)},
            {"max", std::round(s.cycle_time_us.max)}}},
          {"robots", robots}};
}

}  // namespace wardfleet::runs
