// End to end, jobs (issue 5): `wardfleet serve --store` and `wardfleet sim` as processes on a
// domain of their own over loopback, driven by the job commands (`dispatch`, `jobs`, `cancel`,
// `confirm`) as a person would run them. Real time: label e2e, run serially (tests/CMakeLists.txt).
//
// The job places are on the main corridor's centre line, under its ISNs, all facing east, so that
// a robot goes from one job's drop-off to the next one's pickup head first (a bed cannot yet turn
// round in a corridor; docs/server.md, "Where robots can start").

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "test_domain.hpp"
#include "wardfleet/cli/child_process.hpp"
#include "wardfleet/cli/demo_facility.hpp"
#include "wardfleet/fleet/job_store.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/proto/dds.hpp"

namespace wardfleet::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

// Homes and job places on the main corridor (y 17.45), heading east. The cart works x 12 to 27,
// the bed x 30 to 51.
std::vector<ExtraPlace> JobPlaces() {
  return {{"home_cart", "parking", 12.0, 17.45, 0.0}, {"home_bed", "parking", 30.0, 17.45, 0.0},
          {"c_16", "pickup", 16.0, 17.45, 0.0},       {"c_20", "dropoff", 20.0, 17.45, 0.0},
          {"c_23", "pickup", 23.0, 17.45, 0.0},       {"c_27", "dropoff", 27.0, 17.45, 0.0},
          {"c_35", "pickup", 35.0, 17.45, 0.0},       {"c_41", "dropoff", 41.0, 17.45, 0.0},
          {"c_45", "pickup", 45.0, 17.45, 0.0},       {"c_51", "dropoff", 51.0, 17.45, 0.0}};
}

using wardfleet::testing::E2eSlot;
using wardfleet::testing::TestDomain;
// A domain no test uses (above test_domain.hpp's 1 to 224; Cyclone's ports allow up to 232).
constexpr std::uint32_t kEmptyDomain = 230;

// What a command printed (standard output and error together) and its exit status.
struct Result {
  int status = -1;
  std::string output;
  // The last line that is a JSON object.
  json Json() const {
    std::istringstream in(output);
    std::string line;
    json j;
    while (std::getline(in, line)) {
      if (!line.empty() && line[0] == '{') j = json::parse(line);
    }
    return j;
  }
};

// Runs `wardfleet ARGS...` to its end, its output in DIR/cmd_N.log.
Result RunWardfleet(const fs::path& dir, int n, const std::vector<std::string>& args) {
  const fs::path log = dir / ("cmd_" + std::to_string(n) + ".log");
  ChildProcess p(WARDFLEET_BINARY, args, log);
  const std::optional<int> status = p.Wait(60.0);
  Result r;
  r.output = ReadText(log);
  if (status && WIFEXITED(*status)) r.status = WEXITSTATUS(*status);
  return r;
}

