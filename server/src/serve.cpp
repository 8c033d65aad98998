// `wardfleet serve`: the fleet server as a running process (docs/server.md). One DDS participant;
// a receiver thread driven by a WaitSet takes every sample, checks it (validation.hpp) and feeds
// discovery, localisation, the delay estimates, the tracker and the ISN health; a cycle thread
// runs the 10 Hz control cycle on a fixed-period schedule with the per-robot solves on a pool of
// std::jthread workers; SIGINT/SIGTERM (or --duration) brake every robot and end the process.

#include "wardfleet/server/serve.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "wardfleet/controller/model.hpp"
#include "wardfleet/controller/speed_limit.hpp"
#include "wardfleet/fleet/delay.hpp"
#include "wardfleet/fleet/fleet.hpp"
#include "wardfleet/fleet/heading_probe.hpp"
#include "wardfleet/fleet/job_store.hpp"
#include "wardfleet/fleet/robot.hpp"
#include "wardfleet/fleet/time.hpp"
#include "wardfleet/map/clearance.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/isn_health.hpp"
#include "wardfleet/map/localisation.hpp"
#include "wardfleet/map/tracker.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/planner/planner.hpp"
#include "wardfleet/proto/dds.hpp"
#include "wardfleet/proto/json_output.hpp"
#include "wardfleet/server/exit_status.hpp"
#include "wardfleet/server/job_desk.hpp"
#include "wardfleet/server/run_stats.hpp"
#include "wardfleet/server/validation.hpp"
#include "worker_pool.hpp"

namespace wardfleet::server {

// The deterministic parts of serving, in the core (docs/server.md).
using controller::LimitSpeed;
using fleet::DelayEstimator;
using fleet::HeadingProbe;
using fleet::HeadingProbeSettings;
using map::ClockOffset;
using map::IsnChange;
using map::IsnHealth;
using map::PoseEstimate;
using map::PredictForward;
using map::RobotLocaliser;
using map::WheelState;

namespace {

using Clock = std::chrono::steady_clock;
namespace fs = std::filesystem;
using controller::Pose2;
using controller::Vec2;

constexpr double kPeriod = 0.1;              // s, the control cycle (the MPC's T_s)
constexpr double kOdometryTimeout = 1.0;     // s without odometry: the robot is lost
constexpr double kUnlocalisedWarning = 5.0;  // s online and not localised: a warning in the log
constexpr std::uint32_t kValidForMs = 300;   // a command's validity
constexpr double kFleetStatePeriod = 1.0;    // s
constexpr double kWarnInterval = 1.0;        // s between repeats of one rate-limited warning
constexpr double kRouteWindow = 5.0;         // s of route checked against the blind area
constexpr int kStopCycles = 20;              // braking commands at shutdown, at most (2 s)
// m around a robot's (or a person's) box: its returns there are its own, never the map's.
constexpr double kKeepoutMargin = 0.25;

// The coordinator as the server runs it (docs/server.md, "Guard"): a command may be lost on its
// way, and the robot then applies its last one for that one's validity before its watchdog brakes;
// the poses are fused estimates (1 to 2 cm from the truth), not the truth.
fleet::CoordinatorSettings ServeCoordinatorSettings(const ServeOptions& options) {
  fleet::CoordinatorSettings s;
  s.either_end_leads = options.either_end_leads;
  s.guard_hold = kValidForMs * 1e-3;
  s.wall_guard_clearance = 0.05;
  // Two fused poses, each up to 2 cm off: the 0.2 m the fleet keeps between robots, in truth.
  s.robot_clearance = 0.24;
  s.robot_guard_clearance = 0.24;
  return s;
}

std::atomic<bool> g_stop{false};
extern "C" void OnSignal(int) { g_stop.store(true); }

// What one robot is, as the server knows it. The receiver thread writes the "shared" part under
// State::mu; the cycle thread owns the rest.
struct Robot {
  // --- shared (State::mu) ---
  std::string id;
  fleet::RobotModel model;
  wardfleet_msg_RobotKind kind = wardfleet_msg_ROBOT_BED;
  RobotLocaliser localiser;
  ClockOffset clock;
  DelayEstimator delay;
  std::optional<double> last_odometry;  // server s, arrival
  wardfleet_msg_RobotMode mode = wardfleet_msg_MODE_IDLE;
  double battery = 0.0;
  std::uint64_t max_echo = 0;  // highest last_command_seq echoed
  double echo_age = 0.0;       // s, of the latest echo (for the logs)
  // --- cycle thread ---
  // In the fleet's lifecycle (fleet::JobManager): added once it is first localised with its
  // heading known, and kept (the lifecycle takes it offline when its reports stop, and back).
  bool in_fleet = false;
  bool online = false;
  double online_since = 0.0;  // server s
  wardfleet_msg_Localisation localisation = wardfleet_msg_LOCALISATION_OFFLINE;
  bool unlocalised_warned = false;  // this time online
  std::uint64_t next_seq = 0;       // 0: not yet started (from the robot's echo)
  controller::Input last_input = controller::Input::Zero();
  CommandStream stream;
  std::optional<std::string> goal;  // place name of the latest --goal or tour place sent
  int goals_sent = 0;
  int goals_reached = 0;
  fleet::Activity activity = fleet::Activity::kIdle;
  double speed_limit = std::numeric_limits<double>::infinity();
  double fused_speed = 0.0;
  Pose2 fused_pose;
  bool has_pose = false;
  // The map under its keep-out cleared since it came online (WorldMap::ClearFootprint).
  bool ground_cleared = false;
  int fallbacks = 0;
  long slowed_cycles = 0;  // cycles under the blind-area speed limit
  // Heading probe (heading_probe.hpp): while the localiser cannot tell which way the robot faces,
  // it is not routed; it moves along its axis until the detections tell.
  std::optional<HeadingProbe> probe;
  bool probe_gave_up = false;  // routed with the likelier heading
  double probe_started = 0.0;  // server s
  int replans = 0;             // the coordinator's count, as last logged
  int heading_probes = 0;
  // It takes jobs: it has no --goal, there is no --tour, and the store opened. Else it goes only
  // where the server sends it (its --goal, the tour's places): a go-to robot of the lifecycle.
  bool takes_jobs = false;

  Robot(std::string id_, const fleet::RobotModel& m, wardfleet_msg_RobotKind k)
      : id(std::move(id_)), model(m), kind(k), localiser(m.geometry) {}
};

// Counters (atomic: the receiver and the cycle both count).
struct Counters {
  std::atomic<long> cycles{0};
  std::atomic<long> overruns{0};
  std::atomic<long> unknown_robot{0};
  std::atomic<long> unknown_isn{0};
  std::mutex mu;
  std::map<std::string, long> dropped;  // "<Type>.<field>" -> count
};

std::string Join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

double Seconds(Clock::time_point t, Clock::time_point start) {
  return std::chrono::duration<double>(t - start).count();
}

std::int64_t Nanoseconds(double seconds) {
  return static_cast<std::int64_t>(std::llround(seconds * 1e9));
}

wardfleet_msg_PlanPoint PlanPoint(double t, const controller::State& x) {
  wardfleet_msg_PlanPoint p{};
  p.t = t;
  p.x = x(controller::kX);
  p.y = x(controller::kY);
  p.heading = x(controller::kTheta);
  p.v_f = x(controller::kVf);
  p.v_r = x(controller::kVr);
  return p;
}

// Where the robot's heading is known without motion: the heading of the place it stands at.
std::optional<double> PlaceHeading(const map::Facility& facility, const Vec2& p) {
  const map::Place* best = nullptr;
  double best_d = 1.0;  // m
  for (const map::Place& place : facility.places) {
    const double d = std::hypot(place.pose.x - p.x(), place.pose.y - p.y());
    if (d < best_d) {
      best_d = d;
      best = &place;
    }
  }
  if (best == nullptr) return std::nullopt;
  return best->pose.heading;
}

// The tour's places (docs/server.md): places an ISN sees (the server localises robots only from
// what the ISNs see) outside the rooms, and the lift lobbies. Not yet the rooms' places (bed bays,
// pickups, drop-offs): a bed drives into a room but cannot yet turn in place to leave it, nor a
// cart reliably (docs/controller.md, change 8), and a robot stuck in a room ends a tour for good.
// Nor a place in a narrow section (`sections`, the lifecycle's reservations): a robot standing
// there holds it, and every robot whose way passes it waits (the demo's tour to the corridor
// places of the one-lane main corridor reached none of its goals in a minute in two runs of three).
bool TourPlace(const map::Facility& facility, const std::vector<fleet::NarrowSection>& sections,
               const map::Place& place) {
  if (!place.room.empty() && place.kind != map::PlaceKind::kElevatorLobby) return false;
  const Vec2 at(place.pose.x, place.pose.y);
  return !fleet::InAnySection(sections, at) && facility.SeenByIsn(at);
}

class Server {
 public:
  Server(const ServeOptions& options, map::Facility facility,
         std::map<std::string, std::string> goals, std::map<std::string, std::string> homes)
      : options_(options),
        facility_(std::move(facility)),
        goals_(std::move(goals)),
        homes_(std::move(homes)),
        world_(facility_),
        solid_(facility_),
        health_(facility_, 0.0),
        rng_(options.seed),
        start_(Clock::now()) {
    for (std::size_t i = 0; i < facility_.isns.size(); ++i) {
      isn_index_[facility_.isns[i].id] = static_cast<int>(i);
    }
    char host[64] = {};
    gethostname(host, sizeof host - 1);
    server_id_ = "serve-" + std::string(host) + "-" + std::to_string(getpid());
  }

  int Run();

