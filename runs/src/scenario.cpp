#include "wardfleet/runs/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/yaml_reader.hpp"

// The format is docs/scenario-format.md; keep the two in step. The parser is strict on purpose:
// scenario files are written by hand, and a typo that silently falls back to a default produces a
// run that looks plausible and measures the wrong thing.

namespace wardfleet::runs {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

using controller::FormatNumber;
using map::yaml::FmtPoint;
using map::yaml::Item;
using map::yaml::LineOf;
using map::yaml::MapReader;

// The scenario's sections on top of the strict value readers (map/yaml_reader.hpp).
class Parser : public map::yaml::Reader {
 public:
  explicit Parser(std::string file) : Reader(std::move(file), "the scenario") {}

  Scenario Parse(const YAML::Node& root) const;

 private:
  void ParseRobot(const MapReader& top, Scenario* s) const;
  void ParseController(const MapReader& top, Scenario* s) const;
  void ParseReference(const MapReader& top, Scenario* s) const;
  void ParseStart(const MapReader& top, Scenario* s) const;
  void ParseObstacles(const MapReader& top, Scenario* s) const;
  void ParseFleet(const MapReader& top, Scenario* s) const;
  controller::Pose2 PlaceOrPose(const Item& item, const map::Facility& facility,
                                std::string* place) const;
  void CheckFillets(const Item& fillet_item, const ReferenceSpec& ref) const;
};

// --- Sections -----------------------------------------------------------------------------------

void Parser::ParseRobot(const MapReader& top, Scenario* s) const {
  const std::optional<Item> section = Section(top, "robot");
  if (!section) {
    s->robot.Validate();  // the defaults; cannot fail unless the defaults are broken
    return;
  }
  const MapReader robot(*this, *section, "in robot", "robot.", {"l_f", "l_r", "length", "width"});
  if (auto v = robot.Get("l_f")) s->robot.l_f = Number(*v);
  if (auto v = robot.Get("l_r")) s->robot.l_r = Number(*v);
  if (auto v = robot.Get("length")) s->robot.length = Number(*v);
  if (auto v = robot.Get("width")) s->robot.width = Number(*v);
  try {
    s->robot.Validate();
  } catch (const std::invalid_argument& e) {
    // Point at the offending key when the message names one ("VehicleGeometry.l_f = ...").
    const std::string what = e.what();
    int line = robot.line();
    for (const char* key : {"l_f", "l_r", "length", "width"}) {
      if (what.rfind(std::string("VehicleGeometry.") + key + " ", 0) == 0) {
        if (auto v = robot.Get(key)) line = v->line;
      }
    }
    Fail(line, "robot: " + what);
  }
}

void Parser::ParseController(const MapReader& top, Scenario* s) const {
  controller::MpcSettings& c = s->controller;
  const std::optional<Item> section = Section(top, "controller");
  if (!section) {
    c.Validate();
    return;
  }
  const MapReader m(*this, *section, "in controller", "controller.",
                    {"variant",
                     "horizon_steps",
                     "control_steps",
                     "sample_time",
                     "q_diag",
                     "r_diag",
                     "u_max",
                     "u_min",
                     "du_max",
                     "du_min",
                     "wheel_speed_max",
                     "wheel_speed_min",
                     "speed_difference_bound",
                     "a_obs",
                     "b_obs",
                     "a_boundary",
                     "b_boundary",
                     "apf_cutoff_distance",
                     "apf_min_distance",
                     "apf_heading_terms",
                     "wall_constraints",
                     "wall_margin",
                     "obstacle_constraints",
                     "obstacle_margin",
                     "separation_range",
                     "max_heading_error",
                     "lookahead_steps",
                     "blocking_clearance",
                     "pass_clearance",
                     "min_gap_clearance",
                     "shift_ramp_length",
                     "candidate_hysteresis",
                     "collision_penalty"});
  if (auto v = m.Get("variant")) {
    try {
      c.variant = controller::ParseVariant(String(*v));
    } catch (const std::invalid_argument& e) {
      Fail(v->line, v->label + ": " + e.what());
    }
  }
  if (auto v = m.Get("horizon_steps")) c.horizon_steps = Integer(*v);
  if (auto v = m.Get("control_steps")) c.control_steps = Integer(*v);
  if (auto v = m.Get("sample_time")) c.sample_time = Number(*v);
  if (auto v = m.Get("q_diag")) c.q_diag = Vector<5>(*v);
  if (auto v = m.Get("r_diag")) c.r_diag = Vector<4>(*v);
  // The lower limits default to the negated upper ones *of this file*: overriding only u_max keeps
  // the limits symmetric, as Table I's are.
  if (auto v = m.Get("u_max")) c.u_max = Vector<4>(*v);
  c.u_min = -c.u_max;
  if (auto v = m.Get("u_min")) c.u_min = Vector<4>(*v);
  if (auto v = m.Get("du_max")) c.du_max = Vector<4>(*v);
  c.du_min = -c.du_max;
  if (auto v = m.Get("du_min")) c.du_min = Vector<4>(*v);
  if (auto v = m.Get("wheel_speed_max")) c.wheel_speed_max = Number(*v);
  if (auto v = m.Get("wheel_speed_min")) c.wheel_speed_min = Number(*v);
  if (auto v = m.Get("speed_difference_bound")) c.speed_difference_bound = Number(*v);
  if (auto v = m.Get("a_obs")) c.a_obs = Number(*v);
  if (auto v = m.Get("b_obs")) c.b_obs = Number(*v);
  if (auto v = m.Get("a_boundary")) c.a_boundary = Number(*v);
  if (auto v = m.Get("b_boundary")) c.b_boundary = Number(*v);
  if (auto v = m.Get("apf_cutoff_distance")) c.apf_cutoff_distance = Number(*v);
  if (auto v = m.Get("apf_min_distance")) c.apf_min_distance = Number(*v);
  if (auto v = m.Get("apf_heading_terms")) c.apf_heading_terms = Bool(*v);
  if (auto v = m.Get("wall_constraints")) c.wall_constraints = Bool(*v);
  if (auto v = m.Get("wall_margin")) c.wall_margin = Number(*v);
  if (auto v = m.Get("obstacle_constraints")) c.obstacle_constraints = Bool(*v);
  if (auto v = m.Get("obstacle_margin")) c.obstacle_margin = Number(*v);
  if (auto v = m.Get("separation_range")) c.separation_range = Number(*v);
  if (auto v = m.Get("max_heading_error")) c.max_heading_error = Number(*v);
  if (auto v = m.Get("lookahead_steps")) c.lookahead_steps = Integer(*v);
  if (auto v = m.Get("blocking_clearance")) c.blocking_clearance = Number(*v);
  if (auto v = m.Get("pass_clearance")) c.pass_clearance = Number(*v);
  if (auto v = m.Get("min_gap_clearance")) c.min_gap_clearance = Number(*v);
  if (auto v = m.Get("shift_ramp_length")) c.shift_ramp_length = Number(*v);
  if (auto v = m.Get("candidate_hysteresis")) c.candidate_hysteresis = Number(*v);
  if (auto v = m.Get("collision_penalty")) c.collision_penalty = Number(*v);
  try {
    c.Validate();
  } catch (const std::invalid_argument& e) {
    // MpcSettings::Validate names the field ("MpcSettings.u_max[2] = ..."); the YAML key is the
    // same name, so the message can point at its line (or at the section when it was defaulted).
    const std::string what = e.what();
    int line = m.line();
    constexpr std::string_view kOwner = "MpcSettings.";
    if (what.rfind(kOwner, 0) == 0) {
      std::size_t end = kOwner.size();
      while (end < what.size() &&
             (std::isalnum(static_cast<unsigned char>(what[end])) != 0 || what[end] == '_')) {
        ++end;
      }
      if (auto v = m.Get(std::string_view(what).substr(kOwner.size(), end - kOwner.size()))) {
        line = v->line;
      }
    }
    Fail(line, "controller: " + what);
  }
}

void Parser::CheckFillets(const Item& fillet_item, const ReferenceSpec& ref) const {
  const std::vector<Vec2>& p = ref.polyline;
  const std::size_t n = p.size();
  // Tangent length of each corner: the distance from the corner to where its arc meets a leg.
  std::vector<double> tangent(n, 0.0);
  std::vector<double> turn(n, 0.0);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const Vec2 d0 = (p[i] - p[i - 1]).normalized();
    const Vec2 d1 = (p[i + 1] - p[i]).normalized();
    turn[i] = std::atan2(std::abs(d0.x() * d1.y() - d0.y() * d1.x()), d0.dot(d1));
    tangent[i] = ref.fillet_radius * std::tan(0.5 * turn[i]);
  }
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double leg = (p[k + 1] - p[k]).norm();
    const double needed = tangent[k] + tangent[k + 1];
    if (needed <= leg * (1.0 + 1e-9)) continue;
    std::string what =
        "reference.fillet_radius = " + FormatNumber(ref.fillet_radius, 10) + " does not fit: ";
    auto corner = [&](std::size_t i) {
      return "the fillet at point " + std::to_string(i) + " " + FmtPoint(p[i]) + " (turn " +
             FormatNumber(turn[i] / kDegToRad, 10) + " deg) needs " + FormatNumber(tangent[i], 10) +
             " m";
    };
    if (tangent[k] > 0.0 && tangent[k + 1] > 0.0) {
      what += corner(k) + " and " + corner(k + 1) + " of the leg between them";
    } else {
      what += corner(tangent[k] > 0.0 ? k : k + 1) + " of the leg from point " + std::to_string(k) +
              " to point " + std::to_string(k + 1);
    }
    what += ", which is only " + FormatNumber(leg, 10) + " m long";
    Fail(fillet_item.line, what);
  }
}

