#include "wardfleet/sim/truth.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <stdexcept>

#include "wardfleet/proto/json_output.hpp"
#include "wardfleet/sim/people.hpp"

namespace wardfleet::sim {

namespace {

using nlohmann::json;

controller::ConvexPolygon Footprint(const TruthRobot& r) {
  return controller::ConvexPolygon::Rectangle(r.pose, r.length, r.width);
}

controller::ConvexPolygon PersonBox(const controller::Vec2& p) {
  return controller::ConvexPolygon::Rectangle({p.x(), p.y(), 0.0}, Person::kSize, Person::kSize);
}

json Finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

double Number(const json& j, const char* key, const std::string& where) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) {
    throw std::invalid_argument(where + ": '" + key + "' is missing or not a number");
  }
  const double v = it->get<double>();
  if (!std::isfinite(v)) throw std::invalid_argument(where + ": '" + key + "' is not finite");
  return v;
}

std::string Text(const json& j, const char* key, const std::string& where) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_string()) {
    throw std::invalid_argument(where + ": '" + key + "' is missing or not a string");
  }
  return it->get<std::string>();
}

// Contact tracking: an event when a pair goes from apart to touching.
class Contacts {
 public:
  void See(const std::string& kind, const std::string& a, const std::string& b, bool touching,
           double t, std::vector<CollisionEvent>* events) {
    bool& was = touching_[kind + '\n' + a + '\n' + b];
    if (touching && !was) events->push_back({t, kind, a, b});
    was = touching;
  }

 private:
  std::map<std::string, bool> touching_;
};

}  // namespace

std::string TruthLine(const TruthSample& s) {
  json robots = json::array();
  for (const TruthRobot& r : s.robots) {
    robots.push_back({{"id", r.id},
                      {"kind", ToString(r.kind)},
                      {"length", r.length},
                      {"width", r.width},
                      {"x", r.pose.x},
                      {"y", r.pose.y},
                      {"heading", r.pose.heading},
                      {"v_f", r.v_f},
                      {"v_r", r.v_r},
                      {"delta_f", r.delta_f},
                      {"delta_r", r.delta_r},
                      {"mode", ToString(r.mode)},
                      {"longest_command_gap", r.longest_command_gap}});
  }
  json people = json::array();
  for (const controller::Vec2& p : s.people) people.push_back({{"x", p.x()}, {"y", p.y()}});
  return proto::DumpJson(json{{"t", s.t}, {"robots", robots}, {"people", people}});
}

TruthSample ParseTruthLine(const std::string& line, const std::string& where) {
  json j;
  try {
    j = json::parse(line);
  } catch (const json::parse_error& e) {
    throw std::invalid_argument(where + ": not JSON: " + e.what());
  }
  if (!j.is_object()) throw std::invalid_argument(where + ": not a JSON object");
  TruthSample s;
  s.t = Number(j, "t", where);
  if (!j.contains("robots") || !j["robots"].is_array()) {
    throw std::invalid_argument(where + ": 'robots' is missing or not an array");
  }
  for (const json& r : j["robots"]) {
    TruthRobot robot;
    robot.id = Text(r, "id", where);
    const std::string w = where + ": robot '" + robot.id + "'";
    try {
      robot.kind = ParseRobotKind(Text(r, "kind", w));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(w + ": " + e.what());
    }
    robot.length = Number(r, "length", w);
    robot.width = Number(r, "width", w);
    if (robot.length <= 0 || robot.width <= 0) {
      throw std::invalid_argument(w + ": length and width must be positive");
    }
    robot.pose = {Number(r, "x", w), Number(r, "y", w), Number(r, "heading", w)};
    robot.v_f = Number(r, "v_f", w);
    robot.v_r = Number(r, "v_r", w);
    robot.delta_f = Number(r, "delta_f", w);
    robot.delta_r = Number(r, "delta_r", w);
    const std::string mode = Text(r, "mode", w);
    const auto parsed = ParseMode(mode);
    if (!parsed) throw std::invalid_argument(w + ": unknown mode '" + mode + "'");
    robot.mode = *parsed;
    robot.longest_command_gap = Number(r, "longest_command_gap", w);
    s.robots.push_back(std::move(robot));
  }
  if (j.contains("people")) {
    if (!j["people"].is_array()) throw std::invalid_argument(where + ": 'people' is not an array");
    for (const json& p : j["people"])
      s.people.emplace_back(Number(p, "x", where), Number(p, "y", where));
  }
  return s;
}

std::vector<TruthSample> ReadTruth(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open truth log");
  std::vector<TruthSample> samples;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    samples.push_back(ParseTruthLine(line, path + ":" + std::to_string(n)));
  }
  return samples;
}