 private:
  double Now() const { return Seconds(Clock::now(), start_); }
  void Warm();
  void Receive(std::stop_token stop);
  void TakeAll();
  void OnInfo(const wardfleet_msg_RobotInfo& m, double t);
  void OnOdometry(const wardfleet_msg_RobotOdometry& m, double t);
  void OnDetections(const wardfleet_msg_IsnDetections& m, double t);
  void OnCloud(const wardfleet_msg_IsnCloud& m, double t);
  template <class Msg>
  bool Valid(const Msg& m, const char* type, const char* id);
  void WarnLimited(const std::string& key, const std::string& message);
  // The robot of that id (mu_ held), or nullptr: counted and warned about (rate-limited).
  Robot* KnownRobot(const std::string& id, const std::string& what);
  // The ISN's index in the facility, or nullopt: counted and warned about (rate-limited).
  std::optional<int> KnownIsn(const std::string& isn, const char* type);

  void CycleLoop();
  void Cycle(double t0);
  // Sets r.localisation and logs a robot online for kUnlocalisedWarning without being localised
  // (once each time it comes online), and its localisation after such a warning.
  void NoteLocalisation(Robot& r, double t);
  // Whether `r`, localised with `estimate`, may be routed: its heading is known (or the probe gave
  // up). Logs the end of its probe.
  bool HeadingKnown(Robot& r, const PoseEstimate& estimate, double t);
  // The probe's command for a robot not yet routed; `others`: the other robots' footprints and the
  // people, which its sweep keeps clear of.
  void Probe(Robot& r, const PoseEstimate& estimate, std::span<const controller::Obstacle> others,
             double t);
  void Between(double deadline);
  // The go-to robots: counts their arrivals (the lifecycle's go_to done) and sends each its
  // --goal once, or on the tour its next place once it has arrived.
  void SendGoals(double t);
  // A random tour place that no robot (this one included) stands at and no other goes to.
  std::optional<std::string> NextTourPlace(const Robot& r);
  // Whether the rectangle (length x width on `centre`) keeps wall_clearance from the walls and
  // fixtures (exact), touches nothing observed, and keeps others_clearance from `others`.
  bool AreaClear(const Pose2& centre, double length, double width, double wall_clearance,
                 std::span<const controller::Obstacle> others, double others_clearance) const;
  void PublishFleetState(double t);
  void PublishCommand(Robot& r, const controller::Input& u,
                      std::span<const controller::State> horizon, double t);
  void BrakeAll();
  void WriteStats();
  // Jobs (cycle thread): open the store, recover, serve requests and commands, publish status.
  void OpenStore();
  void PublishStored();
  // Whether the store's unfinished jobs may be resumed now: their robots are back, or
  // recover_wait has passed.
  bool RecoveryDue();
  void ServeJobs();
  // --auto-confirm: the confirmations due now.
  std::vector<fleet::FleetAction> AutoConfirm(double t);
  // The fleet's clock (fleet/time.hpp): Unix time at the start plus the steady time since.
  fleet::Time FleetTime(double server_s) const { return fleet::TimeAt(epoch_unix_ + server_s); }
  fleet::Time FleetNow() const { return FleetTime(Now()); }
  std::string HomeFor(const std::string& robot, const Pose2& pose) const;

  ServeOptions options_;
  map::Facility facility_;
  std::map<std::string, std::string> goals_;  // robot -> place
  std::map<std::string, std::string> homes_;  // --home: job robot -> place
  map::WorldMap world_;
  map::ExactClearance solid_;  // the facility's walls and fixtures, exact (the heading probe's)
  // The fleet step (fleet/fleet.hpp): made once the store is open (or could not be).
  std::optional<fleet::Fleet> fleet_;
  double epoch_unix_ = 0.0;  // Unix s at start_

  // Shared between the receiver and the cycle.
  std::mutex mu_;
  std::map<std::string, Robot> robots_;
  map::Tracker tracker_;
  IsnHealth health_;
  std::map<std::string, ClockOffset> isn_clocks_;
  std::map<std::string, map::PointCloud> clouds_in_;  // newest per ISN, not yet taken
  std::vector<double> isn_ages_;                      // s, age of the newest detections per cycle
  double newest_detection_ = -1.0;                    // server s
  std::map<std::string, double> warned_;
  std::map<std::string, long> suppressed_;
  /// Robots the ISNs see that have not announced themselves (no RobotInfo yet: lost to packet
  /// loss, or not sent): the last detected box and when (server time). Their points are kept out
  /// of the map like a known robot's. Guarded by mu_.
  struct SeenBox {
    Pose2 pose;
    double length = 0.0, width = 0.0, t = 0.0;
  };
  std::map<std::string, SeenBox> unannounced_;

  // Cycle thread only.
  std::map<std::string, int> isn_index_;
  std::vector<Robot*> view_;  // every robot, as of the cycle's start (nodes of robots_ are stable)
  std::map<std::string, map::PointCloud> clouds_;  // waiting for integration
  std::map<std::string, double> integrated_at_;    // isn -> when its last cloud was integrated
  std::mt19937 rng_;
  std::vector<double> work_ms_;
  double work_estimate_ = 0.005;  // s
  double last_fleet_state_ = -1e9;
  bool fleet_changed_ = true;
  std::uint64_t cycle_ = 0;
  nlohmann::json silences_ = nlohmann::json::array();
  long clouds_integrated_ = 0;
  long cloud_points_dropped_ = 0;

  Counters counters_;
  std::string server_id_;
  Clock::time_point start_;

  std::optional<proto::Participant> participant_;
  std::optional<proto::Writer<wardfleet_msg_ControlCommand>> command_writer_;
  std::optional<proto::Writer<wardfleet_msg_RobotPlan>> plan_writer_;
  std::optional<proto::Writer<wardfleet_msg_FleetState>> state_writer_;
  std::optional<proto::WaitSet> waitset_;
  std::optional<proto::Reader<wardfleet_msg_RobotInfo>> info_reader_;
  std::optional<proto::Reader<wardfleet_msg_RobotOdometry>> odometry_reader_;
  std::optional<proto::Reader<wardfleet_msg_IsnDetections>> detections_reader_;
  std::optional<proto::Reader<wardfleet_msg_IsnCloud>> cloud_reader_;
  std::unique_ptr<WorkerPool> pool_;