void Parser::ParseReference(const MapReader& top, Scenario* s) const {
  const MapReader r(*this, top.Require("reference"), "in reference", "reference.",
                    {"polyline", "fillet_radius", "speed", "heading"});
  ReferenceSpec& ref = s->reference;
  const Item polyline = r.Require("polyline");
  {
    // Count distinct points first, so that [[1, 1], [1, 1]] is reported as what it is.
    std::vector<Vec2> distinct;
    for (const Item& e : Elements(polyline)) {
      const Vec2 p = Point(e);
      if (std::find(distinct.begin(), distinct.end(), p) == distinct.end()) distinct.push_back(p);
    }
    if (distinct.size() < 2) {
      Fail(polyline.line, "reference.polyline needs at least 2 distinct points, got " +
                              std::to_string(distinct.size()));
    }
  }
  ref.polyline = Polyline(polyline, 2);
  for (std::size_t i = 1; i + 1 < ref.polyline.size(); ++i) {
    const Vec2 d0 = (ref.polyline[i] - ref.polyline[i - 1]).normalized();
    const Vec2 d1 = (ref.polyline[i + 1] - ref.polyline[i]).normalized();
    // A reversal has no defined tangent heading and no fillet; progress along it is ambiguous.
    if (d0.dot(d1) < -1.0 + 1e-12) {
      Fail(polyline.line, "reference.polyline turns back on itself at point " + std::to_string(i) +
                              " " + FmtPoint(ref.polyline[i]));
    }
  }
  if (auto v = r.Get("fillet_radius")) {
    ref.fillet_radius = NonNegative(*v);
    CheckFillets(*v, ref);
  }
  if (auto v = r.Get("speed")) {
    ref.speed = Number(*v);
    Require(ref.speed > 0.0 && ref.speed <= 10.0, *v, ref.speed, "in (0, 10] m/s");
  }
  ref.heading_mode = ReferenceSpec::HeadingMode::kTangent;
  ref.fixed_heading = 0.0;
  if (auto v = r.Get("heading")) {
    if (v->node.IsScalar()) {
      if (v->node.Scalar() != "tangent") {
        Fail(v->line, "reference.heading: unknown heading mode '" + v->node.Scalar() +
                          "' (expected tangent or {fixed_deg: <degrees>})");
      }
    } else if (v->node.IsMap()) {
      const MapReader h(*this, *v, "in reference.heading", "reference.heading.", {"fixed_deg"});
      ref.heading_mode = ReferenceSpec::HeadingMode::kFixed;
      ref.fixed_heading = Number(h.Require("fixed_deg")) * kDegToRad;
    } else {
      Fail(v->line, "reference.heading: expected tangent or {fixed_deg: <degrees>}, got " +
                        Describe(v->node));
    }
  }
}

