#include "wardfleet/cli/commands.hpp"

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "fleet_cli.hpp"
#include "map_commands.hpp"
#include "serve_config.hpp"
#include "sim_command.hpp"
#include "simulate_command.hpp"
#include "wardfleet/controller/checks.hpp"
#include "wardfleet/figures/figures.hpp"
#include "wardfleet/figures/ward_picture.hpp"
#include "wardfleet/fleet/job_store.hpp"
#include "wardfleet/planner/planner.hpp"
#include "wardfleet/proto/json_output.hpp"
#include "wardfleet/runs/fleet_runner.hpp"
#include "wardfleet/runs/report.hpp"
#include "wardfleet/runs/runner.hpp"
#include "wardfleet/runs/scenario.hpp"

#ifndef WARDFLEET_SOURCE_DIR
#define WARDFLEET_SOURCE_DIR "."
#endif

namespace wardfleet::cli {

namespace {

namespace fs = std::filesystem;

// An error in writing results, as opposed to a bad input file.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

runs::RunResult RunOne(const runs::Scenario& scenario, const fs::path& out_dir,
                       const std::string& dump_qp_dir) {
  std::unique_ptr<runs::QpDumper> dumper;
  runs::RunOptions options;
  if (!dump_qp_dir.empty()) {
    try {
      dumper = std::make_unique<runs::QpDumper>(dump_qp_dir);
    } catch (const std::runtime_error& e) {
      throw OutputError(e.what());
    }
    options.qp_observer = dumper.get();
    options.on_step = [&dumper](int step, double t) { dumper->BeginStep(step, t); };
  }
  runs::RunResult run = runs::RunScenario(scenario, options);
  try {
    if (dumper) dumper->Flush();
    if (!out_dir.empty()) {
      std::error_code ec;
      fs::create_directories(out_dir, ec);
      if (ec) throw std::runtime_error("cannot create " + out_dir.string() + ": " + ec.message());
      const std::string stem =
          scenario.name + "_" + controller::ToString(scenario.controller.variant);
      runs::WriteCsv(run, out_dir / (stem + ".csv"));
      figures::WriteRunFigure(run, out_dir / (stem + ".png"));
      std::ofstream(out_dir / (stem + "_summary.json"))
          << proto::DumpJson(runs::SummaryJson(run.summary), 2) << '\n';
    }
  } catch (const std::runtime_error& e) {
    throw OutputError(e.what());
  }
  return run;
}

void PrintTableHeader() {
  std::printf("%-28s %-9s %-9s %8s %8s %8s %8s %8s %7s %7s %7s %9s %9s\n", "scenario", "variant",
              "collision", "clr_obs", "clr_wall", "lat_rms", "lat_max", "max_dv", "limits",
              "reached", "time_s", "med_us", "p99_us");
}

void PrintTableRow(const runs::RunSummary& s) {
  char collision[32];
  if (s.collision) {
    std::snprintf(collision, sizeof collision, "at %.1fs", *s.collision_time);
  } else {
    std::snprintf(collision, sizeof collision, "no");
  }
  std::printf("%-28s %-9s %-9s %8.3f %8.3f %8.3f %8.3f %8.3f %7s %7s %7.1f %9.0f %9.0f\n",
              s.scenario.c_str(), controller::ToString(s.variant), collision,
              s.min_clearance_obstacles, s.min_clearance_walls, s.lateral_rms, s.lateral_max,
              s.max_speed_difference, s.limits_held ? "held" : "VIOLATED",
              s.reached_end ? "yes" : "no", s.time_to_end, s.step_time_us.median,
              s.step_time_us.p99);
}

void PrintFleetTable(const runs::FleetRunSummary& s) {
  auto clearance = [](double v) { return controller::FormatFixedOrDash(v, 3); };
  std::printf("%-14s %-5s %-8s %8s %7s %9s %8s %8s %8s %9s %7s\n", "robot", "kind", "route",
              "route_m", "reached", "time_s", "clr_rob", "clr_ppl", "clr_wall", "fallbacks",
              "replans");
  for (const runs::FleetRobotSummary& r : s.robots) {
    std::printf("%-14s %-5s %-8s %8.1f %7s %9.1f %8s %8s %8s %9d %7d\n", r.id.c_str(),
                r.kind.c_str(), r.route_status.c_str(), r.route_length, r.reached ? "yes" : "no",
                r.time_to_goal, clearance(r.min_clearance_robots).c_str(),
                clearance(r.min_clearance_people).c_str(), clearance(r.min_clearance_walls).c_str(),
                r.fallback_steps, r.replans);
  }
  std::printf(
      "%s: %d of %d goals reached in %.1f s, %d collisions; least clearance robots %s m, "
      "people %s m, walls %s m; cycle median %.1f ms, p99 %.1f ms\n",
      s.scenario.c_str(), s.goals_reached, s.goals_total, s.time, s.collisions,
      clearance(s.min_clearance_robots).c_str(), clearance(s.min_clearance_people).c_str(),
      clearance(s.min_clearance_walls).c_str(), s.cycle_time_us.median / 1000.0,
      s.cycle_time_us.p99 / 1000.0);
  for (const std::string& e : s.collision_events) std::printf("  collision: %s\n", e.c_str());
}

// A fleet scenario (docs/scenario-format.md, "Fleet scenarios"): the coordinator drives every
// robot; the summary goes to standard output and, with --out, to OUT/NAME_fleet_summary.json.
int FleetScenarioRun(const runs::Scenario& scenario, const std::string& out, bool json,
                     const std::string& dump_qp) {
  if (!dump_qp.empty()) {
    std::fprintf(stderr,
                 "wardfleet: error: --dump-qp is for single-robot scenarios; '%s' is a "
                 "fleet scenario\n",
                 scenario.name.c_str());
    return kExitBadInput;
  }
  planner::SeedOmpl(1);  // routes are repeatable run to run
  const runs::FleetRunResult run = runs::RunFleetScenario(scenario);
  const nlohmann::json summary = runs::FleetSummaryJson(run.summary);
  if (!out.empty()) {
    std::error_code ec;
    fs::create_directories(out, ec);
    const fs::path path = fs::path(out) / (scenario.name + "_fleet_summary.json");
    std::ofstream file(path);
    file << proto::DumpJson(summary, 2) << '\n';
    if (ec || !file) {
      std::fprintf(stderr, "wardfleet: error: cannot write %s\n", path.string().c_str());
      return kExitOutputFailed;
    }
    try {
      runs::WriteFleetCsv(run, (fs::path(out) / (scenario.name + "_fleet.csv")).string());
      figures::WriteFleetFigure(run, (fs::path(out) / (scenario.name + "_fleet.png")).string());
    } catch (const std::runtime_error& e) {
      std::fprintf(stderr, "wardfleet: error: %s\n", e.what());
      return kExitOutputFailed;
    }
  }
  if (json) {
    std::cout << proto::DumpJson(summary) << std::endl;
  } else {
    PrintFleetTable(run.summary);
  }
  return 0;
}

int ScenarioRun(const std::string& file, const std::string& out, bool json,
                const std::string& variant, const std::string& dump_qp) {
  runs::Scenario scenario;
  try {
    scenario = runs::LoadScenario(file);
    if (!variant.empty()) {
      scenario.controller.variant = controller::ParseVariant(variant);
      scenario.controller.Validate();
    }
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "wardfleet: error: %s\n", e.what());
    return kExitBadInput;
  }
  if (scenario.is_fleet()) return FleetScenarioRun(scenario, out, json, dump_qp);
  try {
    const runs::RunResult run = RunOne(scenario, out, dump_qp);
    if (json) {
      std::cout << proto::DumpJson(runs::SummaryJson(run.summary)) << std::endl;
    } else {
      PrintTableHeader();
      PrintTableRow(run.summary);
      if (!out.empty()) std::printf("wrote %s\n", out.c_str());
    }
  } catch (const OutputError& e) {
    std::fprintf(stderr, "wardfleet: error: %s\n", e.what());
    return kExitOutputFailed;
  }
  return 0;
}

// The main job until the fleet server exists: the paper's three scenarios with every variant.
int Paper(const std::string& scenarios_dir, const std::string& out) {
  const char* files[] = {"paper_a_straight_corridor.yaml", "paper_b_turning_corridor.yaml",
                         "paper_c_comparison.yaml"};
  const controller::Variant variants[] = {controller::Variant::kProposed,
                                          controller::Variant::kPlain, controller::Variant::kPaper};
  nlohmann::json all = nlohmann::json::array();
  std::printf("wardfleet: the seed paper's scenarios (paper-scenarios.md), every variant\n\n");
  PrintTableHeader();
  try {
    for (const char* f : files) {
      const fs::path path = fs::path(scenarios_dir) / f;
      runs::Scenario base;
      try {
        base = runs::LoadScenario(path.string());
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "wardfleet: error: %s\n", e.what());
        return kExitBadInput;
      }
      std::vector<runs::RunResult> runs;
      for (controller::Variant v : variants) {
        runs::Scenario sc = base;
        sc.controller.variant = v;
        runs.push_back(RunOne(sc, out, ""));
        PrintTableRow(runs.back().summary);
        all.push_back(runs::SummaryJson(runs.back().summary));
      }
      std::vector<const runs::RunResult*> ptrs;
      for (const auto& r : runs) ptrs.push_back(&r);
      figures::WriteComparisonFigure(ptrs, fs::path(out) / (base.name + "_comparison.png"));
    }
    std::ofstream(fs::path(out) / "summary.json") << proto::DumpJson(all, 2) << '\n';
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "wardfleet: error: %s\n", e.what());
    return kExitOutputFailed;
  }
  std::printf("\nfigures, per-step CSVs and summaries in %s/\n", out.c_str());
  return 0;
}

}  // namespace