class JobWard {
 public:
  JobWard(const std::string& name, std::uint32_t domain)
      : dir_(fs::temp_directory_path() /
             ("wardfleet_jobs_" + name + "_" + std::to_string(getpid()))),
        domain_(domain) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    facility_file_ = dir_ / "facility.yaml";
    const std::vector<ExtraPlace> places = JobPlaces();
    std::ofstream(facility_file_) << WithPlaces(map::DefaultFacilityYaml(), places);
    store_ = dir_ / "jobs.sqlite";
    setenv("CYCLONEDDS_URI", proto::LoopbackConfig(10).c_str(), 1);
  }
  ~JobWard() {
    serve_.reset();
    sim_.reset();
    std::error_code ec;
    if (!::testing::Test::HasFailure()) fs::remove_all(dir_, ec);
  }

  std::uint32_t domain() const { return domain_; }
  const fs::path& store() const { return store_; }

  // A server on the ward's store, waiting until it serves and its job robots are added.
  void StartServe(const std::vector<std::string>& extra, int job_robots,
                  std::optional<fs::path> store = std::nullopt) {
    ++serves_;
    std::vector<std::string> args{"serve",
                                  "--domain",
                                  std::to_string(domain_),
                                  "--facility",
                                  facility_file_.string(),
                                  "--store",
                                  store.value_or(store_).string(),
                                  "--home",
                                  "cart_1=home_cart",
                                  "--home",
                                  "bed_1=home_bed"};
    args.insert(args.end(), extra.begin(), extra.end());
    serve_.emplace(WARDFLEET_BINARY, args, ServeLogPath());
    ASSERT_TRUE(WaitFor([&] { return CountOccurrences(ServeLog(), "event=serving") > 0; }, 90))
        << "serve did not start\n"
        << ServeLog();
    if (job_robots > 0) {
      ASSERT_TRUE(WaitFor(
          [&] {
            return CountOccurrences(ServeLog(), "event=job_robot ") >= job_robots &&
                   CountOccurrences(ServeLog(), "event=jobs_recovered") > 0;
          },
          60))
          << "the job robots were not added\n"
          << ServeLog();
    }
  }
  void StartSim(const std::vector<std::string>& robots) {
    std::vector<std::string> args{"sim",
                                  "--domain",
                                  std::to_string(domain_),
                                  "--facility",
                                  facility_file_.string(),
                                  "--people",
                                  "0",
                                  "--seed",
                                  "3"};
    for (const auto& r : robots) args.insert(args.end(), {"--robot", r});
    sim_.emplace(WARDFLEET_BINARY, args, dir_ / "sim.log");
  }
  void KillServe() {
    serve_->Signal(SIGKILL);
    serve_->Wait(10.0);
  }
  // The simulated robots stop: for the server, every one of them goes silent where it stands.
  void StopSim() {
    sim_->Signal(SIGTERM);
    sim_->Wait(10.0);
  }
  void StopServe() {
    serve_->Signal(SIGTERM);
    serve_->Wait(15.0);
    EXPECT_TRUE(serve_->ok()) << serve_->Describe();
  }

  // Runs `wardfleet ARGS...` to its end.
  Result Run(std::vector<std::string> args) { return RunWardfleet(dir_, ++commands_, args); }
  Result Dispatch(const std::string& kind, const std::string& from, const std::string& to,
                  std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"dispatch",  kind, "--from",   from,
                                  "--to",      to,   "--domain", std::to_string(domain_),
                                  "--timeout", "20"};
    args.insert(args.end(), extra.begin(), extra.end());
    return Run(args);
  }
  // `jobs --json`: id -> the job's status object.
  std::map<std::string, json> Jobs() {
    const Result r = Run({"jobs", "--json", "--domain", std::to_string(domain_)});
    std::map<std::string, json> out;
    if (r.status != 0) return out;
    const json all = r.Json();  // kept: a range-for over a temporary's member would dangle
    for (const json& j : all.at("jobs")) out[j.at("id").get<std::string>()] = j;
    return out;
  }

  bool WaitFor(const std::function<bool()>& pred, double seconds) {
    const auto end = Clock::now() + std::chrono::duration<double>(seconds);
    while (!pred()) {
      if (Clock::now() > end) return false;
      if (serve_ && !serve_->running()) return pred();
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    return true;
  }
  fs::path ServeLogPath() const { return dir_ / ("serve_" + std::to_string(serves_) + ".log"); }
  std::string ServeLog() const { return ReadText(ServeLogPath()); }
  std::string AllServeLogs() const {
    std::string all;
    for (int i = 1; i <= serves_; ++i) {
      all += "--- serve_" + std::to_string(i) + ".log\n" +
             ReadText(dir_ / ("serve_" + std::to_string(i) + ".log"));
    }
    return all;
  }

 private:
  fs::path dir_;
  std::uint32_t domain_;
  fs::path facility_file_;
  fs::path store_;
  int serves_ = 0;
  int commands_ = 0;
  std::optional<ChildProcess> serve_, sim_;
};

