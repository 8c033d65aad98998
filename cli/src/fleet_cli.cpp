#include "fleet_cli.hpp"

#include <cstdio>
#include <stdexcept>

#include "serve_config.hpp"
#include "wardfleet/server/exit_status.hpp"

namespace wardfleet::cli {

FleetCli::FleetCli(CLI::App& app) : job_cli_(app) {
  const std::string facility_help =
      "facility file (docs/facility-format.md); default: the built-in ward";
  serve_ = app.add_subcommand("serve", "run the fleet server on a DDS domain (docs/server.md)");
  ServeOptions& s = serve_options_;
  serve_->add_option("--config", serve_config_,
                     "read the options from this YAML file (docs/cli.md); flags override it");
  serve_->add_flag("--check", s.check,
                   "check the options (and the configuration file and facility) and exit");
  serve_->add_option("--domain", s.domain, "DDS domain id")->capture_default_str();
  serve_->add_option("--facility", s.facility_file, facility_help);
  serve_->add_option("--goal", s.goals, "ROBOT=PLACE: send the robot there when it is discovered")
      ->type_name("ROBOT=PLACE");
  serve_->add_flag("--tour", s.tour, "send every robot to random places, one after another");
  serve_->add_flag("--either-end-leads", s.either_end_leads,
                   "beds and carts lead with their rear where that route is quicker (off: the "
                   "front always leads, the paper's robot)");
  serve_->add_option("--seed", s.seed, "the tour's and the planner's seed")->capture_default_str();
  serve_->add_option("--duration", s.duration, "seconds to run (0: until SIGINT/SIGTERM)")
      ->capture_default_str();
  serve_->add_option("--threads", s.threads, "solver threads (0: one per core)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  serve_->add_option("--log-level", s.log_level, "trace, debug, info, warn, error or off")
      ->capture_default_str();
  serve_->add_option("--stats", s.stats_file, "write the run's figures to this JSON file at exit");
  serve_
      ->add_option("--blind-speed", s.blind_speed,
                   "m/s: speed limit where a silent ISN leaves the floor unseen")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  serve_
      ->add_option("--cloud-budget-ms", s.cloud_budget_ms,
                   "ms of each period for integrating ISN clouds into the map")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  serve_->add_option("--store", s.store, "the job store (SQLite file; created when missing)")
      ->capture_default_str();
  serve_
      ->add_option("--auto-confirm", s.auto_confirm,
                   "simulation aid: confirm each waiting job step after SECONDS (0: off)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  serve_->add_option("--home", s.homes, "ROBOT=PLACE: where a job robot parks between jobs")
      ->type_name("ROBOT=PLACE");
  serve_
      ->add_option("--recover-wait", s.recover_wait,
                   "s to wait for the robots of unfinished jobs before resuming them")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();

  status_ = app.add_subcommand("status", "print the fleet as the server publishes it");
  StatusOptions& t = status_options_;
  status_->add_option("--domain", t.domain, "DDS domain id")->capture_default_str();
  status_->add_flag("--watch", t.watch, "keep printing as the fleet state changes (until Ctrl-C)");
  status_->add_option("--timeout", t.timeout, "seconds to wait for a fleet state")
      ->capture_default_str();
  status_->add_flag("--json", t.json, "print one JSON object instead of the table");

  demo_ = app.add_subcommand("demo", "run serve and sim as two processes and summarise the run");
  DemoOptions& d = demo_options_;
  demo_->add_option("--robots", d.robots, "robots (beds and carts, docs/server.md)")
      ->check(CLI::Range(1, 40))
      ->capture_default_str();
  demo_
      ->add_option("--duration", d.duration,
                   "seconds (default 60; with --jobs 1800, or until every job is done)")
      ->check(CLI::PositiveNumber);
  demo_
      ->add_option("--jobs", d.jobs,
                   "job requests sent to the server as a hospital system would, with staff "
                   "confirmations after --dwell (0: the robots tour the ward instead)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  demo_->add_option("--interarrival", d.interarrival, "with --jobs: mean seconds between requests")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  demo_
      ->add_option("--dwell", d.dwell,
                   "with --jobs: seconds before staff confirm a pickup or drop-off")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  demo_->add_option("--seed", d.seed, "seed of the simulation and the tour")->capture_default_str();
  demo_->add_option("--facility", d.facility_file, facility_help);
  demo_->add_option("--people", d.people, "people walking")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  demo_->add_option("--domain", d.domain, "DDS domain id (0: one of its own)");
  demo_->add_flag("--json", d.json, "print the summary as one JSON object");
  demo_->add_option("--out", d.out, "directory for the replay, logs and stats")
      ->capture_default_str();
}

std::optional<int> FleetCli::Run() const {
  if (serve_->parsed()) {
    if (serve_config_.empty()) return Serve(serve_options_);
    ServeOptions options;
    try {
      options = OverrideWithFlags(LoadServeConfig(serve_config_), serve_options_, *serve_);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "wardfleet: error: %s\n", e.what());
      return kExitBadInput;
    }
    options.check = serve_options_.check;
    return Serve(options);
  }
  if (status_->parsed()) return Status(status_options_);
  if (demo_->parsed()) return Demo(demo_options_);
  return job_cli_.Run();
}

}  // namespace wardfleet::cli