void Parser::ParseStart(const MapReader& top, Scenario* s) const {
  // Defaults: at rest on the reference's first point, facing the reference heading there.
  const ReferenceSpec& ref = s->reference;
  const Vec2 first_leg = ref.polyline[1] - ref.polyline[0];
  double x = ref.polyline[0].x();
  double y = ref.polyline[0].y();
  double heading = ref.heading_mode == ReferenceSpec::HeadingMode::kFixed
                       ? ref.fixed_heading
                       : std::atan2(first_leg.y(), first_leg.x());
  double v_f = 0.0, v_r = 0.0, delta_f = 0.0, delta_r = 0.0;
  if (const std::optional<Item> section = Section(top, "start")) {
    const MapReader m(*this, *section, "in start", "start.",
                      {"x", "y", "heading_deg", "v_f", "v_r", "delta_f_deg", "delta_r_deg"});
    if (auto v = m.Get("x")) x = Number(*v);
    if (auto v = m.Get("y")) y = Number(*v);
    if (auto v = m.Get("heading_deg")) heading = Number(*v) * kDegToRad;
    for (auto [key, speed] : {std::pair{"v_f", &v_f}, std::pair{"v_r", &v_r}}) {
      if (auto v = m.Get(key)) {
        *speed = Number(*v);
        Require(std::abs(*speed) <= 10.0, *v, *speed, "in [-10, 10] m/s");
      }
    }
    // The first step's input-rate constraint starts from these angles, so they must already lie
    // within the controller's steering limits or the first QP has no solution.
    const controller::MpcSettings& c = s->controller;
    for (auto [key, angle, index] : {std::tuple{"delta_f_deg", &delta_f, controller::kDeltaF},
                                     std::tuple{"delta_r_deg", &delta_r, controller::kDeltaR}}) {
      if (auto v = m.Get(key)) {
        const double deg = Number(*v);
        *angle = deg * kDegToRad;
        const double lo = c.u_min[index], hi = c.u_max[index];
        if (*angle < lo - 1e-12 || *angle > hi + 1e-12) {
          Fail(v->line, v->label + " = " + FormatNumber(deg, 10) +
                            " is outside the controller's steering limits [" +
                            FormatNumber(lo / kDegToRad, 10) + ", " +
                            FormatNumber(hi / kDegToRad, 10) +
                            "] deg (controller.u_min/u_max, radians)");
        }
      }
    }
  }
  s->start_state << x, y, heading, v_f, v_r;
  s->start_input << 0.0, 0.0, delta_f, delta_r;
}