bool Contains(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

// Every bad request of issue 5 over DDS, with the message it must get, and the exit status 2; a
// repeat gets the original answer; cancel and confirm round trips; `jobs` as a late joiner.
TEST(JobsE2e, RequestsRepliesCancelConfirmAndALateJoiner) {
  JobWard ward("requests", TestDomain(E2eSlot::kJobRequests));
  ward.StartSim({"cart_1=cart@home_cart"});  // a cart only: no robot serves transfers
  ward.StartServe({}, 1);
  const std::string domain = std::to_string(ward.domain());

  // Accepted, and its repeat (same id, same content) gets the stored job back.
  Result ok = ward.Dispatch("material", "c_16", "c_20", {"--id", "m-1", "--requester", "ward 3"});
  EXPECT_EQ(ok.status, 0) << ok.output;
  EXPECT_TRUE(Contains(ok.output, "accepted job m-1 (")) << ok.output;
  Result repeat =
      ward.Dispatch("material", "c_16", "c_20", {"--id", "m-1", "--requester", "ward 3", "--json"});
  EXPECT_EQ(repeat.status, 0) << repeat.output;
  const json rj = repeat.Json();
  EXPECT_TRUE(rj.at("accepted").get<bool>());
  EXPECT_FALSE(rj.at("created").get<bool>());
  EXPECT_EQ(rj.at("job_id"), "m-1");

  // An unknown place, with the closest names.
  Result unknown = ward.Dispatch("material", "c_16", "c_21", {"--requester", "ward 3"});
  EXPECT_EQ(unknown.status, 2) << unknown.output;
  EXPECT_TRUE(Contains(unknown.output, "unknown place 'c_21'")) << unknown.output;
  EXPECT_TRUE(Contains(unknown.output, "closest: c_20")) << unknown.output;
  // A kind no robot serves.
  Result transfer = ward.Dispatch("transfer", "c_35", "c_41");
  EXPECT_EQ(transfer.status, 2) << transfer.output;
  EXPECT_TRUE(Contains(transfer.output, "no robot serves patient_transfer jobs"))
      << transfer.output;
  // A deadline already passed (relative and ISO 8601).
  Result passed = ward.Dispatch("material", "c_23", "c_27", {"--deadline", "-10m"});
  EXPECT_EQ(passed.status, 2) << passed.output;
  EXPECT_TRUE(Contains(passed.output, "has already passed")) << passed.output;
  Result passed_iso =
      ward.Dispatch("material", "c_23", "c_27", {"--deadline", "2020-01-01T00:00:00Z"});
  EXPECT_EQ(passed_iso.status, 2) << passed_iso.output;
  EXPECT_TRUE(Contains(passed_iso.output, "[deadline 2020-01-01T00:00:00Z, now "))
      << passed_iso.output;
  // A duplicate id with different content, naming the field.
  Result dup = ward.Dispatch("material", "c_16", "c_27", {"--id", "m-1", "--requester", "ward 3"});
  EXPECT_EQ(dup.status, 2) << dup.output;
  EXPECT_TRUE(Contains(dup.output,
                       "job 'm-1' already exists with different content: dropoff "
                       "'c_20' (stored) vs 'c_27'"))
      << dup.output;
  // Bad input found before anything is sent.
  Result priority = ward.Dispatch("material", "c_16", "c_20", {"--priority", "asap"});
  EXPECT_EQ(priority.status, 2) << priority.output;
  EXPECT_TRUE(Contains(priority.output, "--priority 'asap': not routine, urgent or stat"));
  Result time = ward.Dispatch("material", "c_16", "c_20", {"--earliest", "tomorrow"});
  EXPECT_EQ(time.status, 2) << time.output;
  EXPECT_TRUE(Contains(time.output, "--earliest 'tomorrow': not a time"));
  // No server on that domain.
  Result none = ward.Run({"dispatch", "material", "--from", "c_16", "--to", "c_20", "--domain",
                          std::to_string(kEmptyDomain), "--timeout", "1"});
  EXPECT_EQ(none.status, 4) << none.output;  // no server answered (exit_status.hpp)
  EXPECT_TRUE(Contains(
      none.output, "no server answering on domain " + std::to_string(kEmptyDomain) + " within 1 s"))
      << none.output;

  // A second job to cancel while it waits behind m-1 (or drives): cancelled; again: rejected.
  Result second = ward.Dispatch("material", "c_23", "c_27",
                                {"--id", "m-2", "--earliest", "2030-01-01T10:00:00+01:00",
                                 "--deadline", "2030-01-01T12:30:00Z"});
  ASSERT_EQ(second.status, 0) << second.output;
  // A command's exit status and what it printed.
  auto expect = [&](std::vector<std::string> args, int status, const std::string& text) {
    args.insert(args.end(), {"--domain", domain});
    const Result r = ward.Run(args);
    EXPECT_EQ(r.status, status) << r.output;
    EXPECT_TRUE(Contains(r.output, text)) << r.output;
  };
  expect({"cancel", "m-2", "--by", "nurse.kim"}, 0, "cancelled job m-2: cancelled");
  expect({"cancel", "m-2"}, 2, "job 'm-2' is cancelled already");
  expect({"confirm", "m-99"}, 2, "unknown job 'm-99'");

  // Robot commands: pause and resume; `removed` only for a robot offline or in error.
  expect({"removed", "cart_1"}, 2,
         "robot cart_1 is working: only a robot offline or in error is removed from the floor");
  expect({"pause", "cart_9"}, 2, "unknown robot 'cart_9'");
  expect({"pause", "cart_1", "--by", "nurse.kim"}, 0, "robot cart_1 paused");
  expect({"resume", "cart_1"}, 0, "robot cart_1 resumed");
  expect({"estop", "room_99"}, 2,
         "estop room_99: rejected: emergency stop: unknown room or zone 'room_99'");
  expect({"estop"}, 0, "stopped: cart_1");
  expect({"release"}, 0, "released: cart_1");

  // `jobs`, a late joiner: both jobs, m-2 cancelled by nurse.kim.
  std::map<std::string, json> jobs = ward.Jobs();
  ASSERT_EQ(jobs.count("m-1"), 1u);
  ASSERT_EQ(jobs.count("m-2"), 1u);
  EXPECT_EQ(jobs["m-2"]["state"], "cancelled");
  EXPECT_EQ(jobs["m-2"]["last_actor"], "staff:nurse.kim");
  EXPECT_EQ(jobs["m-2"]["earliest_start"], "2030-01-01T09:00:00Z");  // +01:00 read
  EXPECT_EQ(jobs["m-2"]["deadline"], "2030-01-01T12:30:00Z");
  EXPECT_EQ(jobs["m-1"]["requester"], "ward 3");
  EXPECT_EQ(jobs["m-1"]["robot"], "cart_1");

  // Confirm round trips: the cart drives to c_16 (4 m), staff confirm "loaded"; to c_20, staff
  // confirm "unloaded".
  ASSERT_TRUE(
      ward.WaitFor([&] { return ward.Jobs()["m-1"].value("state", "") == "at_pickup"; }, 90))
      << ward.ServeLog();
  Result loaded = ward.Run({"confirm", "m-1", "--by", "porter.lee", "--domain", domain});
  EXPECT_EQ(loaded.status, 0) << loaded.output;
  EXPECT_TRUE(Contains(loaded.output, "confirmed job m-1: to_dropoff")) << loaded.output;
  Result early = ward.Run({"confirm", "m-1", "--domain", domain});
  EXPECT_EQ(early.status, 2) << early.output;
  EXPECT_TRUE(Contains(early.output, "to_dropoff")) << early.output;
  ASSERT_TRUE(
      ward.WaitFor([&] { return ward.Jobs()["m-1"].value("state", "") == "at_dropoff"; }, 90))
      << ward.ServeLog();
  Result unloaded = ward.Run({"confirm", "m-1", "--by", "porter.lee", "--domain", domain});
  EXPECT_EQ(unloaded.status, 0) << unloaded.output;
  EXPECT_TRUE(Contains(unloaded.output, "confirmed job m-1: completed")) << unloaded.output;
  jobs = ward.Jobs();
  EXPECT_EQ(jobs["m-1"]["state"], "completed");
  EXPECT_EQ(jobs["m-1"]["last_actor"], "staff:porter.lee");
  ward.StopServe();
}

// The store when it cannot be written: new jobs are refused with the store's error, and the
// server keeps running (the robots are commanded as without jobs).
TEST(JobsE2e, AStoreThatCannotBeOpenedRefusesJobs) {
  JobWard ward("nostore", TestDomain(E2eSlot::kJobNoStore));
  ward.StartSim({"cart_1=cart@home_cart"});
  const fs::path missing = ward.store().parent_path() / "no_such_folder" / "jobs.sqlite";
  ward.StartServe({}, 0, missing);
  Result r = ward.Dispatch("material", "c_16", "c_20");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_TRUE(Contains(r.output, "rejected: job store '" + missing.string() + "'")) << r.output;
  EXPECT_TRUE(Contains(ward.ServeLog(), "event=store_failed")) << ward.ServeLog();
  ward.StopServe();
}

// A robot that goes offline where it is in the others' way: the server publishes an alarm
// (FleetAlarm, transient local: `alarms` joins late and sees it), staff say they moved the robot
// off the floor (`removed`), and the alarm is published again, closed, naming what ended it.
TEST(JobsE2e, ARobotDeadInTheWayRaisesAnAlarmThatTheRemovalCloses) {
  JobWard ward("alarm", TestDomain(E2eSlot::kJobAlarm));
  ward.StartSim({"cart_1=cart@home_cart"});
  ward.StartServe({}, 1);
  const std::string domain = std::to_string(ward.domain());
  Result none = ward.Run({"alarms", "--domain", domain});
  EXPECT_EQ(none.status, 0) << none.output;
  EXPECT_TRUE(Contains(none.output, "0 open alarms on domain " + domain)) << none.output;

  // The cart goes to c_16, in the main corridor's parking junction, and waits for "loaded".
  ASSERT_EQ(ward.Dispatch("material", "c_16", "c_20", {"--id", "a-1"}).status, 0);
  ASSERT_TRUE(
      ward.WaitFor([&] { return ward.Jobs()["a-1"].value("state", "") == "at_pickup"; }, 90))
      << ward.ServeLog();
  ward.StopSim();  // the cart goes silent there
  auto alarms = [&](bool all) {
    std::vector<std::string> args{"alarms", "--json", "--domain", domain};
    if (all) args.push_back("--all");
    const Result r = ward.Run(args);
    return r.status == 0 ? r.Json().at("alarms") : json::array();
  };
  ASSERT_TRUE(ward.WaitFor([&] { return alarms(false).size() == 1u; }, 30)) << ward.ServeLog();
  const json open = alarms(false)[0];
  EXPECT_EQ(open["robot"], "cart_1");
  EXPECT_TRUE(open["open"].get<bool>());
  const std::string what = open["what"];
  EXPECT_TRUE(Contains(what, "alarm: cart_1 offline at (16.")) << what;  // a settle offset
  EXPECT_TRUE(Contains(what, "in junction_main_parking_01")) << what;
  EXPECT_TRUE(Contains(what, "then confirm with `wardfleet removed cart_1`")) << what;
  // Nothing was aboard: the job went back to the queue, and there is no other cart to take it.
  EXPECT_EQ(ward.Jobs()["a-1"]["state"], "queued");

  Result removed = ward.Run({"removed", "cart_1", "--by", "nurse.kim", "--domain", domain});
  EXPECT_EQ(removed.status, 0) << removed.output;
  EXPECT_TRUE(Contains(removed.output, "robot cart_1 removed from the floor")) << removed.output;
  ASSERT_TRUE(ward.WaitFor([&] { return alarms(false).empty(); }, 10)) << ward.ServeLog();
  const json all = alarms(true);
  ASSERT_EQ(all.size(), 1u) << all.dump();
  EXPECT_FALSE(all[0]["open"].get<bool>());
  EXPECT_EQ(all[0]["id"], open["id"]);
  EXPECT_EQ(all[0]["closed_by"], "removed from the floor");
  Result text = ward.Run({"alarms", "--all", "--domain", domain});
  EXPECT_TRUE(Contains(text.output, "1 alarms on domain " + domain)) << text.output;
  EXPECT_TRUE(Contains(text.output, "closed")) << text.output;
  EXPECT_TRUE(Contains(ward.ServeLog(), "event=alarm robot=cart_1")) << ward.ServeLog();
  ward.StopServe();
}

// `wardfleet demo --jobs`: serve and sim as two processes, and the demo as the hospital system
// that sends the jobs and staff that confirm them. Seed 7's one job is a cart's: clean supply to
// bay_06. The summary has the fields outside checks read (issue 5, "Interfaces").
TEST(JobsE2e, DemoWithJobsCompletesThemAndSummarisesThem) {
  const fs::path out =
      fs::temp_directory_path() / ("wardfleet_demo_jobs_" + std::to_string(getpid()));
  fs::remove_all(out);
  const fs::path log = out.string() + ".log";
  ChildProcess demo(WARDFLEET_BINARY,
                    {"demo", "--robots", "2", "--jobs", "1", "--seed", "7", "--dwell", "2",
                     "--people", "0", "--duration", "300", "--json", "--domain",
                     std::to_string(TestDomain(E2eSlot::kJobDemo)), "--out", out.string()},
                    log);
  const std::optional<int> status = demo.Wait(380.0);
  const std::string output = ReadText(log);
  ASSERT_TRUE(status && WIFEXITED(*status) && WEXITSTATUS(*status) == 0) << output;
  json s;
  std::istringstream in(output);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] == '{') s = json::parse(line);
  }
  ASSERT_TRUE(s.is_object()) << output;
  for (const char* key :
       {"jobs_total", "jobs_completed", "jobs_failed", "jobs_unfinished", "jobs_lost", "deadlocks",
        "collisions", "completion_time_s", "waiting_time_s", "travel_time_s", "utilisation",
        "jobs_per_hour", "sim_time_s", "wall_time_s"}) {
    EXPECT_TRUE(s.contains(key)) << key << " missing: " << s.dump();
  }
  EXPECT_EQ(s["jobs_total"], 1);
  EXPECT_EQ(s["jobs_completed"], 1) << ReadText(out / "demo_serve.log");
  EXPECT_EQ(s["jobs_lost"], 0);
  EXPECT_EQ(s["collisions"], 0) << s["collision_events"];
  EXPECT_EQ(s["deadlocks"], 0);
  EXPECT_GT(s["completion_time_s"]["mean"].get<double>(), 0.0);
  EXPECT_EQ(s["utilisation"].size(), 2u);
  EXPECT_GT(s["utilisation"]["robot_2"].get<double>(), 0.0);  // the cart did it
  // It ends when the job is done, not at --duration.
  EXPECT_LT(s["sim_time_s"].get<double>(), 300.0);
  if (!::testing::Test::HasFailure()) {
    fs::remove_all(out);
    fs::remove(log);
  }
}