// Where the scenario and facility files are: the source tree the binary was built from, else
// (an installed package) ../share/wardfleet next to the binary's folder.
std::string DataDir() {
  if (fs::is_directory(fs::path(WARDFLEET_SOURCE_DIR) / "scenarios")) return WARDFLEET_SOURCE_DIR;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const fs::path installed = exe.parent_path().parent_path() / "share" / "wardfleet";
  return !ec && fs::is_directory(installed) ? installed.string() : WARDFLEET_SOURCE_DIR;
}

// `wardfleet backup PATH`: fleet::BackupJobStore of the store (--store, or the one a serve
// configuration names).
int Backup(const std::string& to, std::string store, const std::string& config) {
  try {
    if (!config.empty()) store = LoadServeConfig(config).store;
    const std::int64_t jobs = fleet::BackupJobStore(store, to);
    std::printf("backed up %lld jobs from %s to %s\n", static_cast<long long>(jobs), store.c_str(),
                to.c_str());
    return kExitOk;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "wardfleet: error: %s\n", e.what());
    return kExitBadInput;
  } catch (const fleet::JobStoreError& e) {
    std::fprintf(stderr, "wardfleet: error: %s\n", e.what());
    return kExitOutputFailed;
  }
}

int RunCommandLine(int argc, char** argv) {
  CLI::App app{"wardfleet: fleet coordination for hospital beds and material carts"};
  app.set_version_flag("--version", std::string("wardfleet ") + WARDFLEET_VERSION);
  app.require_subcommand(1);

  auto* scenario = app.add_subcommand("scenario", "closed-loop scenarios of the controller");
  scenario->require_subcommand(1);
  auto* run = scenario->add_subcommand("run", "run one scenario file (docs/scenario-format.md)");
  std::string file, out = "results", variant, dump_qp;
  bool json = false;
  run->add_option("FILE", file, "scenario file")->required();
  run->add_option("--out", out, "directory for the CSV, figure and summary")->capture_default_str();
  run->add_flag("--json", json, "print the summary as one JSON object");
  run->add_option("--variant", variant, "controller variant: proposed, plain or paper");
  run->add_option("--dump-qp", dump_qp, "write every QP solved to this directory (JSON)");

  auto* paper = app.add_subcommand("paper", "run the paper's three scenarios with every variant");
  std::string scenarios_dir = DataDir() + "/scenarios";
  std::string paper_out = "results";
  paper->add_option("--scenarios", scenarios_dir, "directory of the scenario files")
      ->capture_default_str();
  paper->add_option("--out", paper_out, "directory for figures, CSVs and summaries")
      ->capture_default_str();

  // Looking at the facility, the map and routes (map_commands.cpp, docs/cli.md).
  const std::string facility_help =
      "facility file (docs/facility-format.md); default: the built-in ward";
  const auto robots = CLI::IsMember({"bed", "cart"});
  auto* map_cmd = app.add_subcommand("map", "look at the facility: its places, a picture of it");
  map_cmd->require_subcommand(1);
  auto* places = map_cmd->add_subcommand("places", "list the facility's named places");
  std::string places_facility;
  bool places_json = false;
  places->add_option("--facility", places_facility, facility_help);
  places->add_flag("--json", places_json, "print {\"places\": [...]} (headings in radians)");

  auto* generate = map_cmd->add_subcommand(
      "generate", "draw a hospital-like floor plan from a seed, as a facility file");
  GenerateOptions generate_options;
  generate->add_option("--seed", generate_options.seed, "the floor's random seed")
      ->capture_default_str();
  generate
      ->add_option("--layout", generate_options.layout,
                   "the corridor network; default: drawn from the seed")
      ->check(CLI::IsMember({"ring", "crossing", "spine", "grid"}));
  generate->add_option("--min-width", generate_options.min_width, "m, the narrowest corridor")
      ->capture_default_str();
  generate->add_option("--max-width", generate_options.max_width, "m, the widest corridor")
      ->capture_default_str();
  generate
      ->add_option("--homes", generate_options.homes,
                   "parking places and chargers, in alcoves off the corridors")
      ->capture_default_str();
  generate->add_option("--out", generate_options.out,
                       "the facility file to write; default: standard output");

  auto* render = map_cmd->add_subcommand(
      "render", "draw the floor (walls, rooms, zones, places, ISN coverage) as a PNG");
  RenderOptions render_options;
  render->add_option("--facility", render_options.facility_file, facility_help);
  render->add_option("--route", render_options.route, "also plan and draw the route FROM TO")
      ->expected(2)
      ->type_name("FROM TO");
  render->add_option("--robot", render_options.robot, "the footprint drawn and planned")
      ->check(robots)
      ->capture_default_str();
  render->add_option("--seed", render_options.seed, "the planner's random seed")
      ->capture_default_str();
  render->add_option("--out", render_options.out, "the PNG to write")->capture_default_str();

  auto* route = app.add_subcommand("route", "plan a route between two places or poses");
  RouteOptions route_options;
  route->add_option("FROM", route_options.from, "a place name or a pose X,Y,HEADING_DEG")
      ->required();
  route->add_option("TO", route_options.to, "a place name or a pose X,Y,HEADING_DEG")->required();
  route->add_option("--facility", route_options.facility_file, facility_help);
  route->add_option("--robot", route_options.robot, "bed or cart")
      ->check(robots)
      ->capture_default_str();
  route->add_option("--seed", route_options.seed, "the planner's random seed")
      ->capture_default_str();
  route->add_flag("--json", route_options.json, "print the route as one JSON object");

  auto* backup = app.add_subcommand(
      "backup", "copy the job store to a new file, safely while the server runs (docs/cli.md)");
  std::string backup_to, backup_store = ServeOptions{}.store, backup_config;
  backup->add_option("PATH", backup_to, "the copy to write (must not exist)")->required();
  backup->add_option("--store", backup_store, "the job store")->capture_default_str();
  backup->add_option("--config", backup_config, "take the store from this serve configuration")
      ->excludes("--store");

  AddSimCommand(app);             // sim_command.cpp
  AddSimulateCommand(app);        // simulate_command.cpp
  const FleetCli fleet_cli(app);  // serve, status, demo (fleet_cli.cpp)

  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    // A command that ran inside the parse (sim, simulate) and failed: its message is written.
    return e.get_exit_code();
  } catch (const CLI::ParseError& e) {
    // --help, --version, and a command that ran inside the parse (CLI::Success): not errors.
    if (e.get_exit_code() == 0) return app.exit(e);
    // CLI11's own message, in the one error format of every command (docs/cli.md).
    std::string command = "wardfleet";
    for (const CLI::App* sub = &app; sub != nullptr;) {
      const auto parsed = sub->get_subcommands();
      sub = parsed.empty() ? nullptr : parsed.front();
      if (sub != nullptr) command += " " + sub->get_name();
    }
    std::fprintf(stderr, "wardfleet: error: %s (`%s --help` lists the options)\n", e.what(),
                 command.c_str());
    return kExitBadInput;
  }
  if (auto status = fleet_cli.Run()) return *status;
  if (backup->parsed()) return Backup(backup_to, backup_store, backup_config);
  if (run->parsed()) return ScenarioRun(file, out, json, variant, dump_qp);
  if (paper->parsed()) return Paper(scenarios_dir, paper_out);
  if (places->parsed()) return MapPlaces(places_facility, places_json);
  if (render->parsed()) return MapRender(render_options);
  if (generate->parsed()) return MapGenerate(generate_options);
  if (route->parsed()) return Route(route_options);
  return kExitBadInput;
}

}  // namespace wardfleet::cli