void Parser::ParseObstacles(const MapReader& top, Scenario* s) const {
  const std::optional<Item> section = Section(top, "obstacles");
  if (!section) return;
  const std::vector<Item> elements = Elements(*section);
  for (std::size_t i = 0; i < elements.size(); ++i) {
    const Item& element = elements[i];
    // The name labels every later message about this obstacle, so it is read before the rest.
    std::string name = "O" + std::to_string(i + 1);
    if (element.node.IsMap()) {
      for (auto it = element.node.begin(); it != element.node.end(); ++it) {
        const YAML::Node key = it->first;
        const YAML::Node value = it->second;
        if (key.IsScalar() && key.Scalar() == "name") {
          const int key_line = LineOf(key, element.line);
          name = String({value, LineOf(value, key_line), element.label + ".name"});
          if (name.empty()) Fail(key_line, element.label + ".name is empty");
        }
      }
    }
    for (const ObstacleSpec& other : s->obstacles) {
      if (other.name == name) Fail(element.line, "obstacle name '" + name + "' is used twice");
    }
    const std::string where = "obstacle '" + name + "'";
    const MapReader m(
        *this, element, "in " + where, where + ": ",
        {"name", "box", "polygon", "pose", "velocity", "turn_rate_deg", "appear", "disappear"});
    ObstacleSpec spec;
    spec.name = name;
    controller::Obstacle& o = spec.obstacle;
    o.id = static_cast<int>(i) + 1;

    const std::optional<Item> box = m.Get("box");
    const std::optional<Item> polygon = m.Get("polygon");
    if (box && polygon) Fail(polygon->line, where + " has both box and polygon; give one");
    if (!box && !polygon) Fail(m.line(), where + " needs a shape: box or polygon");
    if (box) {
      const MapReader b(*this, *box, "in " + where + ": box", box->label + ".",
                        {"length", "width"});
      const double length = Positive(b.Require("length"));
      const double width = Positive(b.Require("width"));
      o.shape = controller::ConvexPolygon::Rectangle(controller::Pose2{}, length, width);
    } else {
      std::vector<Vec2> vertices;
      for (const Item& e : Elements(*polygon)) vertices.push_back(Point(e));
      try {
        o.shape = controller::ConvexPolygon::FromVertices(vertices);
      } catch (const std::invalid_argument& e) {
        Fail(polygon->line, polygon->label + ": " + e.what());
      }
    }

    const Item pose_item = m.Require("pose");
    const MapReader pose(*this, pose_item, "in " + where + ": pose", pose_item.label + ".",
                         {"x", "y", "heading_deg"});
    o.pose.x = Number(pose.Require("x"));
    o.pose.y = Number(pose.Require("y"));
    if (auto v = pose.Get("heading_deg")) o.pose.heading = Number(*v) * kDegToRad;
    if (auto v = m.Get("velocity")) o.velocity = Point(*v);
    if (auto v = m.Get("turn_rate_deg")) o.turn_rate = Number(*v) * kDegToRad;
    if (auto v = m.Get("appear")) spec.appear_time = NonNegative(*v);
    if (auto v = m.Get("disappear")) {
      spec.disappear_time = Number(*v);
      if (!(spec.disappear_time > spec.appear_time)) {
        Fail(v->line, where + ": disappear (" + FormatNumber(spec.disappear_time, 10) +
                          " s) must be after appear (" + FormatNumber(spec.appear_time, 10) +
                          " s)");
      }
    }
    s->obstacles.push_back(std::move(spec));
  }
}