  // Jobs. The receiver queues requests and commands (job_mu_) and wakes the cycle thread, which
  // answers them between cycles: the job manager is the cycle thread's, like the coordinator.
  using JobMessage = std::variant<wardfleet_msg_JobRequest, wardfleet_msg_JobCommand>;
  std::mutex job_mu_;
  std::condition_variable job_cv_;
  std::vector<JobMessage> job_inbox_;
  std::vector<std::pair<std::string, std::string>> job_invalid_;  // (request id, why)
  std::optional<proto::Reader<wardfleet_msg_JobRequest>> job_request_reader_;
  std::optional<proto::Reader<wardfleet_msg_JobCommand>> job_command_reader_;
  std::optional<JobDesk> desk_;
  std::optional<fleet::JobStore> store_;
  std::string store_error_;
  // Robots take jobs (the store opened): set before the receiver starts, read by it.
  bool jobs_enabled_ = false;
  bool recovered_ = false;
  std::set<std::string> recover_robots_;         // robots of the store's unfinished jobs, at start
  std::map<std::string, double> waiting_since_;  // job -> job time it began to wait (auto-confirm)
  double last_step_s_ = 0.0;                     // server s of the latest step
  double first_jobs_s_ = -1.0;                   // server s of the lifecycle's first cycle
  double last_store_warning_ = -1e9;
};

// --- Start-up ------------------------------------------------------------------------------------

// The coordinator builds each kind's route planner (its roadmap: seconds) on first use. Doing that
// before the cycle starts keeps the first goal from stalling every robot's command stream.
void Server::Warm() {
  const auto t0 = Clock::now();
  fleet_->Warm();
  spdlog::info("event=ready planners_ms={:.0f} places={} isns={}", 1e3 * Seconds(Clock::now(), t0),
               facility_.places.size(), facility_.isns.size());
}

int Server::Run() {
  OpenStore();
  fleet::FleetSettings fs;
  fs.coordinator = ServeCoordinatorSettings(options_);
  fs.recover_first = true;
  fleet_.emplace(facility_, world_, store_ ? &*store_ : nullptr, fs);
  jobs_enabled_ = store_.has_value();
  Warm();
  start_ = Clock::now();
  epoch_unix_ = UnixNow();
  health_ = IsnHealth(facility_, 0.0);
  participant_.emplace(options_.domain);
  command_writer_.emplace(*participant_, proto::Topic::kControlCommand);
  plan_writer_.emplace(*participant_, proto::Topic::kRobotPlan);
  state_writer_.emplace(*participant_, proto::Topic::kFleetState);
  info_reader_.emplace(*participant_, proto::Topic::kRobotInfo);
  odometry_reader_.emplace(*participant_, proto::Topic::kRobotOdometry);
  detections_reader_.emplace(*participant_, proto::Topic::kIsnDetections);
  cloud_reader_.emplace(*participant_, proto::Topic::kIsnCloud);
  job_request_reader_.emplace(*participant_, proto::Topic::kJobRequest);
  job_command_reader_.emplace(*participant_, proto::Topic::kJobCommand);
  desk_.emplace(*participant_, server_id_);
  PublishStored();
  waitset_.emplace(*participant_);
  waitset_->Attach(info_reader_->ReadCondition(), 1);
  waitset_->Attach(odometry_reader_->ReadCondition(), 2);
  waitset_->Attach(detections_reader_->ReadCondition(), 3);
  waitset_->Attach(cloud_reader_->ReadCondition(), 4);
  waitset_->Attach(job_request_reader_->ReadCondition(), 5);
  waitset_->Attach(job_command_reader_->ReadCondition(), 6);
  const int threads = options_.threads > 0
                          ? options_.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  pool_ = std::make_unique<WorkerPool>(threads);
  spdlog::info("event=serving domain={} server_id={} threads={} facility={}", options_.domain,
               server_id_, threads, facility_.name);

  std::jthread receiver([this](std::stop_token st) { Receive(st); });
  CycleLoop();
  BrakeAll();
  receiver.request_stop();
  waitset_->Wake();
  receiver.join();
  WriteStats();
  spdlog::info("event=stopped cycles={} overruns={}", counters_.cycles.load(),
               counters_.overruns.load());
  return 0;
}

// --- Receiving -----------------------------------------------------------------------------------

void Server::Receive(std::stop_token stop) {
  while (!stop.stop_requested()) {
    waitset_->Wait(std::chrono::milliseconds(500));
    if (stop.stop_requested()) break;
    try {
      TakeAll();
    } catch (const std::exception& e) {
      spdlog::error("event=receive_failed what=\"{}\"", e.what());
    }
  }
}

void Server::TakeAll() {
  info_reader_->Take(
      [&](const wardfleet_msg_RobotInfo& m, const dds_sample_info_t&) { OnInfo(m, Now()); });
  odometry_reader_->Take([&](const wardfleet_msg_RobotOdometry& m, const dds_sample_info_t&) {
    OnOdometry(m, Now());
  });
  detections_reader_->Take([&](const wardfleet_msg_IsnDetections& m, const dds_sample_info_t&) {
    OnDetections(m, Now());
  });
  cloud_reader_->Take(
      [&](const wardfleet_msg_IsnCloud& m, const dds_sample_info_t&) { OnCloud(m, Now()); });
  // Job requests and commands: checked here, answered by the cycle thread.
  std::vector<JobMessage> in;
  std::vector<std::pair<std::string, std::string>> invalid;
  auto take = [&](const auto& m, const char* type, const char(&id)[proto::kMaxIdLength + 1]) {
    if (const std::optional<Invalid> bad = Check(m)) {
      Valid(m, type, id);  // counted and logged
      bool terminated = false;
      for (char c : id) terminated = terminated || c == '\0';
      if (terminated && id[0] != '\0') {
        invalid.emplace_back(TextOf(id), std::string("invalid ") + type + ": " + bad->ToString());
      }
      return;
    }
    in.emplace_back(m);
  };
  job_request_reader_->Take([&](const wardfleet_msg_JobRequest& m, const dds_sample_info_t&) {
    take(m, "JobRequest", m.request_id);
  });
  job_command_reader_->Take([&](const wardfleet_msg_JobCommand& m, const dds_sample_info_t&) {
    take(m, "JobCommand", m.command_id);
  });
  if (!in.empty() || !invalid.empty()) {
    {
      std::lock_guard lk(job_mu_);
      job_inbox_.insert(job_inbox_.end(), in.begin(), in.end());
      job_invalid_.insert(job_invalid_.end(), invalid.begin(), invalid.end());
    }
    job_cv_.notify_one();
  }
}

void Server::WarnLimited(const std::string& key, const std::string& message) {
  const double t = Now();
  auto it = warned_.find(key);
  if (it != warned_.end() && t - it->second < kWarnInterval) {
    ++suppressed_[key];
    return;
  }
  const long more = std::exchange(suppressed_[key], 0);
  warned_[key] = t;
  if (more > 0) {
    spdlog::warn("{} (and {} more like it since the last warning)", message, more);
  } else {
    spdlog::warn("{}", message);
  }
}

template <class Msg>
bool Server::Valid(const Msg& m, const char* type, const char* id) {
  const std::optional<Invalid> invalid = Check(m);
  if (!invalid) return true;
  const std::string reason = std::string(type) + "." + invalid->field;
  {
    std::lock_guard lk(counters_.mu);
    ++counters_.dropped[reason];
  }
  // The id may itself be the broken field: print it escaped and bounded.
  std::string sender;
  for (int i = 0; i < static_cast<int>(proto::kMaxIdLength) && id[i] != '\0'; ++i) {
    sender += std::isprint(static_cast<unsigned char>(id[i])) ? id[i] : '?';
  }
  WarnLimited("invalid:" + reason + ":" + sender,
              fmt::format("event=dropped type={} sender={} field={} reason=\"{}\"", type, sender,
                          invalid->field, invalid->reason));
  return false;
}

void Server::OnInfo(const wardfleet_msg_RobotInfo& m, double /*t*/) {
  if (!Valid(m, "RobotInfo", m.robot_id)) return;
  const std::string id(proto::IdView(m.robot_id));
  fleet::RobotModel model;
  model.kind = m.kind == wardfleet_msg_ROBOT_BED ? fleet::RobotKind::kBed : fleet::RobotKind::kCart;
  model.geometry.length = m.length;
  model.geometry.width = m.width;
  model.geometry.l_f = m.l_f;
  model.geometry.l_r = m.l_r;
  model.emergency_deceleration = m.emergency_deceleration;
  model.either_end_leads = m.either_end_leads && controller::EitherEndMayLead(model.geometry);
  if (m.either_end_leads && !model.either_end_leads) {
    WarnLimited("info_lead:" + id,
                fmt::format("event=ignored type=RobotInfo robot={} field=either_end_leads "
                            "reason=\"l_f {} differs from l_r {}: its front leads\"",
                            id, m.l_f, m.l_r));
  }
  try {
    model.geometry.Validate();
  } catch (const std::invalid_argument& e) {
    {
      std::lock_guard lk(counters_.mu);
      ++counters_.dropped["RobotInfo.geometry"];
    }
    WarnLimited("info_geometry:" + id,
                fmt::format("event=dropped type=RobotInfo robot={} reason=\"{}\"", id, e.what()));
    return;
  }
  std::lock_guard lk(mu_);
  if (robots_.count(id)) return;  // already known (a repeat after a reconnect)
  const auto it = robots_
                      .emplace(std::piecewise_construct, std::forward_as_tuple(id),
                               std::forward_as_tuple(id, model, m.kind))
                      .first;
  it->second.takes_jobs = jobs_enabled_ && !options_.tour && goals_.count(id) == 0;
  spdlog::info("event=discovered robot={} kind={} length={} width={} l_f={} l_r={}", id,
               fleet::ToString(model.kind), m.length, m.width, m.l_f, m.l_r);
}

Robot* Server::KnownRobot(const std::string& id, const std::string& what) {
  auto it = robots_.find(id);
  if (it != robots_.end()) return &it->second;
  ++counters_.unknown_robot;
  WarnLimited(
      "unknown:" + what + ":" + id,
      fmt::format("event=ignored {} robot={} reason=\"unknown robot: no RobotInfo from it\"", what,
                  id));
  return nullptr;
}

std::optional<int> Server::KnownIsn(const std::string& isn, const char* type) {
  const auto it = isn_index_.find(isn);
  if (it != isn_index_.end()) return it->second;
  ++counters_.unknown_isn;
  WarnLimited(std::string("unknown_isn:") + type + ":" + isn,
              fmt::format("event=ignored type={} isn={} reason=\"not an ISN of facility '{}'\"",
                          type, isn, facility_.name));
  return std::nullopt;
}

void Server::OnOdometry(const wardfleet_msg_RobotOdometry& m, double t) {
  if (!Valid(m, "RobotOdometry", m.robot_id)) return;
  const std::string id(proto::IdView(m.robot_id));
  std::lock_guard lk(mu_);
  Robot* known = KnownRobot(id, "type=RobotOdometry");
  if (known == nullptr) return;
  Robot& r = *known;
  r.clock.Observe(m.stamp_ns, t);
  r.localiser.AddOdometry(r.clock.ToServer(m.stamp_ns),
                          WheelState{m.v_f, m.v_r, m.delta_f, m.delta_r});
  r.last_odometry = t;
  r.mode = m.mode;
  r.battery = m.battery;
  r.max_echo = std::max<std::uint64_t>(r.max_echo, m.last_command_seq);
  if (m.last_command_seq > 0) {
    const double age = static_cast<double>(m.stamp_ns - m.last_command_applied_ns) * 1e-9;
    r.echo_age = age;
    r.delay.OnEcho(m.last_command_seq, age, t);
  }
}

void Server::OnDetections(const wardfleet_msg_IsnDetections& m, double t) {
  if (!Valid(m, "IsnDetections", m.isn_id)) return;
  const std::string isn(proto::IdView(m.isn_id));
  const std::optional<int> idx = KnownIsn(isn, "IsnDetections");
  if (!idx) return;
  std::lock_guard lk(mu_);
  health_.Heard(isn, t);
  ClockOffset& clock = isn_clocks_[isn];
  clock.Observe(m.stamp_ns, t);
  const double stamp = clock.ToServer(m.stamp_ns);
  newest_detection_ = std::max(newest_detection_, stamp);
  std::vector<map::Detection> others;
  for (uint32_t i = 0; i < m.detections._length; ++i) {
    const wardfleet_msg_Detection& d = m.detections._buffer[i];
    Eigen::Matrix2d cov;
    cov << d.cov_xx, d.cov_xy, d.cov_xy, d.cov_yy;
    if (d.robot_id[0] != '\0') {
      const std::string rid(proto::IdView(d.robot_id));
      Robot* known = KnownRobot(rid, "type=Detection isn=" + isn);
      if (known == nullptr) {
        // Not a robot of the fleet yet, but solid: its returns must not become a static obstacle
        // that it then stands in (its start overlapped one, and it never moved: 20 % loss had
        // dropped its RobotInfo at first).
        unannounced_[rid] = {Pose2{d.x, d.y, d.heading}, d.length, d.width, t};
        continue;
      }
      const Vec2 p(d.x, d.y);
      spdlog::trace("event=detection isn={} robot={} x={:.2f} y={:.2f} stamp={:.3f} t={:.3f}", isn,
                    rid, d.x, d.y, stamp, t);
      known->localiser.AddDetection(stamp, p, cov, d.heading, PlaceHeading(facility_, p));
      continue;
    }
    map::Detection det;
    det.object_class = static_cast<map::ObjectClass>(static_cast<int>(d.object_class));
    det.position = Vec2(d.x, d.y);
    det.heading = d.heading;
    det.length = d.length;
    det.width = d.width;
    det.position_covariance = cov;
    others.push_back(det);
  }
  try {
    if (tracker_.ProcessFrame(*idx, stamp, others) == map::FrameStatus::kDroppedLate) {
      std::lock_guard lc(counters_.mu);
      ++counters_.dropped["IsnDetections.late"];
    }
  } catch (const std::invalid_argument& e) {
    std::lock_guard lc(counters_.mu);
    ++counters_.dropped["IsnDetections.tracker"];
    WarnLimited(
        "tracker:" + isn,
        fmt::format("event=dropped type=IsnDetections isn={} reason=\"{}\"", isn, e.what()));
  }
}

void Server::OnCloud(const wardfleet_msg_IsnCloud& m, double t) {
  if (!Valid(m, "IsnCloud", m.isn_id)) return;
  const std::string isn(proto::IdView(m.isn_id));
  if (!KnownIsn(isn, "IsnCloud")) return;
  map::PointCloud cloud;
  cloud.isn_id = isn;
  cloud.stamp = t;
  cloud.origin = Eigen::Vector3d(m.origin_x, m.origin_y, m.origin_z);
  cloud.points.reserve(m.points._length);
  for (uint32_t i = 0; i < m.points._length; ++i) {
    const auto& p = m.points._buffer[i];
    cloud.points.emplace_back(p.x, p.y, p.z);
  }
  std::lock_guard lk(mu_);
  clouds_in_[isn] = std::move(cloud);
}

// --- The cycle -----------------------------------------------------------------------------------

void Server::CycleLoop() {
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(kPeriod));
  auto next = Clock::now();
  while (!g_stop.load()) {
    const double t0 = Now();
    if (options_.duration > 0 && t0 >= options_.duration) break;
    Cycle(t0);
    next += period;
    // Between cycles (the world map may change only now): route goals, then ISN clouds, in what
    // is left of the period.
    Between(Seconds(next, start_) - 0.01);
    const auto now = Clock::now();
    if (now > next) {
      // Missed the slot: counted with the overruns, and the schedule moves on to the next one.
      ++counters_.overruns;
      const auto behind = now - next;
      spdlog::warn("event=overrun cycle={} behind_ms={:.1f}", cycle_,
                   std::chrono::duration<double, std::milli>(behind).count());
      next += period * (1 + behind / period);
    }
    // Until the next period: answer job requests and commands as they come (the job manager is
    // this thread's), else sleep.
    for (;;) {
      {
        std::unique_lock lk(job_mu_);
        job_cv_.wait_until(lk, next, [&] { return !job_inbox_.empty() || !job_invalid_.empty(); });
        if (job_inbox_.empty() && job_invalid_.empty()) break;
      }
      ServeJobs();
      if (Clock::now() >= next || g_stop.load()) break;
    }
  }
}

void Server::Cycle(double t0) {
  ++cycle_;
  ++counters_.cycles;
  struct Snapshot {
    Robot* robot;
    PoseEstimate estimate;
    double delay;
  };
  std::vector<Snapshot> live;
  std::vector<controller::Obstacle> people;
  std::vector<IsnChange> changes;
  {
    std::lock_guard lk(mu_);
    tracker_.AdvanceTo(t0);
    changes = health_.Update(t0);
    view_.clear();
    for (auto& [id, r] : robots_) {
      view_.push_back(&r);
      r.localiser.AdvanceTo(t0);
      const bool online = r.last_odometry && t0 - *r.last_odometry <= kOdometryTimeout;
      if (online != r.online) {
        r.online = online;
        fleet_changed_ = true;
        if (online) {
          spdlog::info("event=online robot={}", id);
          r.online_since = t0;
          r.unlocalised_warned = false;
        } else {
          spdlog::warn("event=lost robot={} reason=\"no odometry for {:.1f} s\"", id,
                       kOdometryTimeout);
          r.probe.reset();
          r.ground_cleared = false;
        }
      }
      if (online && r.localiser.initialised()) {
        live.push_back({&r, r.localiser.EstimateAt(t0), r.delay.delay().value_or(0.0)});
      }
      NoteLocalisation(r, t0);
    }
    if (newest_detection_ >= 0) isn_ages_.push_back(t0 - newest_detection_);
    for (auto& [isn, cloud] : clouds_in_) clouds_[isn] = std::move(cloud);
    clouds_in_.clear();
  }
  for (const IsnChange& c : changes) {
    fleet_changed_ = true;
    if (c.silent) {
      nlohmann::json area = nlohmann::json::array();
      for (const Vec2& p : health_.Coverage(c.isn_id)) area.push_back({p.x(), p.y()});
      spdlog::warn("event=isn_silent isn={} last_heard_s={:.2f} blind_area={}", c.isn_id,
                   c.last_heard, area.dump());
      silences_.push_back(
          {{"isn", c.isn_id}, {"at", t0}, {"last_heard", c.last_heard}, {"blind_area", area}});
    } else {
      spdlog::info("event=isn_heard isn={}", c.isn_id);
    }
  }

  // Robots found or lost since the last cycle.
  std::map<Robot*, PoseEstimate> first_pose;
  for (const Snapshot& s : live) first_pose[s.robot] = s.estimate;
  // Every robot joins the lifecycle once localised with its heading known, and stays: the
  // lifecycle takes it offline when its reports stop, back when they come again, and sends a
  // go-to robot on to its place then.
  for (Robot* rp : view_) {
    Robot& r = *rp;
    const auto it = first_pose.find(rp);
    if (r.in_fleet || it == first_pose.end() || !HeadingKnown(r, it->second, t0)) continue;
    try {
      if (r.takes_jobs) {
        const std::string home = HomeFor(r.id, it->second.pose);
        fleet_->AddJobRobot(r.id, r.model, home);
        spdlog::info("event=job_robot robot={} home={}", r.id, home);
      } else {
        fleet_->AddGoToRobot(r.id, r.model);
        spdlog::info("event=go_to_robot robot={}", r.id);
      }
      r.in_fleet = true;
      r.replans = 0;
    } catch (const std::invalid_argument& e) {
      WarnLimited("job_robot:" + r.id,
                  fmt::format("event=robot_refused robot={} reason=\"{}\"", r.id, e.what()));
    }
  }

  // Each robot's report: where it is now for the lifecycle; for its MPC, the fused state predicted
  // to when its command takes effect.
  fleet::StepInput in;
  in.now = FleetTime(t0);
  std::vector<fleet::RobotInput>& observations = in.robots;
  double fleet_delay = 0.0;
  for (const Snapshot& s : live) fleet_delay = std::max(fleet_delay, s.delay);
  const auto& mpc = fleet_->coordinator().settings().mpc;
  for (const Snapshot& s : live) {
    Robot& r = *s.robot;
    if (!r.in_fleet) continue;
    controller::State x;
    x << s.estimate.pose.x, s.estimate.pose.y, s.estimate.pose.heading, s.estimate.wheels.v_f,
        s.estimate.wheels.v_r;
    controller::Input in_force = r.last_input;
    const double ahead = work_estimate_ + s.delay;
    fleet::RobotInput o;
    o.id = r.id;
    o.pose = s.estimate.pose;
    o.speed = std::max(std::abs(s.estimate.wheels.v_f), std::abs(s.estimate.wheels.v_r));
    {
      std::lock_guard lk(mu_);
      o.state_of_charge = r.battery;
      o.fault = r.mode == wardfleet_msg_MODE_ERROR;
    }
    // Its own wheel speeds: a robot whose rear may lead rolls backwards as fast as forwards.
    o.state = PredictForward(r.model.geometry, x, in_force, ahead,
                             r.model.either_end_leads ? -mpc.wheel_speed_max : mpc.wheel_speed_min,
                             mpc.wheel_speed_max);
    o.previous_input = in_force;
    observations.push_back(o);
    if (cycle_ % 10 == 0) {
      spdlog::debug(
          "event=state robot={} x={:.3f} y={:.3f} heading={:.3f} v_f={:.2f} v_r={:.2f} "
          "delay_ms={:.1f} resolved={} predicted_x={:.3f} predicted_y={:.3f}",
          r.id, x(0), x(1), x(2), x(3), x(4), 1e3 * s.delay, s.estimate.heading_resolved,
          o.state(0), o.state(1));
    }
    r.fused_pose = s.estimate.pose;
    r.fused_speed = 0.5 * (s.estimate.wheels.v_f + s.estimate.wheels.v_r);
    r.has_pose = true;
  }
  {
    std::lock_guard lk(mu_);
    people = tracker_.ToObstacles(t0 + work_estimate_ + fleet_delay, map::RobotTracks::kExclude);
  }
  // Robots not yet routed because their heading is ambiguous probe it; the routed robots avoid
  // them as standing boxes (they move a few centimetres at walking pace).
  const bool any_unrouted =
      std::any_of(live.begin(), live.end(), [](const Snapshot& s) { return !s.robot->in_fleet; });
  if (any_unrouted) {                         // (rare: not every cycle's work)
    std::vector<controller::Obstacle> boxes;  // every localised robot
    for (const Snapshot& s : live) {
      const auto& g = s.robot->model.geometry;
      boxes.push_back(controller::Obstacle::Box(-1 - static_cast<int>(boxes.size()),
                                                s.estimate.pose, g.length, g.width));
    }
    std::vector<controller::Obstacle> probing;
    for (std::size_t k = 0; k < live.size(); ++k) {
      Robot& r = *live[k].robot;
      if (r.in_fleet) continue;
      std::vector<controller::Obstacle> others = people;
      for (std::size_t j = 0; j < boxes.size(); ++j) {
        if (j != k) others.push_back(boxes[j]);
      }
      Probe(r, live[k].estimate, others, t0);
      if (r.probe) probing.push_back(boxes[k]);
    }
    people.insert(people.end(), probing.begin(), probing.end());
  }

  // The fleet step: staff confirmations due (--auto-confirm), the stored jobs resumed once their
  // robots are back, the lifecycle's cycle, then every robot's MPC on the worker pool.
  in.seen = std::move(people);
  in.actions = AutoConfirm(t0);
  in.recover = jobs_enabled_ && !fleet_->jobs_running() && RecoveryDue();
  const double t_begin = Now();
  fleet_->Begin(in);
  const double t_solve = Now();
  pool_->Run(fleet_->num_solves(), [this](std::size_t k) { fleet_->SolveOne(k); });
  const double t_end = Now();
  const fleet::StepOutput& step = fleet_->End();
  const std::span<const fleet::RobotCommand> commands = step.commands;
  const double t_publish = Now();
  last_step_s_ = t0;

  if (step.jobs_error && t0 - last_store_warning_ > kWarnInterval) {
    // The store could not be written (or a job could not move on): nothing unstored was acted
    // on; the robots keep their commands and the cycle goes on.
    last_store_warning_ = t0;
    spdlog::error("event=jobs_failed what=\"{}\"", *step.jobs_error);
  }
  for (std::size_t a = 0; a < step.results.size(); ++a) {
    const auto& confirm = std::get<fleet::ConfirmJob>(in.actions[a]);
    const fleet::ActionResult& r = step.results[a];
    if (r.ok()) {
      spdlog::info("event=auto_confirmed job={} state={}", confirm.job_id,
                   fleet::ToString(r.job->state));
    } else {
      spdlog::warn("event=auto_confirm_failed job={} what=\"{}\"", confirm.job_id, r.error);
    }
  }
  if (step.recovered) {
    recovered_ = true;
    desk_->SetFleet(&*fleet_);
    spdlog::info("event=jobs_recovered resumed={} robots={} waited_s={:.1f}", *step.recovered,
                 fleet_->jobs()->robots().size(), t0);
  }
  if (fleet_->jobs_running() && first_jobs_s_ < 0.0) first_jobs_s_ = t0;
  for (const fleet::FleetEvent& e : step.events) {
    if (e.alarm) {
      spdlog::warn("event=alarm robot={} job={} what=\"{}\"", e.robot_id, e.job_id,
                   fleet::Describe(e));
    } else {
      spdlog::info("event=job robot={} job={} what=\"{}\"", e.robot_id, e.job_id,
                   fleet::Describe(e));
    }
  }
  desk_->PublishChanged();
  desk_->PublishAlarms(step.events, in.now);
  for (const fleet::Standstill& st : step.standstills) {
    spdlog::warn("event=standstill robot={} job={} what=\"{}\"", st.robot_id, st.job_id,
                 fleet::Describe(fleet::AsEvent(st)));
  }

  std::map<std::string, std::pair<Robot*, const fleet::RobotInput*>> observed;
  for (const fleet::RobotInput& o : observations) observed[o.id].second = &o;
  for (Robot* r : view_) {
    if (auto it = observed.find(r->id); it != observed.end()) it->second.first = r;
  }
  for (const fleet::RobotCommand& c : commands) {
    const auto it = observed.find(c.id);
    if (it == observed.end() || it->second.first == nullptr) continue;
    Robot& r = *it->second.first;
    const auto view = fleet_->coordinator().Robot(c.id);
    if (view && view->replans > r.replans) {
      // Planned again by the coordinator (strayed from its route, the route blocked, a retry).
      spdlog::info("event=replanned robot={} replans={} route_m={:.1f} begin_ms={:.1f}", r.id,
                   view->replans, view->route_length, 1e3 * (t_solve - t_begin));
      r.replans = view->replans;
    }
    // The blind-area speed limit: the robot's position and its route over the next seconds.
    std::vector<Vec2> window;
    if (const planner::Trajectory* ref = fleet_->coordinator().Reference(c.id)) {
      const std::size_t from =
          view ? static_cast<std::size_t>(view->route_progress *
                                          static_cast<double>(ref->points.size()))
               : 0;
      const std::size_t n = static_cast<std::size_t>(kRouteWindow / ref->sample_time);
      for (std::size_t k = from; k < std::min(ref->points.size(), from + n); k += 5) {
        window.emplace_back(ref->points[k].x, ref->points[k].y);
      }
    }
    const controller::State& x0 = it->second.second->state;
    const double limit = health_.SpeedLimit(Vec2(x0(controller::kX), x0(controller::kY)), window,
                                            options_.blind_speed);
    if (limit != r.speed_limit) {
      if (std::isfinite(limit)) {
        spdlog::warn("event=slowed robot={} limit={} reason=blind_area silent_isns=\"{}\"", r.id,
                     limit, Join(health_.Silent()));
      } else {
        spdlog::info("event=speed_restored robot={}", r.id);
      }
      r.speed_limit = limit;
    }
    if (std::isfinite(limit)) ++r.slowed_cycles;
    controller::Input u = LimitSpeed(c.input, x0, limit, kPeriod, r.model.emergency_deceleration);
    std::vector<controller::State> horizon = c.predicted;
    if (std::isfinite(limit)) {
      for (auto& h : horizon) {
        h(controller::kVf) = std::clamp(h(controller::kVf), -limit, limit);
        h(controller::kVr) = std::clamp(h(controller::kVr), -limit, limit);
      }
    }
    PublishCommand(r, u, horizon, Now());
    if (controller::IsFallback(c.status)) {
      ++r.fallbacks;
      spdlog::debug("event=fallback robot={} status={}", r.id, controller::ToString(c.status));
    }
    if (c.activity != r.activity) {
      if (c.activity == fleet::Activity::kNoRoute) {
        spdlog::warn("event=no_route robot={} place={}", r.id, r.goal.value_or("-"));
      }
      r.activity = c.activity;
      fleet_changed_ = true;
    }
  }
  const double work = Now() - t0;
  work_ms_.push_back(1e3 * work);
  work_estimate_ = 0.8 * work_estimate_ + 0.2 * work;
  if (work > kPeriod) {
    ++counters_.overruns;
    spdlog::warn(
        "event=overrun cycle={} work_ms={:.1f} snapshot_ms={:.1f} begin_ms={:.1f} "
        "solve_ms={:.1f} end_ms={:.1f} publish_ms={:.1f} robots={}",
        cycle_, 1e3 * work, 1e3 * (t_begin - t0), 1e3 * (t_solve - t_begin),
        1e3 * (t_end - t_solve), 1e3 * (t_publish - t_end), 1e3 * (Now() - t_publish),
        observations.size());
  }
  if (fleet_changed_ || t0 - last_fleet_state_ >= kFleetStatePeriod) PublishFleetState(t0);
}

void Server::PublishCommand(Robot& r, const controller::Input& u,
                            std::span<const controller::State> horizon, double t) {
  if (r.next_seq == 0) {
    // Above whatever the robot applied before (an earlier server): its firmware discards a seq
    // that is not newer than the last it applied.
    std::lock_guard lk(mu_);
    r.next_seq = r.max_echo + 1;
  }
  proto::Sample<wardfleet_msg_ControlCommand> cmd(proto::Topic::kControlCommand);
  proto::SetId(cmd->robot_id, r.id);
  cmd->seq = r.next_seq++;
  cmd->a_f = u(controller::kAf);
  cmd->a_r = u(controller::kAr);
  cmd->delta_f = u(controller::kDeltaF);
  cmd->delta_r = u(controller::kDeltaR);
  cmd->valid_for_ms = kValidForMs;
  std::vector<wardfleet_msg_PlanPoint> points;
  for (std::size_t k = 0; k < horizon.size(); ++k) {
    points.push_back(PlanPoint(kPeriod * static_cast<double>(k + 1), horizon[k]));
  }
  proto::AssignSequence(cmd->horizon, std::span<const wardfleet_msg_PlanPoint>(points));
  const double published = Now();
  if (!command_writer_->Write(*cmd)) {
    spdlog::error("event=write_failed type=ControlCommand robot={} seq={}", r.id, cmd->seq);
    return;
  }
  {
    std::lock_guard lk(mu_);
    r.delay.Published(cmd->seq, published);
  }
  r.stream.Published(published);
  r.last_input = u;
  if (!horizon.empty()) {
    proto::Sample<wardfleet_msg_RobotPlan> plan(proto::Topic::kRobotPlan);
    proto::SetId(plan->robot_id, r.id);
    plan->stamp_ns = Nanoseconds(t);
    proto::AssignSequence(plan->points, std::span<const wardfleet_msg_PlanPoint>(points));
    plan_writer_->Write(*plan);
  }
}

void Server::PublishFleetState(double t) {
  last_fleet_state_ = t;
  fleet_changed_ = false;
  proto::Sample<wardfleet_msg_FleetState> state(proto::Topic::kFleetState);
  proto::SetId(state->server_id, server_id_);
  state->stamp_ns = Nanoseconds(t);
  state->cycle = cycle_;
  std::vector<wardfleet_msg_RobotState> robots;
  {
    std::lock_guard lk(mu_);
    for (const auto& [id, r] : robots_) {
      wardfleet_msg_RobotState s{};
      proto::SetId(s.robot_id, id);
      s.kind = r.kind;
      s.mode = r.mode;
      s.x = r.fused_pose.x;
      s.y = r.fused_pose.y;
      s.heading = r.fused_pose.heading;
      s.speed = r.fused_speed;
      s.battery = r.battery;
      s.delay_ms = 1e3 * r.delay.delay().value_or(0.0);
      s.online = r.online && r.has_pose;
      s.localisation = r.localisation;
      s.unlocalised_s = r.online && r.localisation != wardfleet_msg_LOCALISATION_LOCALISED
                            ? t - r.online_since
                            : 0.0;
      robots.push_back(s);
    }
  }
  proto::AssignSequence(state->robots, std::span<const wardfleet_msg_RobotState>(robots));
  state_writer_->Write(*state);
}

// Goals and clouds, between cycles.
bool Server::AreaClear(const Pose2& centre, double length, double width, double wall_clearance,
                       std::span<const controller::Obstacle> others,
                       double others_clearance) const {
  const controller::ConvexPolygon area =
      controller::ConvexPolygon::Rectangle(centre, length, width);
  if (solid_.At(area) < wall_clearance) return false;
  const map::DistanceGrid& grid = world_.grid();
  int cx0, cy0, cx1, cy1;
  const double reach = 0.5 * (length + width) + 0.5;
  grid.CellOf({centre.x - reach, centre.y - reach}, &cx0, &cy0);
  grid.CellOf({centre.x + reach, centre.y + reach}, &cx1, &cy1);
  if (grid.AnyObservedIn(cx0, cy0, cx1, cy1) && !grid.FootprintFree(centre, length, width, 0.0)) {
    return false;
  }
  for (const controller::Obstacle& o : others) {
    if (controller::Distance(area, o.shape.Transformed(o.pose)).distance < others_clearance) {
      return false;
    }
  }
  return true;
}

void Server::NoteLocalisation(Robot& r, double t) {
  wardfleet_msg_Localisation now = wardfleet_msg_LOCALISATION_LOCALISED;
  if (!r.online) {
    now = wardfleet_msg_LOCALISATION_OFFLINE;
  } else if (!r.localiser.initialised()) {
    now = wardfleet_msg_LOCALISATION_NOT_SEEN;
  } else if (!r.in_fleet && r.probe) {
    now = wardfleet_msg_LOCALISATION_HEADING_UNKNOWN;
  }
  if (now != r.localisation) fleet_changed_ = true;
  if (now == wardfleet_msg_LOCALISATION_LOCALISED && r.unlocalised_warned &&
      r.localisation != wardfleet_msg_LOCALISATION_LOCALISED) {
    spdlog::info("event=localised robot={} after_s={:.1f}", r.id, t - r.online_since);
  }
  r.localisation = now;
  if (r.unlocalised_warned || t - r.online_since < kUnlocalisedWarning) return;
  if (now == wardfleet_msg_LOCALISATION_NOT_SEEN) {
    r.unlocalised_warned = true;
    spdlog::warn(
        "event=not_localised robot={} online_s={:.1f} reason=\"{}\"", r.id, t - r.online_since,
        "no ISN has detected it since it came online: it stands where no ISN sees it (move it "
        "into an ISN's field of view; docs/server.md, Where robots can start)");
  } else if (now == wardfleet_msg_LOCALISATION_HEADING_UNKNOWN) {
    r.unlocalised_warned = true;
    spdlog::warn("event=not_localised robot={} online_s={:.1f} reason=\"{}\"", r.id,
                 t - r.online_since,
                 "seen, but its heading is not yet known: the heading probe moves it along its "
                 "axis until the detections tell which way it faces");
  }
}

bool Server::HeadingKnown(Robot& r, const PoseEstimate& estimate, double t) {
  if (estimate.heading_ambiguous && !r.probe_gave_up) return false;
  if (r.probe) {
    if (!r.probe_gave_up) {
      spdlog::info(
          "event=heading_found robot={} heading_deg={:.0f} travelled_m={:.3f} probe_s={:.1f}", r.id,
          estimate.pose.heading * 180.0 / M_PI, r.probe->travelled(), t - r.probe_started);
    }
    r.probe.reset();
  }
  return true;
}

void Server::Probe(Robot& r, const PoseEstimate& estimate,
                   std::span<const controller::Obstacle> others, double t) {
  if (!estimate.heading_ambiguous || r.probe_gave_up) return;
  if (!r.probe) {
    r.probe.emplace(t);
    r.probe_started = t;
    ++r.heading_probes;
    spdlog::info(
        "event=heading_probe robot={} x={:.2f} y={:.2f} reason=\"it stands at no place: "
        "its heading is known only up to 180 degrees\"",
        r.id, estimate.pose.x, estimate.pose.y);
  }
  const controller::VehicleGeometry& g = r.model.geometry;
  const HeadingProbeSettings& ps = r.probe->settings();
  // Clear: the footprint stretched both ways along the axis (ProbeSweep).
  const bool clear = AreaClear(estimate.pose, g.length + 2.0 * ps.distance, g.width,
                               ps.wall_clearance, others, ps.others_clearance);
  const HeadingProbe::Phase before = r.probe->phase();
  const controller::Input u = r.probe->Command(t, kPeriod, estimate.wheels, clear);
  PublishCommand(r, u, {}, Now());
  r.fused_pose = estimate.pose;
  r.fused_speed = 0.5 * (estimate.wheels.v_f + estimate.wheels.v_r);
  r.has_pose = true;  // its footprint is kept out of the clouds
  if (r.probe->phase() == HeadingProbe::Phase::kWaiting &&
      before != HeadingProbe::Phase::kWaiting) {
    spdlog::info("event=heading_probe_waits robot={} reason=\"its axis is not clear\"", r.id);
  }
  if (r.probe->finished()) {
    r.probe_gave_up = true;
    spdlog::warn(
        "event=heading_unresolved robot={} probe={} travelled_m={:.3f} "
        "what=\"routed with the likelier heading\"",
        r.id, ToString(r.probe->phase()), r.probe->travelled());
  }
}

void Server::Between(double deadline) {
  SendGoals(Now());
  // ISN clouds into the world map, the least recently integrated ISN first, while time is left
  // (and within the budget): 48 ISNs at 2 Hz would cost more than a core.
  const double budget_end = std::min(deadline, Now() + options_.cloud_budget_ms * 1e-3);
  std::vector<std::pair<double, std::string>> order;
  for (const auto& [isn, cloud] : clouds_) order.emplace_back(integrated_at_[isn], isn);
  std::sort(order.begin(), order.end());
  // Footprints of the robots and people: their points are not static obstacles.
  struct Keepout {
    Pose2 pose;
    double half_length, half_width;
  };
  // A robot's own returns from before it was known (its RobotInfo or its first detections lost,
  // or it moved while offline) are in the map where it stands, and it would stand inside an
  // obstacle: the ground under its keep-out is cleared once it is online with a pose.
  for (Robot* r : view_) {
    if (!r->online || !r->has_pose || r->ground_cleared) continue;
    const map::IntegrationStats cleared =
        world_.ClearFootprint(r->fused_pose, 0.5 * r->model.geometry.length + kKeepoutMargin,
                              0.5 * r->model.geometry.width + kKeepoutMargin);
    r->ground_cleared = true;
    if (cleared.columns_changed > 0) {
      spdlog::info(
          "event=ground_cleared robot={} columns={} what=\"its own returns, from before "
          "it was known, taken out of the map\"",
          r->id, cleared.columns_changed);
    }
  }
  std::vector<Keepout> keepouts;
  for (const Robot* r : view_) {
    // A robot not localised yet would leave its own returns in the map as a static obstacle (and
    // then stand inside it): no cloud is integrated until every robot online has a pose.
    if (r->online && !r->has_pose) return;
    if (r->has_pose) {
      keepouts.push_back({r->fused_pose, 0.5 * r->model.geometry.length + kKeepoutMargin,
                          0.5 * r->model.geometry.width + kKeepoutMargin});
    }
  }
  {
    std::lock_guard lk(mu_);
    for (const map::Track& tr : tracker_.Tracks(Now())) {
      const double half = 0.5 * std::max(tr.length, tr.width) + 0.3;
      keepouts.push_back({Pose2{tr.state(map::kTrackX), tr.state(map::kTrackY), 0.0}, half, half});
    }
    // Robots seen but not announced within the last few seconds, likewise, until they have a
    // pose: a robot announced but not yet online has no pose and no keep-out of its own (in the
    // clean-clone check under 20 % packet loss a cart's returns went into the map in the 67 ms
    // between its RobotInfo and its first odometry, and it then stood inside an obstacle).
    const double now = Now();
    std::erase_if(unannounced_, [&](const auto& e) {
      const auto it = robots_.find(e.first);
      return (it != robots_.end() && it->second.has_pose) || now - e.second.t > 5.0;
    });
    for (const auto& [rid, box] : unannounced_) {
      keepouts.push_back(
          {box.pose, 0.5 * box.length + kKeepoutMargin, 0.5 * box.width + kKeepoutMargin});
    }
  }
  for (const auto& [when, isn] : order) {
    if (Now() >= budget_end) break;
    map::PointCloud cloud = std::move(clouds_[isn]);
    clouds_.erase(isn);
    const std::size_t before = cloud.points.size();
    std::erase_if(cloud.points, [&](const Eigen::Vector3f& p) {
      for (const Keepout& k : keepouts) {
        const double dx = p.x() - k.pose.x, dy = p.y() - k.pose.y;
        const double c = std::cos(k.pose.heading), s = std::sin(k.pose.heading);
        if (std::abs(c * dx + s * dy) <= k.half_length &&
            std::abs(-s * dx + c * dy) <= k.half_width) {
          return true;
        }
      }
      return false;
    });
    cloud_points_dropped_ += static_cast<long>(before - cloud.points.size());
    try {
      world_.Integrate(cloud);
      ++clouds_integrated_;
    } catch (const std::invalid_argument& e) {
      std::lock_guard lc(counters_.mu);
      ++counters_.dropped["IsnCloud.map"];
      spdlog::warn("event=dropped type=IsnCloud isn={} reason=\"{}\"", isn, e.what());
    }
    integrated_at_[isn] = Now();
  }
}

std::optional<std::string> Server::NextTourPlace(const Robot& r) {
  const fleet::JobManager& lifecycle = fleet_->lifecycle();
  std::vector<const map::Place*> candidates;
  for (const map::Place& p : facility_.places) {
    if (!TourPlace(facility_, lifecycle.reservations().sections(), p) ||
        (r.goal && *r.goal == p.name)) {
      continue;
    }
    const auto near = [&](const Pose2& at) {
      return std::hypot(at.x - p.pose.x, at.y - p.pose.y) < 3.0;
    };
    bool taken = false;
    for (const auto& [id, m] : lifecycle.robots()) {  // itself too: not where it already is
      taken = taken || (id != r.id && (m.destination() == p.name || m.go_to == p.name));
    }
    for (const Robot* o : view_) taken = taken || (o->has_pose && near(o->fused_pose));
    if (!taken) candidates.push_back(&p);
  }
  if (candidates.empty()) return std::nullopt;
  return candidates[std::uniform_int_distribution<std::size_t>(0, candidates.size() - 1)(rng_)]
      ->name;
}

void Server::SendGoals(double t) {
  const fleet::JobManager& lifecycle = fleet_->lifecycle();
  for (Robot* rp : view_) {
    Robot& r = *rp;
    if (r.takes_jobs || !r.in_fleet) continue;
    const fleet::ManagedRobot& m = lifecycle.Robot(r.id);
    if (r.goals_reached < r.goals_sent && !m.go_to) {
      ++r.goals_reached;
      spdlog::info("event=arrived robot={} place={} t={:.1f}", r.id, r.goal.value_or("-"), t);
    }
    if (r.goals_reached < r.goals_sent) continue;  // on its way (or waiting to be back)
    std::optional<std::string> place;
    if (const auto g = goals_.find(r.id); g != goals_.end() && r.goals_sent == 0) {
      place = g->second;
    } else if (options_.tour && m.mode() == fleet::RobotMode::kIdle &&
               m.leg() == fleet::Leg::kNone) {
      place = NextTourPlace(r);
    }
    if (!place) continue;
    const auto t0 = Clock::now();
    const fleet::ActionResult sent = fleet_->Apply(fleet::GoToPlace{r.id, *place}, FleetNow());
    if (!sent.ok()) {
      spdlog::error("event=goal_failed robot={} place={} what=\"{}\"", r.id, *place, sent.error);
      continue;
    }
    r.goal = *place;
    ++r.goals_sent;
    fleet_changed_ = true;
    const fleet::ManagedRobot& after = lifecycle.Robot(r.id);
    const std::optional<fleet::RobotView> view = fleet_->coordinator().Robot(r.id);
    spdlog::info("event=goal robot={} place={} leg={} waits={} route_m={:.1f} plan_ms={:.0f}", r.id,
                 *place, fleet::ToString(after.leg()),
                 after.pending() || lifecycle.traffic().Waiting(r.id),
                 view ? view->route_length : 0.0, 1e3 * Seconds(Clock::now(), t0));
  }
}

// --- Jobs ----------------------------------------------------------------------------------------

// Opens the store. When it cannot be opened, every request is refused with the error and the
// robots are driven as without jobs (they stand still).
void Server::OpenStore() {
  try {
    store_.emplace(options_.store);
  } catch (const std::exception& e) {
    store_error_ = e.what();
    spdlog::error("event=store_failed path={} what=\"{}\" jobs=refused", options_.store, e.what());
  }
}

// Every unfinished job as the store has it, at once (a late joiner of JobStatus sees them); the
// desk refuses requests until they are resumed.
void Server::PublishStored() {
  if (!store_) {
    desk_->SetFleet(nullptr, store_error_);
    return;
  }
  const std::vector<fleet::Job> open = store_->LoadUnfinished();
  for (const fleet::Job& job : open) {
    desk_->Publish(job);
    if (!job.robot_id.empty()) recover_robots_.insert(job.robot_id);
  }
  desk_->SetFleet(nullptr, "the server is resuming the stored jobs; try again in a few seconds");
  spdlog::info("event=store_opened path={} jobs={} unfinished={} robots_to_wait_for={}",
               options_.store, store_->Count(), open.size(), recover_robots_.size());
}

bool Server::RecoveryDue() {
  bool all_back = true;
  {
    std::lock_guard lk(mu_);  // the receiver inserts robots
    for (const std::string& id : recover_robots_) {
      const auto it = robots_.find(id);
      all_back = all_back && it != robots_.end() && it->second.in_fleet;
    }
  }
  return all_back || Now() >= options_.recover_wait;
}

// Answers the queued job requests and commands (cycle thread, between cycles).
void Server::ServeJobs() {
  std::vector<JobMessage> in;
  std::vector<std::pair<std::string, std::string>> invalid;
  {
    std::lock_guard lk(job_mu_);
    if (!recovered_ && jobs_enabled_) {
      // Held until the stored jobs are resumed, so that nothing new races the recovery.
      if (job_invalid_.empty()) return;
      invalid.swap(job_invalid_);
    } else {
      in.swap(job_inbox_);
      invalid.swap(job_invalid_);
    }
  }
  for (const auto& [id, why] : invalid) desk_->Reject(id, why);
  if (!in.empty()) {
    std::vector<JobDesk::Unlocalised> unlocalised;
    for (const Robot* r : view_) {
      if (!r->online || r->in_fleet || r->localisation == wardfleet_msg_LOCALISATION_LOCALISED) {
        continue;
      }
      unlocalised.push_back({r->id, r->model.kind,
                             r->localisation == wardfleet_msg_LOCALISATION_NOT_SEEN
                                 ? "no ISN has detected it, it stands where no ISN sees it"
                                 : "its heading is not yet known"});
    }
    desk_->SetUnlocalised(std::move(unlocalised));
  }
  for (const JobMessage& m : in) {
    const fleet::Time now = FleetNow();
    if (const auto* r = std::get_if<wardfleet_msg_JobRequest>(&m)) {
      desk_->OnRequest(*r, now);
    } else {
      desk_->OnCommand(std::get<wardfleet_msg_JobCommand>(m), now);
    }
  }
  if (!in.empty()) {
    desk_->PublishChanged();
    fleet_changed_ = true;
  }
}

// --auto-confirm: staff confirm every step a job waits on that long after it began to wait.
std::vector<fleet::FleetAction> Server::AutoConfirm(double t) {
  std::vector<fleet::FleetAction> due;
  if (options_.auto_confirm <= 0.0 || !fleet_->jobs_running()) return due;
  const fleet::Actor kAuto{fleet::ActorKind::kStaff, "auto-confirm"};
  for (const auto& [id, job] : fleet_->jobs()->jobs()) {
    const bool waiting =
        job.state == fleet::JobState::kAtPickup || job.state == fleet::JobState::kAtDropoff;
    const std::string key = id + "/" + fleet::ToString(job.state);
    if (!waiting) continue;
    const auto [it, fresh] = waiting_since_.emplace(key, t);
    if (!fresh && t - it->second >= options_.auto_confirm)
      due.push_back(fleet::ConfirmJob{id, kAuto});
  }
  return due;
}

// A home for a job robot first seen at `pose`: its --home, else the nearest parking or charger
// place that an ISN sees (a robot parked out of sight is only dead-reckoned) and no other job
// robot has, else the nearest such place of any kind, else the nearest free place.
std::string Server::HomeFor(const std::string& robot, const Pose2& pose) const {
  if (const auto it = homes_.find(robot); it != homes_.end()) return it->second;
  std::set<std::string> taken;
  for (const auto& [id, place] : homes_) taken.insert(place);
  if (const fleet::JobManager* jobs = fleet_->jobs()) {
    for (const auto& [id, r] : jobs->robots()) taken.insert(r.home);
  }
  const map::Place* best = nullptr;
  double best_d = std::numeric_limits<double>::infinity();
  auto seen = [&](const map::Place& p) { return facility_.SeenByIsn(Vec2(p.pose.x, p.pose.y)); };
  for (int pass = 0; pass < 3 && best == nullptr; ++pass) {
    for (const map::Place& p : facility_.places) {
      const bool parking = p.kind == map::PlaceKind::kParking || p.kind == map::PlaceKind::kCharger;
      if (taken.count(p.name) > 0 || (pass == 0 && !parking) || (pass < 2 && !seen(p))) continue;
      const double d = std::hypot(p.pose.x - pose.x, p.pose.y - pose.y);
      if (d < best_d) {
        best_d = d;
        best = &p;
      }
    }
  }
  return best != nullptr ? best->name : std::string();
}

// --- Stopping ------------------------------------------------------------------------------------

// Brakes every robot with a few commands that take its wheels to a standstill (the robot's own
// watchdog would do it too, 0.3 s later and at its emergency deceleration).
void Server::BrakeAll() {
  spdlog::info("event=stopping robots={}", robots_.size());
  const double a_max = fleet_->coordinator().settings().mpc.u_max(controller::kAf);
  auto next = Clock::now();
  for (int k = 0; k < kStopCycles; ++k) {
    bool all_still = true;
    std::vector<std::pair<Robot*, WheelState>> targets;
    {
      std::lock_guard lk(mu_);
      for (auto& [id, r] : robots_) {
        if (!r.online || !r.localiser.initialised()) continue;
        const WheelState w = r.localiser.EstimateAt(Now()).wheels;
        targets.emplace_back(&r, w);
      }
    }
    for (auto& [r, w] : targets) {
      controller::Input u;
      u << std::clamp(-w.v_f / kPeriod, -a_max, a_max), std::clamp(-w.v_r / kPeriod, -a_max, a_max),
          w.delta_f, w.delta_r;
      all_still = all_still && std::abs(w.v_f) < 0.02 && std::abs(w.v_r) < 0.02;
      PublishCommand(*r, u, {}, Now());
    }
    if (all_still && k >= 2) break;
    next += std::chrono::milliseconds(100);
    std::this_thread::sleep_until(next);
  }
}

void Server::WriteStats() {
  if (options_.stats_file.empty()) return;
  nlohmann::ordered_json j;
  const Percentiles work = Summarise(work_ms_);
  j["server_id"] = server_id_;
  j["cycles"] = counters_.cycles.load();
  j["overruns"] = counters_.overruns.load();
  j["cycle_time_ms"] = {{"median", work.median}, {"p99", work.p99}, {"max", work.max}};
  const Percentiles ages = Summarise(isn_ages_);
  j["isn_data_age_ms"] = {{"median", 1e3 * ages.median}, {"p99", 1e3 * ages.p99}};
  {
    std::lock_guard lk(counters_.mu);
    j["dropped"] = counters_.dropped;
  }
  j["unknown_robot_messages"] = counters_.unknown_robot.load();
  j["unknown_isn_messages"] = counters_.unknown_isn.load();
  j["clouds_integrated"] = clouds_integrated_;
  j["cloud_points_dropped_in_footprints"] = cloud_points_dropped_;
  j["isn_silences"] = silences_;
  int reached = 0, total = 0;
  nlohmann::json robots = nlohmann::json::array();
  for (const auto& [id, r] : robots_) {  // the receiver has stopped
    reached += r.goals_reached;
    total += r.goals_sent;
    const auto d = r.delay.delay();
    robots.push_back({{"id", id},
                      {"kind", fleet::ToString(r.model.kind)},
                      {"commands", r.stream.count},
                      {"command_rate_hz", r.stream.rate()},
                      {"max_command_gap_s", r.stream.max_gap},
                      {"goals_reached", r.goals_reached},
                      {"goals_total", r.goals_sent},
                      {"delay_ms", d ? nlohmann::json(1e3 * *d) : nlohmann::json(nullptr)},
                      {"delay_samples", r.delay.total_samples()},
                      {"fallbacks", r.fallbacks},
                      {"detections_fused", r.localiser.stats().detections_fused},
                      {"detections_gated", r.localiser.stats().detections_gated},
                      {"localiser_restarts", r.localiser.stats().restarts},
                      {"final_pose", r.has_pose ? nlohmann::json{r.fused_pose.x, r.fused_pose.y,
                                                                 r.fused_pose.heading}
                                                : nlohmann::json(nullptr)},
                      {"slowed_cycles", r.slowed_cycles},
                      {"heading_probes", r.heading_probes},
                      {"replans", r.replans}});
  }
  nlohmann::json utilisation = nlohmann::json::object();
  const fleet::JobManager* jobs = fleet_->jobs();
  if (jobs && first_jobs_s_ >= 0.0 && last_step_s_ > first_jobs_s_) {
    const double last = fleet::Seconds(FleetTime(last_step_s_));
    for (const auto& [id, m] : jobs->robots()) {
      double working = m.working_time;
      if (m.working_since) working += last - fleet::Seconds(*m.working_since);
      utilisation[id] = working / (last_step_s_ - first_jobs_s_);
    }
  }
  j["jobs"] = {{"store", options_.store},
               {"store_error", store_error_},
               {"requests", desk_ ? desk_->requests() : 0},
               {"rejected", desk_ ? desk_->rejected() : 0},
               {"known", jobs ? jobs->jobs().size() : 0},
               {"deadlocks", fleet_->standstills().standstills()},
               {"long_waits", fleet_->standstills().long_waits()},
               {"deadlocks_resolved", fleet_->lifecycle().deadlocks_resolved()},
               {"utilisation", utilisation}};
  j["goals_reached"] = reached;
  j["goals_total"] = total;
  j["robots"] = robots;
  std::ofstream f(options_.stats_file);
  f << proto::DumpJson(j, 2) << '\n';
  if (!f) spdlog::error("event=stats_failed path={}", options_.stats_file);
}

}  // namespace