// issue 5's must-show: kill -9 of the server in the middle of a run and a restart on the same
// store. Every acknowledged job is still there, once, and completes; none is duplicated.
TEST(JobsE2e, KillNineMidRunAndRestartLosesNothing) {
  JobWard ward("kill9", TestDomain(E2eSlot::kJobKill9));
  ward.StartSim({"cart_1=cart@home_cart", "bed_1=bed@home_bed"});
  const std::vector<std::string> serve_args{"--auto-confirm", "3", "--recover-wait", "15"};
  ward.StartServe(serve_args, 2);

  // Two with ids of the client's, two whose ids the store assigns.
  std::vector<std::string> acked;
  auto dispatch = [&](const std::string& kind, const std::string& from, const std::string& to,
                      std::vector<std::string> extra) {
    extra.push_back("--json");
    const Result r = ward.Dispatch(kind, from, to, extra);
    ASSERT_EQ(r.status, 0) << r.output;
    const json j = r.Json();
    ASSERT_TRUE(j.at("accepted").get<bool>()) << r.output;
    acked.push_back(j.at("job_id").get<std::string>());
  };
  dispatch("material", "c_16", "c_20", {"--id", "k-m1", "--priority", "urgent"});
  dispatch("transfer", "c_35", "c_41", {"--id", "k-t1", "--priority", "urgent"});
  dispatch("material", "c_23", "c_27", {});
  dispatch("transfer", "c_45", "c_51", {});
  ASSERT_EQ(acked.size(), 4u);
  EXPECT_EQ(std::set<std::string>(acked.begin(), acked.end()).size(), 4u);

  // Mid-run: the first job done or its load aboard, the others not yet done.
  ASSERT_TRUE(ward.WaitFor(
      [&] {
        const auto jobs = ward.Jobs();
        const auto it = jobs.find("k-m1");
        return it != jobs.end() &&
               (it->second["state"] == "to_dropoff" || it->second["state"] == "completed");
      },
      120))
      << ward.ServeLog();
  std::map<std::string, json> before = ward.Jobs();
  ward.KillServe();
  int done_before = 0;
  for (const std::string& id : acked) done_before += before[id].value("state", "") == "completed";
  ASSERT_LT(done_before, 4) << "every job completed before the kill: not mid-run";

  // The restart: every unfinished job resumed with its robot, none new.
  ward.StartServe(serve_args, 2);
  EXPECT_TRUE(
      Contains(ward.ServeLog(), "event=jobs_recovered resumed=" + std::to_string(4 - done_before)))
      << ward.ServeLog();
  // A client retrying k-m1 after the restart gets the stored job, not a new one.
  const Result retry =
      ward.Dispatch("material", "c_16", "c_20", {"--id", "k-m1", "--priority", "urgent", "--json"});
  EXPECT_EQ(retry.status, 0) << retry.output;
  EXPECT_FALSE(retry.Json().value("created", true)) << retry.output;

  // Every job completes.
  auto all_completed = [&] {
    fleet::JobStore store(ward.store().string());
    for (const std::string& id : acked) {
      const std::optional<fleet::Job> job = store.Find(id);
      if (!job || job->state != fleet::JobState::kCompleted) return false;
    }
    return true;
  };
  const bool completed = ward.WaitFor(all_completed, 180);
  fleet::JobStore store(ward.store().string());
  EXPECT_EQ(store.Count(), 4) << "a job was duplicated or lost";
  for (const std::string& id : acked) {
    const std::optional<fleet::Job> job = store.Find(id);
    ASSERT_TRUE(job.has_value()) << id << " is lost";
    int submissions = 0;
    for (const fleet::Transition& t : job->history) submissions += !t.from.has_value();
    EXPECT_EQ(submissions, 1) << id;
    EXPECT_EQ(job->state, fleet::JobState::kCompleted)
        << id << " is " << fleet::ToString(job->state);
    // The robot that had it before the kill kept it.
    const std::string robot_before = before[id].value("robot", "");
    if (!robot_before.empty()) {
      EXPECT_EQ(job->robot_id, robot_before) << id;
    }
  }
  EXPECT_TRUE(completed) << ward.AllServeLogs();
  // The server's view after the restart: each job resumed there once, completed.
  const std::map<std::string, json> after = ward.Jobs();
  for (const std::string& id : acked) {
    if (before[id].value("state", "") == "completed") continue;
    ASSERT_EQ(after.count(id), 1u) << id;
    EXPECT_EQ(after.at(id)["state"], "completed") << id;
  }
  ward.StopServe();
}

