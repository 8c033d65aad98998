// `map places`, `route` and `map render` (docs/cli.md): what a person uses to look at the facility,
// the map and the routes the planner finds in it.

#include "map_commands.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <tuple>
#include <utility>
#include <vector>

#include "wardfleet/controller/checks.hpp"
#include "wardfleet/controller/settings.hpp"
#include "wardfleet/figures/ward_picture.hpp"
#include "wardfleet/fleet/coordinator.hpp"
#include "wardfleet/fleet/robot.hpp"
#include "wardfleet/fleet/sections.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/floor_generator.hpp"
#include "wardfleet/map/grid.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/map/yaml_reader.hpp"
#include "wardfleet/planner/planner.hpp"
#include "wardfleet/planner/trajectory.hpp"
#include "wardfleet/proto/json_output.hpp"
#include "wardfleet/runs/fleet_runner.hpp"

namespace wardfleet::cli {

namespace {

namespace fs = std::filesystem;
namespace plot = figures::plot;

using controller::Pose2;
using controller::Vec2;
using plot::Color;
using Clock = std::chrono::steady_clock;

constexpr double kDeg = 180.0 / std::numbers::pi;

// An error in writing results, as opposed to bad input.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void PrintError(const std::string& message) {
  std::fprintf(stderr, "wardfleet: error: %s\n", message.c_str());
}

// The facility file named on the command line, or the built-in ward. Throws std::invalid_argument
// ("FILE:LINE: what") for a bad file.
map::Facility LoadOrDefault(const std::string& file) {
  return file.empty() ? map::DefaultFacility() : map::LoadFacility(file);
}

// --- Places and poses on the command line -------------------------------------------------------

std::string_view Trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::optional<double> ParseNumber(std::string_view text) {
  std::string_view s = Trim(text);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return std::nullopt;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

// One end of a route as given on the command line.
struct Endpoint {
  std::string text;   // as typed
  std::string place;  // the place's name; empty for a pose
  Pose2 pose;
};

// FROM or TO: a place name, or a pose X,Y,HEADING_DEG (anything with a comma is a pose). Throws
// std::invalid_argument naming what is wrong: an unknown place (with the closest names) or a
// malformed pose.
Endpoint ResolveEndpoint(const map::Facility& facility, const std::string& text,
                         const char* which) {
  Endpoint e;
  e.text = text;
  const std::string quoted = "'" + text + "'";
  if (text.find(',') != std::string::npos) {
    std::vector<std::string_view> fields;
    std::string_view rest = text;
    for (;;) {
      const std::size_t comma = rest.find(',');
      fields.push_back(rest.substr(0, comma));
      if (comma == std::string_view::npos) break;
      rest.remove_prefix(comma + 1);
    }
    const std::string form =
        "a pose is X,Y,HEADING_DEG: three numbers, metres and degrees, e.g. "
        "12.5,17.3,90";
    if (fields.size() != 3) {
      throw std::invalid_argument(std::string(which) + ": malformed pose " + quoted + ": " +
                                  std::to_string(fields.size()) + " fields; " + form);
    }
    std::array<double, 3> v{};
    const char* names[] = {"X", "Y", "HEADING_DEG"};
    for (std::size_t i = 0; i < 3; ++i) {
      const std::optional<double> n = ParseNumber(fields[i]);
      if (!n) {
        throw std::invalid_argument(std::string(which) + ": malformed pose " + quoted + ": " +
                                    names[i] + " '" + std::string(Trim(fields[i])) +
                                    "' is not a finite number; " + form);
      }
      v[i] = *n;
    }
    e.pose = {v[0], v[1], std::remainder(v[2] / kDeg, 2.0 * std::numbers::pi)};
    return e;
  }
  if (const map::Place* p = facility.FindPlace(text)) {
    e.place = p->name;
    e.pose = p->pose;
    return e;
  }
  std::string message =
      std::string(which) + ": unknown place " + quoted + " in facility '" + facility.name + "'";
  const std::vector<std::string> closest = map::ClosestPlaces(facility, text);
  if (!closest.empty()) {
    message += "; closest: ";
    for (std::size_t i = 0; i < closest.size(); ++i) message += (i ? ", " : "") + closest[i];
  }
  message += " (`wardfleet map places` lists them; a pose is written X,Y,HEADING_DEG)";
  throw std::invalid_argument(message);
}

// Both ends; a bad one is reported on standard error, and both are looked at before this throws
// std::invalid_argument (the message of the last bad one).
std::pair<Endpoint, Endpoint> ResolveEnds(const map::Facility& facility, const std::string& from,
                                          const std::string& to) {
  std::pair<Endpoint, Endpoint> ends;
  std::optional<std::string> first_error;
  try {
    ends.first = ResolveEndpoint(facility, from, "FROM");
  } catch (const std::invalid_argument& e) {
    first_error = e.what();
  }
  try {
    ends.second = ResolveEndpoint(facility, to, "TO");
  } catch (const std::invalid_argument& e) {
    if (first_error) PrintError(*first_error);
    throw;
  }
  if (first_error) throw std::invalid_argument(*first_error);
  return ends;
}

planner::Footprint FootprintOf(const std::string& robot) {
  // The footprints the fleet plans with (fleet::RobotModel: both kinds head first), so that this
  // command shows the routes the fleet's robots get.
  if (robot == "bed") return fleet::RobotModel::Bed().footprint();
  if (robot == "cart") return fleet::RobotModel::Cart().footprint();
  throw std::invalid_argument("unknown robot '" + robot + "' (bed or cart)");
}

// --- Planning -----------------------------------------------------------------------------------

struct Planned {
  planner::Route route;
  planner::Trajectory trajectory;  // empty unless the route is ok
  double roadmap_build_ms = 0.0;
  double plan_time_ms = 0.0;
  std::size_t milestones = 0;
};

// Builds the planner on the map's grid (the roadmap: the expensive part), plans once and
// time-parameterises the route.
Planned PlanRoute(const map::WorldMap& world, const planner::Footprint& footprint,
                  const Pose2& start, const Pose2& goal, std::uint32_t seed) {
  Planned out;
  planner::SeedOmpl(seed);
  const Clock::time_point t_build = Clock::now();
  planner::RoutePlanner route_planner(world.grid(), footprint, fleet::FleetPlannerSettings(),
                                      planner::KeyPoses(world.facility(), footprint));
  out.roadmap_build_ms = MsSince(t_build);
  out.milestones = route_planner.RoadmapMilestones();
  const Clock::time_point t_plan = Clock::now();
  out.route = route_planner.Plan(start, goal);
  out.plan_time_ms = MsSince(t_plan);
  if (out.route.ok()) {
    const planner::SpeedSettings speed{};
    out.trajectory =
        planner::TimeParameterise(out.route.poses,
                                  controller::VehicleGeometry{.l_f = footprint.l_f,
                                                              .l_r = footprint.l_r,
                                                              .length = footprint.length,
                                                              .width = footprint.width},
                                  speed, planner::FacilitySpeedLimit(world.facility(), speed));
  }
  return out;
}

nlohmann::ordered_json PoseJson(const Pose2& p) {
  return nlohmann::ordered_json::array({p.x, p.y, p.heading});
}

// Creates the output's folder and checks that the file can be written, before the expensive work.
void CheckWritable(const fs::path& path) {
  std::error_code ec;
  if (path.has_parent_path()) {
    fs::create_directories(path.parent_path(), ec);
    if (ec) {
      throw OutputError("cannot write " + path.string() + ": cannot create " +
                        path.parent_path().string() + ": " + ec.message());
    }
  }
  const bool existed = fs::exists(path, ec);
  {
    std::ofstream probe(path, std::ios::app | std::ios::binary);
    if (!probe) {
      throw OutputError("cannot write " + path.string() + ": " +
                        std::generic_category().message(errno));
    }
  }
  if (!existed) fs::remove(path, ec);
}

}  // namespace

// --- map places ---------------------------------------------------------------------------------

int MapGenerate(const GenerateOptions& options) {
  map::FloorPlanSettings settings;
  settings.seed = options.seed;
  if (!options.layout.empty()) {
    settings.layout = map::ParseFloorLayout(options.layout);
    if (!settings.layout) {
      PrintError("unknown layout '" + options.layout + "': expected ring, crossing, spine or grid");
      return kExitBadInput;
    }
  }
  settings.min_corridor_width = options.min_width;
  settings.max_corridor_width = options.max_width;
  settings.homes = options.homes;
  map::FloorPlan plan;
  try {
    plan = map::GenerateFloorPlan(settings);
  } catch (const std::invalid_argument& e) {
    PrintError(e.what());
    return kExitBadInput;
  }
  if (options.out.empty()) {
    std::cout << plan.yaml;
  } else {
    std::ofstream file(options.out);
    file << plan.yaml;
    file.close();
    if (!file) {
      PrintError("cannot write " + options.out);
      return kExitOutputFailed;
    }
  }
  std::string widths;
  for (const auto& [name, width] : plan.corridors) {
    widths += (widths.empty() ? "" : ", ") + name + " " + controller::FormatFixed(width, 1);
  }
  std::string dead_ends;
  for (const std::string& d : plan.dead_ends) dead_ends += (dead_ends.empty() ? "" : ", ") + d;
  std::fprintf(stderr, "%s: %s floor, %.1f m x %.1f m; corridors (m): %s; dead ends: %s%s%s\n",
               plan.name.c_str(), std::string(map::ToString(plan.layout)).c_str(), plan.width,
               plan.height, widths.c_str(), dead_ends.empty() ? "none" : dead_ends.c_str(),
               options.out.empty() ? "" : "; written to ", options.out.c_str());
  return 0;
}

int MapPlaces(const std::string& facility_file, bool json) {
  map::Facility facility;
  try {
    facility = LoadOrDefault(facility_file);
  } catch (const std::invalid_argument& e) {
    PrintError(e.what());
    return kExitBadInput;
  }
  if (json) {
    nlohmann::ordered_json places = nlohmann::ordered_json::array();
    for (const map::Place& p : facility.places) {
      places.push_back({{"name", p.name},
                        {"kind", std::string(map::ToString(p.kind))},
                        {"x", p.pose.x},
                        {"y", p.pose.y},
                        {"heading", p.pose.heading},
                        {"room", p.room}});
    }
    std::cout << proto::DumpJson(
                     nlohmann::ordered_json{{"facility", facility.name}, {"places", places}})
              << '\n';
    return 0;
  }
  std::printf("%-22s %-15s %9s %9s %12s  %s\n", "name", "kind", "x [m]", "y [m]", "heading_deg",
              "room");
  for (const map::Place& p : facility.places) {
    std::printf("%-22s %-15s %9.3f %9.3f %12.1f  %s\n", p.name.c_str(),
                std::string(map::ToString(p.kind)).c_str(), p.pose.x, p.pose.y,
                p.pose.heading * kDeg, p.room.empty() ? "-" : p.room.c_str());
  }
  std::printf("%zu places in %s (%s)\n", facility.places.size(), facility.name.c_str(),
              facility.source.c_str());
  return 0;
}

// --- route --------------------------------------------------------------------------------------

int Route(const RouteOptions& options) {
  map::Facility facility;
  Endpoint from, to;
  planner::Footprint footprint;
  try {
    facility = LoadOrDefault(options.facility_file);
    footprint = FootprintOf(options.robot);
    std::tie(from, to) = ResolveEnds(facility, options.from, options.to);
  } catch (const std::invalid_argument& e) {
    PrintError(e.what());
    return kExitBadInput;
  }

  Planned planned;
  double map_build_ms = 0.0;
  try {
    const Clock::time_point t_map = Clock::now();
    const map::WorldMap world(facility);
    map_build_ms = MsSince(t_map);
    planned = PlanRoute(world, footprint, from.pose, to.pose, options.seed);
  } catch (const std::invalid_argument& e) {
    PrintError(e.what());
    return kExitBadInput;
  }
  const planner::Route& r = planned.route;
  const double duration = planned.trajectory.duration();

  if (options.json) {
    nlohmann::ordered_json j;
    j["status"] = planner::ToString(r.status);
    if (!r.ok()) j["reason"] = r.reason;
    j["from"] = from.text;
    j["to"] = to.text;
    j["robot"] = options.robot;
    j["facility"] = facility.name;
    j["seed"] = options.seed;
    j["length"] = r.length;
    j["min_clearance"] = r.min_clearance;
    j["duration"] = duration;
    j["plan_time_ms"] = planned.plan_time_ms;
    j["roadmap_build_ms"] = planned.roadmap_build_ms;
    j["roadmap_milestones"] = planned.milestones;
    j["map_build_ms"] = map_build_ms;
    j["iterations"] = r.iterations;
    j["from_pose"] = PoseJson(from.pose);
    j["to_pose"] = PoseJson(to.pose);
    nlohmann::ordered_json path = nlohmann::ordered_json::array();
    for (const Pose2& p : r.poses) path.push_back(PoseJson(p));
    j["path"] = std::move(path);
    std::cout << proto::DumpJson(j) << '\n';
  } else {
    std::printf("route %s -> %s: %s (%.1f x %.1f m), facility %s, seed %u\n", from.text.c_str(),
                to.text.c_str(), options.robot.c_str(), footprint.length, footprint.width,
                facility.name.c_str(), options.seed);
    std::printf("status          %s\n", planner::ToString(r.status));
    if (!r.ok()) std::printf("reason          %s\n", r.reason.c_str());
    if (r.ok()) {
      std::printf("length          %.2f m\n", r.length);
      std::printf("min_clearance   %.3f m\n", r.min_clearance);
      std::printf("duration        %.1f s\n", duration);
    }
    std::printf("plan_time_ms    %.1f (%d planner iterations)\n", planned.plan_time_ms,
                r.iterations);
    std::printf("roadmap         %.0f ms to build, %zu milestones (the map: %.0f ms)\n",
                planned.roadmap_build_ms, planned.milestones, map_build_ms);
    if (r.ok()) {
      std::printf("path            %zu poses: x [m], y [m], heading [deg]\n", r.poses.size());
      for (const Pose2& p : r.poses) {
        std::printf("  %9.3f %9.3f %8.1f\n", p.x, p.y, p.heading * kDeg);
      }
    }
  }
  if (!r.ok()) {
    std::fprintf(stderr, "wardfleet: route %s -> %s: %s: %s\n", from.text.c_str(), to.text.c_str(),
                 planner::ToString(r.status), r.reason.c_str());
    return kExitRouteNotOk;
  }
  return 0;
}

// --- map render ---------------------------------------------------------------------------------

int MapRender(const RenderOptions& options) {
  map::Facility facility;
  planner::Footprint footprint;
  std::optional<std::pair<Endpoint, Endpoint>> ends;
  try {
    facility = LoadOrDefault(options.facility_file);
    footprint = FootprintOf(options.robot);
    if (!options.route.empty()) {
      if (options.route.size() != 2) {
        throw std::invalid_argument("--route takes two arguments, FROM and TO");
      }
      ends = ResolveEnds(facility, options.route[0], options.route[1]);
    }
  } catch (const std::invalid_argument& e) {
    PrintError(e.what());
    return kExitBadInput;
  }
  try {
    CheckWritable(options.out);
  } catch (const OutputError& e) {
    PrintError(e.what());
    return kExitOutputFailed;
  }

  std::optional<Planned> planned;
  try {
    const map::WorldMap world(facility);
    if (ends) {
      planned = PlanRoute(world, footprint, ends->first.pose, ends->second.pose, options.seed);
    }

    figures::WardPicture picture(world, {.length = footprint.length, .width = footprint.width},
                                 options.width_px);
    // The fleet's traffic sections, doors' left out (the doors are drawn).
    std::vector<figures::WardPicture::Section> sections;
    for (const fleet::NarrowSection& n : fleet::NarrowSections(facility)) {
      if (!n.door) sections.push_back({n.polygon, n.junction});
    }
    picture.Legend(planned.has_value(), planned && planned->route.ok(), true);
    picture.DrawFloor();
    picture.DrawIsns();
    picture.DrawSections(sections);
    picture.DrawZones();
    picture.DrawObserved();
    picture.DrawSolid();
    picture.DrawPlaces();
    std::vector<std::string> route_places;
    char figure_title[256];
    std::snprintf(figure_title, sizeof figure_title,
                  "%s: %zu rooms, %zu places, %zu ceiling sensors (ISNs); %s footprints "
                  "%.1f x %.1f m, arrow: heading",
                  facility.name.c_str(), facility.rooms.size(), facility.places.size(),
                  facility.isns.size(), options.robot.c_str(), footprint.length, footprint.width);
    std::string axes_title = "the floor at robot height (" + facility.source + ")";
    if (planned) {
      const planner::Route& r = planned->route;
      std::vector<Vec2> points;
      for (const auto& q : planned->trajectory.points) points.emplace_back(q.x, q.y);
      picture.DrawRoute(r.poses, points, planned->trajectory.sample_time);
      picture.DrawEnds(ends->first.pose, ends->second.pose, r.ok());
      for (const Endpoint* e : {&ends->first, &ends->second}) {
        if (!e->place.empty()) route_places.push_back(e->place);
      }
      char text[512];
      if (r.ok()) {
        std::snprintf(text, sizeof text,
                      "route %s -> %s (%s): %.1f m, least clearance %.2f m, %.0f s at up to "
                      "%.0f km/h (seed %u)",
                      ends->first.text.c_str(), ends->second.text.c_str(), options.robot.c_str(),
                      r.length, r.min_clearance, planned->trajectory.duration(),
                      planner::SpeedSettings{}.cruise_speed * 3.6, options.seed);
      } else {
        std::snprintf(text, sizeof text, "route %s -> %s (%s): %s: %s", ends->first.text.c_str(),
                      ends->second.text.c_str(), options.robot.c_str(), planner::ToString(r.status),
                      r.reason.c_str());
      }
      axes_title = text;
    }
    picture.SetTitles(figure_title, axes_title);
    picture.DrawLabels(route_places);
    try {
      picture.Save(options.out);
    } catch (const std::runtime_error& e) {
      PrintError(e.what());
      return kExitOutputFailed;
    }
  } catch (const std::invalid_argument& e) {
    PrintError(e.what());
    return kExitBadInput;
  }
  std::printf("wrote %s\n", options.out.c_str());
  if (planned && !planned->route.ok()) {
    std::fprintf(stderr, "wardfleet: route %s -> %s: %s: %s\n", ends->first.text.c_str(),
                 ends->second.text.c_str(), planner::ToString(planned->route.status),
                 planned->route.reason.c_str());
    return kExitRouteNotOk;
  }
  return 0;
}

}  // namespace wardfleet::cli