int Serve(const ServeOptions& options) {
  const auto level = spdlog::level::from_str(options.log_level);
  if (level == spdlog::level::off && options.log_level != "off") {
    std::fprintf(stderr,
                 "wardfleet: error: --log-level '%s': not one of trace, debug, info, warn, error, "
                 "critical, off\n",
                 options.log_level.c_str());
    return kExitBadInput;
  }
  if (options.duration < 0 || !std::isfinite(options.duration)) {
    std::fprintf(stderr, "wardfleet: error: --duration %g: must be >= 0\n", options.duration);
    return kExitBadInput;
  }
  map::Facility facility;
  try {
    facility = options.facility_file.empty() ? map::DefaultFacility()
                                             : map::LoadFacility(options.facility_file);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "wardfleet: error: %s\n", e.what());
    return kExitBadInput;
  }
  // ROBOT=PLACE options: --goal (a robot once) and --home (a robot once, a place once).
  auto assignments = [&](const std::vector<std::string>& given, const char* flag, const char* what,
                         bool unique_places) -> std::optional<std::map<std::string, std::string>> {
    std::map<std::string, std::string> out;
    for (const std::string& g : given) {
      const auto eq = g.find('=');
      if (eq == std::string::npos || eq == 0 || eq + 1 == g.size()) {
        std::fprintf(stderr, "wardfleet: error: %s '%s': expected ROBOT=PLACE\n", flag, g.c_str());
        return std::nullopt;
      }
      const std::string robot = g.substr(0, eq), place = g.substr(eq + 1);
      if (facility.FindPlace(place) == nullptr) {
        std::fprintf(stderr,
                     "wardfleet: error: %s '%s': unknown place '%s' in facility '%s'; "
                     "closest: %s\n",
                     flag, g.c_str(), place.c_str(), facility.name.c_str(),
                     Join(map::ClosestPlaces(facility, place)).c_str());
        return std::nullopt;
      }
      for (const auto& [other, p] : out) {
        if (unique_places && p == place) {
          std::fprintf(stderr, "wardfleet: error: %s '%s': '%s' is robot '%s''s %s already\n", flag,
                       g.c_str(), place.c_str(), other.c_str(), what);
          return std::nullopt;
        }
      }
      if (!out.emplace(robot, place).second) {
        std::fprintf(stderr, "wardfleet: error: %s '%s': robot '%s' already has a %s\n", flag,
                     g.c_str(), robot.c_str(), what);
        return std::nullopt;
      }
    }
    return out;
  };
  std::optional<std::map<std::string, std::string>> goals =
      assignments(options.goals, "--goal", "goal", false);
  if (!goals) return kExitBadInput;
  std::optional<std::map<std::string, std::string>> homes =
      assignments(options.homes, "--home", "home", true);
  if (!homes) return kExitBadInput;
  if (!(options.auto_confirm >= 0) || !std::isfinite(options.auto_confirm)) {
    std::fprintf(stderr, "wardfleet: error: --auto-confirm %g: must be >= 0\n",
                 options.auto_confirm);
    return kExitBadInput;
  }
  if (!options.stats_file.empty()) {
    std::ofstream probe(options.stats_file, std::ios::app);
    if (!probe) {
      std::fprintf(stderr, "wardfleet: error: --stats %s: cannot be written\n",
                   options.stats_file.c_str());
      return kExitOutputFailed;
    }
  }
  // Depot places no ISN sees: a robot parked there is not localised when the server starts.
  std::vector<std::string> unseen;
  for (const map::Place& p : facility.places) {
    const bool depot = p.kind == map::PlaceKind::kParking || p.kind == map::PlaceKind::kCharger;
    if (depot && !facility.SeenByIsn(Vec2(p.pose.x, p.pose.y))) unseen.push_back(p.name);
  }
  if (options.check) {
    const fs::path store = fs::absolute(options.store);
    if (!fs::is_directory(store.parent_path())) {
      std::fprintf(stderr, "wardfleet: error: store '%s': its folder '%s' does not exist\n",
                   options.store.c_str(), store.parent_path().c_str());
      return kExitBadInput;
    }
    std::printf(
        "serve: ok: domain %u, facility '%s' (%s: %zu places, %zu ISNs), store %s%s, %zu goals, "
        "%zu homes, log level %s\n",
        options.domain, facility.name.c_str(), facility.source.c_str(), facility.places.size(),
        facility.isns.size(), store.c_str(), fs::exists(store) ? "" : " (created at start)",
        goals->size(), homes->size(), options.log_level.c_str());
    if (!unseen.empty()) {
      std::printf(
          "serve: warning: no ISN sees the parking or charger places %s: a robot parked "
          "there is not localised until it is moved where an ISN sees it\n",
          Join(unseen).c_str());
    }
    return kExitOk;
  }
  auto logger = spdlog::stderr_color_mt("serve");
  spdlog::set_default_logger(logger);
  spdlog::set_level(level);
  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  planner::SeedOmpl(options.seed);
  if (!unseen.empty()) {
    spdlog::warn(
        "event=unseen_places places={} reason=\"no ISN sees these parking or charger "
        "places: a robot parked there is not localised until it is moved where an ISN "
        "sees it\"",
        Join(unseen));
  }
  try {
    Server server(options, std::move(facility), std::move(*goals), std::move(*homes));
    return server.Run();
  } catch (const std::exception& e) {
    spdlog::critical("event=failed what=\"{}\"", e.what());
    return 1;
  }
}

}  // namespace wardfleet::server