// A new user's first hour (issue 15): `serve` and `sim` started by hand with their defaults (the
// built-in ward; sim's robots where ISNs see them), then the retried dispatch of docs/cli.md's
// example, a backup while the server runs, and the transfer carried out with staff confirming.
TEST(JobsE2e, ServeAndSimByHandWithDefaultsCompleteADispatchedTransfer) {
  const fs::path dir =
      fs::temp_directory_path() / ("wardfleet_by_hand_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  setenv("CYCLONEDDS_URI", proto::LoopbackConfig(10).c_str(), 1);
  const std::string domain = std::to_string(TestDomain(E2eSlot::kJobByHand));
  const fs::path store = dir / "jobs.sqlite";
  int commands = 0;
  const auto run = [&](const std::vector<std::string>& args) {
    return RunWardfleet(dir, ++commands, args);
  };
  const fs::path serve_log = dir / "serve.log";
  {
    ChildProcess serve(WARDFLEET_BINARY, {"serve", "--domain", domain, "--store", store.string()},
                       serve_log);
    ChildProcess sim(WARDFLEET_BINARY,
                     {"sim", "--domain", domain, "--robots", "2", "--people", "0"},
                     dir / "sim.log");
    const auto wait_for = [&](const std::function<bool()>& pred, double seconds) {
      const auto end = Clock::now() + std::chrono::duration<double>(seconds);
      while (!pred()) {
        if (Clock::now() > end || !serve.running()) return pred();
        std::this_thread::sleep_for(std::chrono::milliseconds(500));
      }
      return true;
    };
    // Both robots localised: status shows them "ok", not "offline" or "not-seen".
    ASSERT_TRUE(wait_for(
        [&] { return CountOccurrences(ReadText(serve_log), "event=job_robot ") >= 2; }, 90))
        << ReadText(serve_log) << ReadText(dir / "sim.log");
    const Result status = run({"status", "--domain", domain, "--json"});
    ASSERT_EQ(status.status, 0) << status.output;
    for (const json& r : status.Json().at("robots")) {
      EXPECT_EQ(r.at("localisation"), "localised") << r.dump();
    }
    EXPECT_FALSE(Contains(ReadText(serve_log), "event=not_localised")) << ReadText(serve_log);

    // docs/cli.md's example, sent twice: the second is a repeat, not a conflict.
    const std::vector<std::string> dispatch{
        "dispatch", "transfer",   "--from", "bay_03",   "--to", "radiology", "--id",
        "t-1",      "--deadline", "+45m",   "--domain", domain, "--timeout", "20"};
    const Result first = run(dispatch);
    ASSERT_EQ(first.status, 0) << first.output;
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    const Result again = run(dispatch);
    EXPECT_EQ(again.status, 0) << again.output;
    EXPECT_TRUE(Contains(again.output, "t-1")) << again.output;

    // A backup while the server runs holds every job acknowledged before it.
    const fs::path copy = dir / "backup.sqlite";
    const Result backup = run({"backup", copy.string(), "--store", store.string()});
    ASSERT_EQ(backup.status, 0) << backup.output;
    EXPECT_TRUE(Contains(backup.output, "backed up 1 jobs")) << backup.output;
    {
      const fleet::JobStore backed_up(copy.string());
      ASSERT_TRUE(backed_up.Find("t-1").has_value());
      EXPECT_EQ(backed_up.Find("t-1")->request.pickup, "bay_03");
    }
    // The backup never overwrites.
    EXPECT_EQ(run({"backup", copy.string(), "--store", store.string()}).status, 3);

    // Staff confirm each step the job waits on, until it is done.
    std::string state;
    const bool done = wait_for(
        [&] {
          const Result jobs = run({"jobs", "--json", "--domain", domain});
          if (jobs.status != 0) return false;
          const json all = jobs.Json();
          for (const json& j : all.at("jobs")) {
            if (j.at("id") != "t-1") continue;
            state = j.at("state").get<std::string>();
            if (state == "at_pickup" || state == "at_dropoff") {
              run({"confirm", "t-1", "--by", "nurse_a", "--domain", domain, "--timeout", "20"});
            }
          }
          return state == "completed" || state == "failed" || state == "cancelled";
        },
        300);
    EXPECT_TRUE(done) << "last state " << state << "\n" << ReadText(serve_log);
    EXPECT_EQ(state, "completed") << ReadText(serve_log);
    serve.Signal(SIGTERM);
    serve.Wait(15.0);
    sim.Signal(SIGTERM);
    sim.Wait(10.0);
  }
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace wardfleet::cli