controller::Pose2 Parser::PlaceOrPose(const Item& item, const map::Facility& facility,
                                      std::string* place) const {
  if (item.node.IsScalar()) {
    const std::string name = String(item);
    try {
      const map::Place& p = map::RequirePlace(facility, name);
      *place = p.name;
      return p.pose;
    } catch (const std::invalid_argument& e) {
      Fail(item.line, item.label + ": " + e.what());
    }
  }
  const MapReader m(*this, item, "in " + item.label, item.label + ".", {"x", "y", "heading_deg"});
  controller::Pose2 pose;
  pose.x = Number(m.Require("x"));
  pose.y = Number(m.Require("y"));
  if (auto v = m.Get("heading_deg")) pose.heading = Number(*v) * kDegToRad;
  return pose;
}

void Parser::ParseFleet(const MapReader& top, Scenario* s) const {
  for (const char* single : {"robot", "walls", "reference", "start"}) {
    if (top.Has(single)) {
      Fail(top.KeyLine(single), std::string("'") + single +
                                    "' belongs to a single-robot scenario; a fleet scenario "
                                    "(with 'robots') plans each robot's route on its facility");
    }
  }
  map::Facility facility;
  if (auto v = top.Get("facility")) {
    const std::string name = String(*v);
    if (name != "builtin") {
      std::filesystem::path path(name);
      if (path.is_relative()) path = std::filesystem::path(file()).parent_path() / path;
      s->facility_path = path.string();
    }
  }
  try {
    facility =
        s->facility_path.empty() ? map::DefaultFacility() : map::LoadFacility(s->facility_path);
  } catch (const std::invalid_argument& e) {
    Fail(top.KeyLine("facility"), std::string("facility: ") + e.what());
  }
  const Item robots = top.Require("robots");
  const std::vector<Item> elements = Elements(robots);
  if (elements.empty()) Fail(robots.line, "robots: a fleet scenario needs at least one robot");
  for (const Item& element : elements) {
    const MapReader m(*this, element, "in " + element.label, element.label + ".",
                      {"id", "kind", "start", "goal", "depart"});
    FleetRobotSpec r;
    r.id = String(m.Require("id"));
    if (r.id.empty()) Fail(m.KeyLine("id"), element.label + ".id is empty");
    for (const FleetRobotSpec& other : s->robots) {
      if (other.id == r.id) Fail(m.KeyLine("id"), "robot id '" + r.id + "' is used twice");
    }
    if (auto v = m.Get("kind")) {
      r.kind = String(*v);
      if (r.kind != "bed" && r.kind != "cart") {
        Fail(v->line, "robot '" + r.id + "': kind must be bed or cart, got '" + r.kind + "'");
      }
    }
    r.start = PlaceOrPose(m.Require("start"), facility, &r.start_place);
    r.goal = PlaceOrPose(m.Require("goal"), facility, &r.goal_place);
    if (auto v = m.Get("depart")) r.depart_time = NonNegative(*v);
    s->robots.push_back(std::move(r));
  }
}

