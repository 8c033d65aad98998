#pragma once
// `wardfleet simulate` (issue 5): a ward's fleet doing a seeded stream of patient-transfer and
// material jobs, in one process on a simulated clock, with the same core code the server runs:
// fleet::JobManager (store, allocation, robot lifecycle), fleet::Coordinator (one APF-MPC per
// robot) and the planner. Each robot's plant is the rigid-body model integrated with RK4 between
// the 10 Hz cycles, its battery drains with distance and time and charges at chargers, and staff
// confirm each pickup and drop-off after a seeded dwell. Deterministic for a seed (except the wall
// time). docs/sim.md, "Ward simulation".
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "wardfleet/fleet/job.hpp"
#include "wardfleet/fleet/job_manager.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/runs/free_run.hpp"

namespace wardfleet::runs {

struct WardSimSettings {
  int beds = 3;
  int carts = 3;
  int jobs = 30;
  std::uint32_t seed = 1;
  /// s of simulated time after which the run stops, finished or not.
  double duration = 3.0 * 3600.0;
  /// s, the mean time between job requests (exponential; the first at t = 5 s).
  double mean_interarrival = 60.0;
  /// Share of patient transfers among the jobs (when the fleet has beds and carts). [0, 1].
  double transfer_share = 0.5;
  /// Shares of urgent and stat jobs; the rest are routine.
  double urgent_share = 0.2;
  double stat_share = 0.1;
  /// s, the mean staff time at a pickup and at a drop-off before the confirmation (uniform in
  /// [0.5, 1.5] times the mean).
  double pickup_dwell = 40.0;
  double dropoff_dwell = 40.0;
  /// The baseline allocation (fleet::AllocateGreedy) instead of the assignment.
  bool greedy = false;
  /// Robots that may lead with either end do (fleet::CoordinatorSettings::either_end_leads);
  /// false: the front always leads (the paper's robot, `simulate --front-leads`).
  bool either_end_leads = fleet::CoordinatorSettings{}.either_end_leads;
  /// Batteries: each robot starts with a state of charge drawn uniformly in [initial_soc_min, 1];
  /// drains as fleet::EnergyModel; charges at a charger to full in charge_time s.
  double initial_soc_min = 0.5;
  double charge_time = 1800.0;
  /// A robot taken offline (no reports, it brakes to a standstill and stays) at offline_at s,
  /// back online at offline_at + offline_for (0: for good). Empty: none.
  std::string offline_robot;
  double offline_at = 0.0;
  double offline_for = 0.0;
  /// s from the alarm for a robot dead in the others' way (offline or in error anywhere but a
  /// parking place or a charger: fleet::JobManager) until staff have moved it off the floor and
  /// said so (fleet::JobManager::Removed). Brought back online, it stands at its home then, as
  /// soon as that is clear. <= 0: staff never come.
  double staff_response = 180.0;
  /// A robot stuck (driving but not moving 0.3 m) for longer than this (s) counts as a deadlock.
  double deadlock_time = 60.0;
  /// The job store's file; empty: a fresh temporary file, removed afterwards.
  std::string store_path;
  /// A CSV of every robot's state once per simulated second (t,robot,x,y,heading_deg,speed,mode,
  /// leg,destination,activity,status,guarded,wait,yielding_to: guarded 1 when the guard braked
  /// that cycle's command; wait "place" when its destination is taken, "section" when it waits
  /// for a chain of narrow sections, else "-"; yielding_to the robot it gives way to, else "-");
  /// empty: none.
  std::string trace_path;
  fleet::JobManagerSettings manager;
  /// After the run, drive every completed job's legs again alone (FreeRuns): its free-run and
  /// route times, and the run's traffic_delay_ratio. Costs a roadmap per robot kind and the legs'
  /// driving once more, one robot at a time: about half the run's wall time again on the built-in
  /// ward (seed 1: 65.4 s against 42.6 s, peak 780 MiB against 420 MiB). The main run is the same
  /// with it or without.
  bool free_run = false;
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// A job request and when it is made (s from the start of the stream).
struct TimedRequest {
  double t = 0.0;
  fleet::JobRequest request;
};

/// The seeded stream of s.jobs requests for a fleet of s.beds and s.carts (the first at 5 s, then
/// exponential gaps of mean s.mean_interarrival, ids "sim-SEED-NNN"): transfers from a bay to
/// radiology, a lift or another bay; material from a clean pickup to a bay or from a bay to a
/// soiled drop-off. Throws std::invalid_argument when the facility has no places for the fleet's
/// jobs.
std::vector<TimedRequest> JobStream(const map::Facility& facility, const WardSimSettings& s);

/// Homes for n robots: the facility's parking places first, then its chargers. Throws
/// std::invalid_argument naming the facility when it has fewer.
std::vector<std::string> Homes(const map::Facility& facility, int n);

/// One job of the run as the store has it at the end (the strings are made where the summary is
/// written, WardSimJson).
struct WardSimJob {
  std::string id;
  fleet::JobKind kind = fleet::JobKind::kPatientTransfer;
  fleet::Priority priority = fleet::Priority::kRoutine;
  std::string pickup;
  std::string dropoff;
  std::string robot;                                 ///< the robot that did it last
  fleet::JobState state = fleet::JobState::kQueued;  ///< final (or last) state
  double submitted = 0.0;                            ///< s
  std::optional<double> finished;  ///< s, when it reached a final state; none: it did not
  /// Where its time went, s, from its history (they add up to finished - submitted): queued or
  /// assigned, the robot not yet set off (robot_wait); in to_pickup and to_dropoff less its waits
  /// in queues (driving); waiting there for a destination another robot has or for a chain of
  /// narrow sections (queues, and by zone: "place NAME" or the first section asked for); at the
  /// pickup and the drop-off (dwell).
  double robot_wait = 0.0;
  double driving = 0.0;
  double queues = 0.0;
  double dwell = 0.0;
  std::map<std::string, double> queue_by_zone;
  /// Its legs alone (WardSimSettings::free_run; none when off or when they did not end alone).
  std::optional<FreeRunTime> free_run;
};

/// Means over the completed jobs, s; free_run and route over those with a free run.
struct TimeSplit {
  double robot_wait = 0.0;
  double driving = 0.0;
  double free_run = 0.0;
  double route = 0.0;
  double queues = 0.0;
  double dwell = 0.0;
};

struct WardSimResult {
  std::string facility;
  std::uint32_t seed = 0;
  bool greedy = false;
  bool either_end_leads = false;
  int jobs_total = 0;     ///< requests accepted
  int jobs_rejected = 0;  ///< requests the manager refused (should be none)
  int jobs_completed = 0;
  int jobs_failed = 0;
  int jobs_cancelled = 0;
  int jobs_unfinished = 0;  ///< still open when the time cap was reached
  int jobs_lost = 0;        ///< accepted but no longer known to the store or the manager
  /// Robots meant to drive that did not move 0.3 m for more than deadlock_time (waits in a
  /// queue excepted: see long_waits).
  int deadlocks = 0;
  /// Waits longer than deadlock_time for a destination another robot has, or at a wait pose for
  /// a chain of narrow sections another robot holds.
  int long_waits = 0;
  int deadlocks_resolved = 0;  ///< by the manager's wait-for rule
  int collisions = 0;
  std::vector<std::string> collision_events;
  double min_clearance_robots = 0.0;
  double completion_mean = 0.0;  ///< s, submitted -> completed, over completed jobs
  double completion_p95 = 0.0;
  std::map<std::string, double> utilisation;  ///< robot id -> share of the time working
  std::map<std::string, double> distance;     ///< robot id -> m driven
  std::map<std::string, double> final_soc;
  std::map<std::string, int> routes_planned;  ///< robot id -> routes the coordinator planned
  int charges = 0;                            ///< visits to a charger
  double sim_time = 0.0;
  double wall_time = 0.0;
  double jobs_per_hour = 0.0;  ///< completed per simulated hour
  TimeSplit time_split;
  /// Over the completed jobs with a free run: their driving time over their free-run time (what
  /// the other robots cost, queues apart), and with their queue waits (travel_delay_ratio).
  /// None without free runs.
  std::optional<double> traffic_delay_ratio;
  std::optional<double> travel_delay_ratio;
  /// s waited in queues by the completed jobs, by zone.
  std::map<std::string, double> queue_by_zone;
  std::vector<WardSimJob> jobs;
  std::vector<fleet::FleetEvent> events;
};

/// A by-zone map (WardSimResult::queue_by_zone) as a list, longest first (ties in name order).
std::vector<std::pair<std::string, double>> LongestFirst(
    const std::map<std::string, double>& by_zone);

/// Where a run has got to, for a progress report.
struct WardSimProgress {
  double t = 0.0;          ///< s, the simulated time reached
  double duration = 0.0;   ///< s, the time cap (WardSimSettings::duration)
  int jobs_requested = 0;  ///< the stream's length (WardSimSettings::jobs)
  int jobs_submitted = 0;  ///< requests made so far
  int jobs_completed = 0;  ///< jobs completed so far
};

/// Called by SimulateWard once per simulated second. What it does cannot change the run: it gets
/// a copy of the figures, and the run reads nothing back. A caller that reports on the wall clock
/// reads the clock itself (the simulation reads none).
using WardSimProgressFn = std::function<void(const WardSimProgress&)>;

/// Runs the ward. The facility must have bed bays (for transfers) or pickups (for material),
/// and a parking, charger or other free place per robot for its home. `progress`, when set, is
/// called once per simulated second. Throws std::invalid_argument for invalid settings or a
/// facility that cannot host the fleet (naming what is missing).
WardSimResult SimulateWard(const map::Facility& facility, const WardSimSettings& settings,
                           const WardSimProgressFn& progress = {});

/// The result as JSON: jobs_total, jobs_completed, jobs_failed, jobs_unfinished, jobs_lost,
/// deadlocks, collisions, completion_time_s {mean, p95}, utilisation {id: 0..1}, sim_time_s,
/// wall_time_s and more (docs/sim.md).
nlohmann::json WardSimJson(const WardSimResult& result, bool with_jobs = false);

}  // namespace wardfleet::runs