TruthSummary SummariseTruth(std::span<const TruthSample> samples, const map::Facility& facility) {
  TruthSummary out;
  out.samples = static_cast<int>(samples.size());
  if (samples.empty()) return out;
  out.duration = samples.back().t - samples.front().t;
  const std::vector<controller::ConvexPolygon> walls = facility.SolidPieces();
  std::map<std::string, std::size_t> index;  // robot id -> out.robots
  std::map<std::string, double> braking_since;
  std::map<std::string, controller::Pose2> previous;
  Contacts contacts;
  for (const TruthSample& s : samples) {
    std::vector<controller::ConvexPolygon> footprints;
    for (const TruthRobot& r : s.robots) {
      footprints.push_back(Footprint(r));
      auto [it, fresh] = index.emplace(r.id, out.robots.size());
      if (fresh) out.robots.push_back({r.id, 0.0, 0.0, 0.0, r.pose, r.mode});
      RobotTruthSummary& summary = out.robots[it->second];
      if (const auto p = previous.find(r.id); p != previous.end()) {
        summary.distance_driven += std::hypot(r.pose.x - p->second.x, r.pose.y - p->second.y);
      }
      previous[r.id] = r.pose;
      summary.final_pose = r.pose;
      summary.final_mode = r.mode;
      summary.longest_command_gap = r.longest_command_gap;
      // A braking run lasts from its first sample to the first sample after it (or the last).
      if (r.mode == Mode::kWatchdogBraking) {
        const double since = braking_since.emplace(r.id, s.t).first->second;
        summary.longest_watchdog_braking = std::max(summary.longest_watchdog_braking, s.t - since);
      } else if (const auto b = braking_since.find(r.id); b != braking_since.end()) {
        summary.longest_watchdog_braking =
            std::max(summary.longest_watchdog_braking, s.t - b->second);
        braking_since.erase(b);
      }
    }
    for (std::size_t i = 0; i < s.robots.size(); ++i) {
      const std::string& a = s.robots[i].id;
      for (std::size_t j = i + 1; j < s.robots.size(); ++j) {
        const controller::DistanceResult d = controller::Distance(footprints[i], footprints[j]);
        out.min_robot_robot_clearance = std::min(out.min_robot_robot_clearance, d.distance);
        contacts.See("robot_robot", a, s.robots[j].id, d.overlap, s.t, &out.collisions);
      }
      for (std::size_t k = 0; k < s.people.size(); ++k) {
        const controller::DistanceResult d =
            controller::Distance(footprints[i], PersonBox(s.people[k]));
        out.min_robot_person_clearance = std::min(out.min_robot_person_clearance, d.distance);
        contacts.See("robot_person", a, "person " + std::to_string(k), d.overlap, s.t,
                     &out.collisions);
      }
      const double reach = footprints[i].BoundingRadius();
      for (std::size_t w = 0; w < walls.size(); ++w) {
        // Far pieces cannot be the nearest once something nearer is known.
        const double gap = (walls[w].Centroid() - footprints[i].Centroid()).norm() - reach -
                           walls[w].BoundingRadius();
        if (gap > out.min_wall_clearance && gap > 0.0) {
          contacts.See("robot_wall", a, std::to_string(w), false, s.t, &out.collisions);
          continue;
        }
        const controller::DistanceResult d = controller::Distance(footprints[i], walls[w]);
        out.min_wall_clearance = std::min(out.min_wall_clearance, d.distance);
        contacts.See("robot_wall", a, std::to_string(w), d.overlap, s.t, &out.collisions);
      }
    }
  }
  return out;
}

TruthSummary SummariseTruth(const std::string& path, const map::Facility& facility) {
  const std::vector<TruthSample> samples = ReadTruth(path);
  return SummariseTruth(samples, facility);
}

nlohmann::json TruthSummaryJson(const TruthSummary& s) {
  json collisions = json::array();
  for (const CollisionEvent& c : s.collisions) {
    collisions.push_back({{"t", c.t}, {"kind", c.kind}, {"a", c.a}, {"b", c.b}});
  }
  json robots = json::array();
  for (const RobotTruthSummary& r : s.robots) {
    robots.push_back(
        {{"id", r.id},
         {"distance_driven", r.distance_driven},
         {"longest_watchdog_braking", r.longest_watchdog_braking},
         {"longest_command_gap", r.longest_command_gap},
         {"final_pose",
          {{"x", r.final_pose.x}, {"y", r.final_pose.y}, {"heading", r.final_pose.heading}}},
         {"final_mode", ToString(r.final_mode)}});
  }
  return {{"duration", s.duration},
          {"samples", s.samples},
          {"collisions", collisions},
          {"min_robot_robot_clearance", Finite(s.min_robot_robot_clearance)},
          {"min_robot_person_clearance", Finite(s.min_robot_person_clearance)},
          {"min_wall_clearance", Finite(s.min_wall_clearance)},
          {"robots", robots}};
}

}  // namespace wardfleet::sim