Scenario Parser::Parse(const YAML::Node& root) const {
  const MapReader top(*this, Item{root, LineOf(root, 1), ""}, "at top level", "",
                      {"name", "description", "robot", "walls", "reference", "start", "obstacles",
                       "end", "plant", "controller", "facility", "robots"});
  Scenario s;
  if (auto v = top.Get("name")) {
    s.name = String(*v);
  } else {
    s.name = std::filesystem::path(file()).stem().string();
  }
  if (auto v = top.Get("description")) s.description = String(*v);

  if (top.Has("robots")) {
    ParseController(top, &s);
    ParseFleet(top, &s);
  } else {
    if (top.Has("facility")) {
      Fail(top.KeyLine("facility"),
           "'facility' belongs to a fleet scenario; add 'robots' or remove it");
    }
    ParseRobot(top, &s);
    ParseController(top, &s);  // before start: the start steering is checked against its limits
    if (const std::optional<Item> walls = Section(top, "walls")) {
      for (const Item& polyline : Elements(*walls)) s.walls.push_back(Polyline(polyline, 2));
    }
    ParseReference(top, &s);
    ParseStart(top, &s);
  }
  ParseObstacles(top, &s);

  if (const std::optional<Item> section = Section(top, "end")) {
    const MapReader end(*this, *section, "in end", "end.", {"max_time", "reach_reference_end"});
    if (auto v = end.Get("max_time")) {
      s.end.max_time = Number(*v);
      Require(s.end.max_time > 0.0 && s.end.max_time <= 86400.0, *v, s.end.max_time,
              "in (0, 86400] s");
    }
    if (auto v = end.Get("reach_reference_end")) s.end.reach_reference_end = Bool(*v);
  }
  if (const std::optional<Item> section = Section(top, "plant")) {
    const MapReader plant(*this, *section, "in plant", "plant.", {"substeps"});
    if (auto v = plant.Get("substeps")) {
      s.plant.substeps = Integer(*v);
      Require(s.plant.substeps >= 1 && s.plant.substeps <= 100000, *v, s.plant.substeps,
              "in [1, 100000]");
    }
  }
  return s;
}

}  // namespace

std::vector<controller::Segment> Scenario::WallSegments() const {
  std::vector<controller::Segment> segments;
  for (const std::vector<Vec2>& polyline : walls) {
    for (std::size_t i = 1; i < polyline.size(); ++i) {
      segments.push_back(controller::Segment{polyline[i - 1], polyline[i]});
    }
  }
  return segments;
}

Scenario ParseScenario(const std::string& yaml_text, const std::string& name_for_errors) {
  const Parser parser(name_for_errors);
  const YAML::Node root =
      map::yaml::LoadDocument(parser, yaml_text, "a scenario", "docs/scenario-format.md");
  try {
    return parser.Parse(root);
  } catch (const YAML::Exception& e) {
    // Not expected (the parser never converts with as<>), but a library error must still come out
    // in the documented shape.
    parser.Fail(e.mark.is_null() ? 0 : e.mark.line + 1, e.msg);
  }
}

Scenario LoadScenario(const std::string& path) {
  Scenario scenario = ParseScenario(map::yaml::ReadTextFile(path, "scenario file"), path);
  scenario.source_path = path;
  return scenario;
}

}  // namespace wardfleet::runs
