// End to end: `wardfleet serve` and `wardfleet sim` as separate processes on a DDS domain of their
// own over loopback (proto::LoopbackConfig in CYCLONEDDS_URI), judged from the simulator's ground
// truth (sim/truth.hpp), the server's stats file and its log. Real time: labelled e2e in ctest
// (left out of the sanitizer run, where the cycle cannot keep its period) and run serially.
//
// The robots start on places the ISNs see (server/demo_facility.hpp explains why the built-in
// ward's own parking places will not do) and are sent to places they reach head first.

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "test_domain.hpp"
#include "wardfleet/cli/child_process.hpp"
#include "wardfleet/cli/demo_facility.hpp"
#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/proto/dds.hpp"
#include "wardfleet/sim/truth.hpp"

namespace wardfleet::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

constexpr double kInf = std::numeric_limits<double>::infinity();

// Start and goal places, on the main corridor's centre line (y 17.45) and in the cross corridor
// (x 33), each under an ISN; goals face the way the robot arrives.
std::vector<ExtraPlace> TestPlaces() {
  return {
      {"e2e_w", "parking", 14.0, 17.45, 0.0},        {"e2e_e", "parking", 48.0, 17.45, 180.0},
      {"e2e_s", "parking", 33.0, 11.0, 90.0},        {"e2e_w_goal", "parking", 44.0, 17.45, 0.0},
      {"e2e_e_goal", "parking", 18.0, 17.45, 180.0}, {"e2e_s_goal", "parking", 52.0, 17.45, 0.0}};
}

// Where the robots start and stop, people do not walk (rooms; see ExtraRoom): the simulator's
// people give way to a robot for at most 5 s and then turn back (Person::WalkOn), and one standing
// at its start or goal would turn them back all the time. Between these
// stretches (x 20.5 to 42 of the main corridor, the side corridor, the rest of the cross
// corridor) they walk where the robots drive.
std::vector<ExtraRoom> TestAreas() {
  auto box = [](const char* name, double x0, double y0, double x1, double y1) {
    return ExtraRoom{name, {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}};
  };
  return {box("e2e_area_w", 10.0, 15.95, 20.5, 18.95), box("e2e_area_e", 42.0, 15.95, 55.0, 18.95),
          box("e2e_area_s", 31.8, 9.0, 34.2, 13.0)};
}

double Speed(const sim::TruthRobot& r) { return 0.5 * (r.v_f + r.v_r); }

using wardfleet::testing::E2eSlot;
using wardfleet::testing::TestDomain;

// How the ward's main corridor is used: one lane (the default ward's rule: the lifecycle reserves
// it for one direction at a time, so a robot meeting another head-on waits at its end), or two
// ways (robots pass each other there, as the MPC's traffic rules let them).
enum class MainCorridor { kOneLane, kTwoWay };

// One ward: a facility file, the DDS configuration, a server and a simulator.
class Ward {
 public:
  Ward(const std::string& name, std::uint32_t domain, int loss_per_mille = 0,
       MainCorridor corridor = MainCorridor::kOneLane)
      : dir_(fs::temp_directory_path() /
             ("wardfleet_e2e_" + name + "_" + std::to_string(getpid()))),
        domain_(domain) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    facility_file_ = dir_ / "facility.yaml";
    const std::vector<ExtraPlace> places = TestPlaces();
    const std::vector<ExtraRoom> rooms = TestAreas();
    std::string yaml = WithPlaces(map::DefaultFacilityYaml(), places, rooms);
    if (corridor == MainCorridor::kTwoWay) {
      const std::string one_lane = ", one_lane: true}";
      const std::size_t at = yaml.find(one_lane);
      EXPECT_NE(at, std::string::npos) << "the default ward has no one-lane corridor";
      if (at != std::string::npos) yaml.replace(at, one_lane.size(), "}");
    }
    std::ofstream(facility_file_) << yaml;
    facility_ = map::LoadFacility(facility_file_.string());
    // Children inherit it; this process's own participants (InjectingParticipant) read it too.
    setenv("CYCLONEDDS_URI", proto::LoopbackConfig(8, loss_per_mille).c_str(), 1);
  }
  ~Ward() {
    serve_.reset();
    sim_.reset();
  }

  const fs::path& dir() const { return dir_; }
  const map::Facility& facility() const { return facility_; }
  std::uint32_t domain() const { return domain_; }

  // Starts a server (the n-th of this ward) and waits until it serves.
  void StartServe(const std::vector<std::string>& goals) {
    ++serves_;
    std::vector<std::string> args{"serve",
                                  "--domain",
                                  std::to_string(domain_),
                                  "--facility",
                                  facility_file_.string(),
                                  "--stats",
                                  StatsPath().string()};
    for (const auto& g : goals) args.insert(args.end(), {"--goal", g});
    serve_.emplace(WARDFLEET_BINARY, args, ServeLogPath());
    const auto end = Clock::now() + std::chrono::seconds(90);
    while (CountOccurrences(ServeLog(), "event=serving") == 0) {
      ASSERT_TRUE(serve_->running()) << "serve ended: " << serve_->Describe() << "\n" << ServeLog();
      ASSERT_LT(Clock::now(), end) << "serve did not start\n" << ServeLog();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  void StartSim(const std::vector<std::string>& robots, int people,
                const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args{"sim",
                                  "--domain",
                                  std::to_string(domain_),
                                  "--facility",
                                  facility_file_.string(),
                                  "--people",
                                  std::to_string(people),
                                  "--seed",
                                  "3",
                                  "--truth",
                                  (dir_ / "truth.jsonl").string()};
    for (const auto& r : robots) args.insert(args.end(), {"--robot", r});
    args.insert(args.end(), extra.begin(), extra.end());
    sim_.emplace(WARDFLEET_BINARY, args, dir_ / "sim.log");
    // The truth's clock: t = 0 when its first line is written.
    const auto end = Clock::now() + std::chrono::seconds(30);
    while (Truth().empty()) {
      ASSERT_TRUE(sim_->running()) << "sim ended: " << sim_->Describe() << "\n"
                                   << ReadText(dir_ / "sim.log");
      ASSERT_LT(Clock::now(), end) << "no truth\n" << ReadText(dir_ / "sim.log");
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    sim_origin_ = Clock::now() - std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(Truth().back().t));
  }
  // Seconds on the truth's clock now.
  double SimTime() const {
    return std::chrono::duration<double>(Clock::now() - sim_origin_).count();
  }

  // The truth so far (complete lines only).
  std::vector<sim::TruthSample> Truth() const {
    std::vector<sim::TruthSample> out;
    std::ifstream f(dir_ / "truth.jsonl");
    std::string line;
    while (std::getline(f, line)) {
      if (f.eof()) break;  // possibly half written
      try {
        out.push_back(sim::ParseTruthLine(line, "truth"));
      } catch (const std::invalid_argument&) {
        break;
      }
    }
    return out;
  }

  // Waits (polling at 10 Hz) until pred() or `seconds` pass; returns pred().
  bool WaitFor(const std::function<bool()>& pred, double seconds) {
    const auto end = Clock::now() + std::chrono::duration<double>(seconds);
    while (!pred()) {
      if (Clock::now() > end) return false;
      if (serve_ && !serve_->running()) return pred();
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return true;
  }
  bool AllArrived(int robots) { return CountOccurrences(ServeLog(), "event=arrived") >= robots; }
  // Where the robots are (the truth's last sample), for failure messages.
  std::string Where() const {
    const auto truth = Truth();
    if (truth.empty()) return "no truth";
    std::ostringstream out;
    out << "at t " << truth.back().t << " s:";
    for (const auto& r : truth.back().robots) {
      out << " " << r.id << " " << sim::ToString(r.mode) << " (" << r.pose.x << ", " << r.pose.y
          << ", " << r.pose.heading * 180.0 / M_PI << " deg) v " << Speed(r) << ";";
    }
    return out.str();
  }

  ChildProcess& serve() { return *serve_; }
  // SIGTERM: the server brakes every robot, writes its stats and exits 0.
  void StopServe() {
    serve_->Signal(SIGTERM);
    serve_->Wait(15.0);
    EXPECT_TRUE(serve_->ok()) << serve_->Describe();
  }
  void StopSim() {
    sim_->Signal(SIGTERM);
    sim_->Wait(15.0);
    EXPECT_TRUE(sim_->ok()) << sim_->Describe();
  }
  json Stats() const {
    std::ifstream f(StatsPath());
    return json::parse(f);
  }
  fs::path ServeLogPath() const { return dir_ / ("serve_" + std::to_string(serves_) + ".log"); }
  std::string ServeLog() const { return ReadText(ServeLogPath()); }
  fs::path StatsPath() const { return dir_ / ("stats_" + std::to_string(serves_) + ".json"); }

 private:
  fs::path dir_;
  std::uint32_t domain_;
  fs::path facility_file_;
  map::Facility facility_;
  int serves_ = 0;
  std::optional<ChildProcess> serve_, sim_;
  Clock::time_point sim_origin_;
};

// The firmware's longest command gap per robot up to truth time `until`.
std::map<std::string, double> CommandGaps(const std::vector<sim::TruthSample>& truth,
                                          double until) {
  std::map<std::string, double> gap;
  for (const auto& s : truth) {
    if (s.t > until) break;
    for (const auto& r : s.robots) gap[r.id] = r.longest_command_gap;
  }
  return gap;
}

// The simulator's people give way to a robot in their way (docs/sim.md), but one may still come
// into contact with a robot from the side, or while a robot turns. A robot-person
// contact is the robot's when the robot was moving towards the person as the contact began: its
// velocity (from the truth samples 0.1 s before the contact) along the direction from its closest
// point to the person's exceeds 0.05 m/s. Robot to robot and robot to wall contacts always are the
// robots'. Returns the contacts that count, described.
std::vector<std::string> RobotCollisions(const std::vector<sim::TruthSample>& truth,
                                         const sim::TruthSummary& summary) {
  std::vector<std::string> out;
  for (const sim::CollisionEvent& c : summary.collisions) {
    double towards = kInf;
    if (c.kind == "robot_person") {
      const std::size_t person = std::stoul(c.b.substr(c.b.find(' ') + 1));
      // The samples 0.1 s and 0.05 s before the contact.
      std::size_t k = 0;
      while (k < truth.size() && truth[k].t < c.t - 1e-9) ++k;
      if (k >= 2) {
        const sim::TruthSample& a = truth[k - 2];
        const sim::TruthSample& b = truth[k - 1];
        for (std::size_t i = 0; i < b.robots.size() && i < a.robots.size(); ++i) {
          const auto& rb = b.robots[i];
          if (rb.id != c.a || a.robots[i].id != c.a || person >= b.people.size()) continue;
          const double dt = std::max(b.t - a.t, 1e-3);
          const controller::Vec2 v((rb.pose.x - a.robots[i].pose.x) / dt,
                                   (rb.pose.y - a.robots[i].pose.y) / dt);
          const controller::DistanceResult d = controller::Distance(
              controller::ConvexPolygon::Rectangle(rb.pose, rb.length, rb.width),
              controller::ConvexPolygon::Rectangle(
                  {b.people[person].x(), b.people[person].y(), 0.0}, 0.5, 0.5));
          towards = -v.dot(d.normal);  // normal: from the person towards the robot
        }
      }
      if (towards <= 0.05) continue;  // the person walked into it
    }
    out.push_back(c.kind + " " + c.a + " / " + c.b + " at " + std::to_string(c.t) + " s");
  }
  return out;
}

const std::vector<std::string> kCrossingRobots{"robot_1=bed@e2e_w", "robot_2=cart@e2e_e",
                                               "robot_3=cart@e2e_s"};
const std::vector<std::string> kCrossingGoals{"robot_1=e2e_w_goal", "robot_2=e2e_e_goal",
                                              "robot_3=e2e_s_goal"};

// 3 robots on crossing routes (a bed east and a cart west, head-on along the main corridor; a cart
// coming up the cross corridor and turning east into it across the westbound cart's way, then
// ahead of the bed), with `people` walking.
void RunCrossing(const std::string& name, E2eSlot slot, int people) {
  Ward ward(name, TestDomain(slot));
  ward.StartServe(kCrossingGoals);
  ward.StartSim(kCrossingRobots, people);
  // 360 s (the e2e tests' ctest timeout is 420 s, tests/CMakeLists.txt): the robots give way to
  // each other at the junction and slow down for people. With 2 people they took 49 to 177 s in
  // session 15's and earlier runs on this machine, and once more than 240 s in CI (session 14: the
  // bed and the westbound cart stood near the junction for about 100 s, each waiting on the
  // other and a person, until the stuck watch replanned the bed; in the 177 s run the bed gave
  // way backwards, replanned six times, until the stuck watch made the cart make way).
  const bool arrived = ward.WaitFor([&] { return ward.AllArrived(3); }, 360.0);
  const double stop_at = ward.SimTime();
  ward.StopServe();
  ward.StopSim();
  const auto truth = ward.Truth();
  const sim::TruthSummary summary = sim::SummariseTruth(truth, ward.facility());
  const json stats = ward.Stats();
  EXPECT_TRUE(arrived) << ward.ServeLog();
  EXPECT_EQ(stats["goals_reached"], 3);
  EXPECT_EQ(stats["goals_total"], 3);
  const std::vector<std::string> collisions = RobotCollisions(truth, summary);
  EXPECT_TRUE(collisions.empty()) << collisions.front();
  EXPECT_GT(summary.min_robot_robot_clearance, 0.2);
  for (const auto& [id, gap] : CommandGaps(truth, stop_at)) {
    EXPECT_LT(gap, 0.3) << id << ": a command gap long enough to trip the watchdog";
  }
  for (const auto& r : stats["robots"]) {
    EXPECT_GT(r["command_rate_hz"].get<double>(), 9.0) << r.dump();
    ASSERT_TRUE(r["delay_ms"].is_number()) << r.dump();
    EXPECT_LT(r["delay_ms"].get<double>(), 50.0) << r.dump();  // loopback: about a millisecond
  }
  // The fused pose agrees with the truth at the end (robots at rest).
  for (const auto& r : stats["robots"]) {
    for (const auto& tr : truth.back().robots) {
      if (tr.id != r["id"]) continue;
      ASSERT_TRUE(r["final_pose"].is_array()) << r.dump();
      EXPECT_NEAR(r["final_pose"][0].get<double>(), tr.pose.x, 0.1) << tr.id;
      EXPECT_NEAR(r["final_pose"][1].get<double>(), tr.pose.y, 0.1) << tr.id;
    }
  }
}

// Without people: all three arrive in about 75 s (session 7; they took 2 minutes, and sometimes
// did not arrive, before the docking, exact tracking and guard of issue 5).
TEST(E2E, ThreeRobotsOnCrossingRoutes) {
  RunCrossing("crossing_empty", E2eSlot::kCrossingEmpty, 0);
}

// With 2 people walking the corridors (they give way to robots, Person::WalkOn): 50 to 110 s. The
// robots keep CoordinatorSettings::robot_clearance from each other (0.17 m before it). Enabled
// again in session 8 after 6 passes of 6 with the guard's hold (0.3 s, ServeCoordinatorSettings),
// people who give way and the server's stuck watch (one run of the 6 made way once). Before, it
// failed with a person running into the back of a cart, a wall contact, a 0.42 s command gap
// (several replans in one cycle: one per cycle since), and robots standing for minutes in each
// other's way.
TEST(E2E, ThreeRobotsOnCrossingRoutesWithPeople) { RunCrossing("crossing", E2eSlot::kCrossing, 2); }

// The server is killed (SIGKILL, no goodbye): each robot's watchdog brakes within 0.4 s and it
// stops within its emergency braking distance; a new server takes over and the robots drive on.
// (Disabled in session 5: after the restart the bed dodged the oncoming cart into the parking_02
// alcove and stuck there. Passes since the docking and guard of session 6.)
//
// Both robots must drive when it is killed, head-on along the main corridor: two ways, so that
// neither waits for the other at its end (since the --goal robots are the lifecycle's, session
// 16, they would on the one-lane corridor).
TEST(E2E, ServerKilledRobotsBrakeThenResumeWithANewServer) {
  Ward ward("killed", TestDomain(E2eSlot::kKilled), 0, MainCorridor::kTwoWay);
  const std::vector<std::string> goals{"robot_1=e2e_w_goal", "robot_2=e2e_e_goal"};
  ward.StartServe(goals);
  ward.StartSim({"robot_1=bed@e2e_w", "robot_2=cart@e2e_e"}, 0);
  // Kill it while both robots drive, each 1.5 m or more from its start (x 14 and 48), and where
  // each will stop after its watchdog's braking is more than 1.2 m from every place: the new
  // server then finds them at no place (the server takes a place's heading within 1 m of it), so
  // that their headings are ambiguous (HeadingProbe). Without the second condition a run in the
  // clean-clone check killed the bed 0.4 m short of e2e_e_goal, and it was routed with that
  // place's heading, no probe.
  const std::map<std::string, double> braking{{"robot_1", 1.5}, {"robot_2", 2.0}};  // RobotParams
  ASSERT_TRUE(ward.WaitFor(
      [&] {
        const auto t = ward.Truth();
        if (t.empty()) return false;
        for (const auto& r : t.back().robots) {
          if (Speed(r) < 0.5 || std::abs(r.pose.x - (r.id == "robot_1" ? 14.0 : 48.0)) < 1.5) {
            return false;
          }
          const double stop = Speed(r) * Speed(r) / (2.0 * braking.at(r.id)) + Speed(r) * 0.4;
          const double sx = r.pose.x + stop * std::cos(r.pose.heading);
          const double sy = r.pose.y + stop * std::sin(r.pose.heading);
          for (const map::Place& p : ward.facility().places) {
            if (std::hypot(p.pose.x - sx, p.pose.y - sy) < 1.2) return false;
          }
        }
        return true;
      },
      40.0))
      << ward.ServeLog();
  const double killed_at = ward.SimTime();
  ward.serve().Signal(SIGKILL);
  ward.serve().Wait(5.0);
  std::this_thread::sleep_for(std::chrono::seconds(3));
  const auto truth = ward.Truth();
  const map::Facility& f = ward.facility();
  (void)f;
  std::map<std::string, double> decel{{"robot_1", 1.5}, {"robot_2", 2.0}};  // RobotParams
  for (const std::string id : {"robot_1", "robot_2"}) {
    std::optional<double> brake_t;
    double v0 = 0.0, travelled = 0.0;
    std::optional<controller::Pose2> last;
    bool stopped = false;
    for (const auto& s : truth) {
      if (s.t < killed_at - 0.2) continue;
      for (const auto& r : s.robots) {
        if (r.id != id) continue;
        if (!brake_t && r.mode == sim::Mode::kWatchdogBraking) {
          brake_t = s.t;
          v0 = std::max(r.v_f, r.v_r);
          last = r.pose;
        } else if (brake_t && !stopped) {
          travelled += std::hypot(r.pose.x - last->x, r.pose.y - last->y);
          last = r.pose;
          stopped = std::abs(r.v_f) < 1e-3 && std::abs(r.v_r) < 1e-3;
        }
      }
    }
    ASSERT_TRUE(brake_t.has_value()) << id << " never braked";
    // The last command came at most one period before the kill; the watchdog fires 0.3 s after
    // it; the truth is sampled at 20 Hz.
    EXPECT_LE(*brake_t - killed_at, 0.4 + 0.05) << id;
    EXPECT_TRUE(stopped) << id;
    const double braking_distance = v0 * v0 / (2.0 * decel[id]);
    EXPECT_LE(travelled, braking_distance + 0.05) << id << " from " << v0 << " m/s";
  }
  // A new server: it learns the robots from their RobotInfo (transient local), starts its seqs
  // above what they applied, and they drive on to their goals.
  ward.StartServe(goals);
  const double resumed_at = ward.SimTime();
  // 150 s: the new server builds its planners first (about 5 s here), and in a clean-clone run
  // under the full suite's load the cart took 67 s for its 29 m and the bed had not arrived after
  // 80 s although it drove (the checks below).
  const bool arrived = ward.WaitFor([&] { return ward.AllArrived(2); }, 150.0);
  ward.StopServe();
  ward.StopSim();
  EXPECT_TRUE(arrived) << ward.Where() << "\n" << ward.ServeLog();
  // Each found its heading by a probe before it was routed (the bed's had been the wrong one, by
  // chance, in a run before the probe: it turned in place the wrong way and stuck across the
  // corridor).
  const std::string log = ward.ServeLog();
  for (const std::string id : {"robot_1", "robot_2"}) {
    EXPECT_NE(log.find("event=heading_probe robot=" + id), std::string::npos) << id;
    EXPECT_NE(log.find("event=heading_found robot=" + id), std::string::npos) << id;
    EXPECT_LT(log.find("event=heading_found robot=" + id), log.find("event=goal robot=" + id));
  }
  const auto after = ward.Truth();
  std::map<std::string, bool> drove;
  for (const auto& s : after) {
    if (s.t < resumed_at) continue;
    for (const auto& r : s.robots) {
      if (r.mode == sim::Mode::kDriving && Speed(r) > 0.3) drove[r.id] = true;
    }
  }
  EXPECT_TRUE(drove["robot_1"]);
  EXPECT_TRUE(drove["robot_2"]);
  EXPECT_TRUE(RobotCollisions(after, sim::SummariseTruth(after, ward.facility())).empty());
}

// Two ISNs over the bed's route go silent: the server notices within about a second, reports the
// blind area, and the bed crosses it at the blind-area speed (0.3 m/s), faster elsewhere.
TEST(E2E, IsnSilentServerReportsTheBlindAreaAndSlowsRobotsThere) {
  Ward ward("isn_silent", TestDomain(E2eSlot::kIsnSilent));
  ward.StartServe({"robot_1=e2e_w_goal"});
  ward.StartSim({"robot_1=bed@e2e_w"}, 0,
                {"--silence-isn", "isn_05@1", "--silence-isn", "isn_06@1"});
  const bool arrived = ward.WaitFor([&] { return ward.AllArrived(1); }, 110.0);
  ward.StopServe();
  ward.StopSim();
  const std::string log = ward.ServeLog();
  EXPECT_TRUE(arrived) << log;
  EXPECT_NE(log.find("event=isn_silent isn=isn_05"), std::string::npos) << log;
  EXPECT_NE(log.find("event=isn_silent isn=isn_06"), std::string::npos) << log;
  EXPECT_NE(log.find("blind_area=[["), std::string::npos);
  EXPECT_NE(log.find("event=slowed robot=robot_1"), std::string::npos) << log;
  const json stats = ward.Stats();
  ASSERT_EQ(stats["isn_silences"].size(), 2u) << stats.dump();
  EXPECT_EQ(stats["isn_silences"][0]["isn"], "isn_05");
  EXPECT_GE(stats["isn_silences"][0]["blind_area"].size(), 4u);
  EXPECT_GT(stats["robots"][0]["slowed_cycles"].get<long>(), 0);
  // Where only the silent ISNs see (isn_04 ends at x 24.36, isn_07 begins at 28.53), with 0.2 m of
  // margin: at most the limit (and the controller's overshoot); past it, faster again.
  double max_blind = 0.0, max_after = 0.0;
  for (const auto& s : ward.Truth()) {
    for (const auto& r : s.robots) {
      if (r.pose.x > 24.6 && r.pose.x < 28.3) max_blind = std::max(max_blind, Speed(r));
      if (r.pose.x > 31.0) max_after = std::max(max_after, Speed(r));
    }
  }
  EXPECT_LE(max_blind, 0.3 + 0.05);
  EXPECT_GT(max_after, 0.6);
}

// 20 % of the packets every process sends are dropped (Cyclone's XmitLossiness): the robots keep
// moving, with no collision and no robot closer than 0.2 m to another.
// Session 7's failures: person 1, walking west at 1.3 m/s, ran into the back of the westbound cart
// braking for the oncoming bed (people give way since session 8); the cart from the cross corridor
// never moved (its RobotInfo was lost, the ISN clouds put its own returns into the map: unannounced
// robots' boxes are kept out of the clouds since); robot_2 touched a wall at 37 s with lost
// commands (the guard rolls a command forward for its 0.3 s validity since session 8, and keeps 5
// cm).
//
// The main corridor two ways: the robots meet and pass each other under the loss (on the one-lane
// corridor they would take it in turns, and two of them would stand for most of the minute).
TEST(E2E, TwentyPercentPacketLossRobotsKeepMovingSafely) {
  Ward ward("loss", TestDomain(E2eSlot::kLoss), 200, MainCorridor::kTwoWay);
  ward.StartServe(kCrossingGoals);
  ward.StartSim(kCrossingRobots, 2);
  ward.WaitFor([&] { return ward.AllArrived(3); }, 60.0);
  ward.StopServe();
  ward.StopSim();
  const auto truth = ward.Truth();
  const sim::TruthSummary summary = sim::SummariseTruth(truth, ward.facility());
  const std::vector<std::string> collisions = RobotCollisions(truth, summary);
  EXPECT_TRUE(collisions.empty()) << collisions.front();
  EXPECT_GT(summary.min_robot_robot_clearance, 0.2);
  for (const auto& r : summary.robots) EXPECT_GT(r.distance_driven, 5.0) << r.id;
  const json stats = ward.Stats();
  for (const auto& r : stats["robots"]) {
    // Reliable commands come again when lost: the stream stays near 10 Hz.
    EXPECT_GT(r["command_rate_hz"].get<double>(), 8.0) << r.dump();
  }
}

// Publishes, from this test process, what a broken or foreign participant might.
class Injector {
 public:
  explicit Injector(std::uint32_t domain)
      : participant_(domain),
        odometry_(participant_, proto::Topic::kRobotOdometry),
        detections_(participant_, proto::Topic::kIsnDetections),
        info_(participant_, proto::Topic::kRobotInfo) {}
  void Odometry(const std::string& robot, double v_f, double battery = 0.5) {
    wardfleet_msg_RobotOdometry m{};
    proto::SetId(m.robot_id, robot);
    m.stamp_ns = ++stamp_ * 20'000'000LL;
    m.v_f = v_f;
    m.mode = wardfleet_msg_MODE_DRIVING;
    m.battery = battery;
    odometry_.Write(m);
  }
  void Detection(const std::string& isn, double x, const std::string& robot = "") {
    proto::Sample<wardfleet_msg_IsnDetections> m(proto::Topic::kIsnDetections);
    proto::SetId(m->isn_id, isn);
    m->stamp_ns = ++stamp_ * 20'000'000LL;
    wardfleet_msg_Detection d{};
    d.object_class = robot.empty() ? wardfleet_msg_OBJECT_PERSON : wardfleet_msg_OBJECT_CART;
    d.x = x;
    d.y = 17.45;
    d.length = d.width = 0.5;
    d.cov_xx = d.cov_yy = 0.001;
    if (!robot.empty()) proto::SetId(d.robot_id, robot);
    const wardfleet_msg_Detection ds[] = {d};
    proto::AssignSequence(m->detections, std::span<const wardfleet_msg_Detection>(ds));
    detections_.Write(*m);
  }
  void Info(const std::string& robot, double width) {
    wardfleet_msg_RobotInfo m{};
    proto::SetId(m.robot_id, robot);
    m.kind = wardfleet_msg_ROBOT_CART;
    m.length = 1.2;
    m.width = width;
    m.l_f = m.l_r = 0.45;
    m.emergency_deceleration = 2.0;
    info_.Write(m);
  }

 private:
  proto::Participant participant_;
  proto::Writer<wardfleet_msg_RobotOdometry> odometry_;
  proto::Writer<wardfleet_msg_IsnDetections> detections_;
  proto::Writer<wardfleet_msg_RobotInfo> info_;
  long stamp_ = 1000;
};

// NaN, infinity and out-of-range fields, for a robot and an ISN the server knows and in a robot's
// announcement: each message is dropped, counted by type and field, and logged; the robots still
// reach their goals without collision.
//
// The main corridor two ways, as in the tests above whose subject is not the traffic: on the
// one-lane corridor the cart reached its goal in the junction before parking_01 first, and the bed
// coming the other way could not get past it (docs/lifecycle.md, "Limits").
TEST(E2E, InvalidMessagesAreDroppedCountedAndLoggedNothingElseDisturbed) {
  Ward ward("invalid", TestDomain(E2eSlot::kInvalid), 0, MainCorridor::kTwoWay);
  const std::vector<std::string> goals{"robot_1=e2e_w_goal", "robot_2=e2e_e_goal"};
  ward.StartServe(goals);
  ward.StartSim({"robot_1=bed@e2e_w", "robot_2=cart@e2e_e"}, 1);
  Injector inject(ward.domain());
  ASSERT_TRUE(
      ward.WaitFor([&] { return CountOccurrences(ward.ServeLog(), "event=goal ") >= 2; }, 30.0));
  for (int i = 0; i < 30; ++i) {  // 3 s at 10 Hz, while the robots drive
    inject.Odometry("robot_1", std::numeric_limits<double>::quiet_NaN());
    inject.Odometry("robot_2", 0.5, 7.0);  // battery out of [0, 1]
    inject.Detection("isn_03", kInf);
    inject.Info("robot_9", -1.0);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  // 150 s: the new server builds its planners first (about 5 s here), and in a clean-clone run
  // under the full suite's load the cart took 67 s for its 29 m and the bed had not arrived after
  // 80 s although it drove (the checks below).
  const bool arrived = ward.WaitFor([&] { return ward.AllArrived(2); }, 150.0);
  ward.StopServe();
  ward.StopSim();
  const json stats = ward.Stats();
  const std::string log = ward.ServeLog();
  EXPECT_TRUE(arrived) << log;
  const json& dropped = stats["dropped"];
  EXPECT_GE(dropped.value("RobotOdometry.v_f", 0), 1) << dropped.dump();
  EXPECT_GE(dropped.value("RobotOdometry.battery", 0), 1) << dropped.dump();
  EXPECT_GE(dropped.value("IsnDetections.detections[0].x", 0), 1) << dropped.dump();
  EXPECT_GE(dropped.value("RobotInfo.width", 0), 1) << dropped.dump();
  EXPECT_NE(log.find("event=dropped type=RobotOdometry sender=robot_1 field=v_f reason=\"is NaN\""),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("event=dropped type=IsnDetections sender=isn_03 field=detections[0].x"),
            std::string::npos);
  EXPECT_NE(log.find("event=dropped type=RobotInfo sender=robot_9 field=width"), std::string::npos);
  // Rate-limited: 30 bad messages a kind in 3 s, at most a few warnings each.
  EXPECT_LE(CountOccurrences(log, "field=v_f"), 5);
  ASSERT_EQ(stats["robots"].size(), 2u);  // robot_9 was never added
  for (const auto& r : stats["robots"]) EXPECT_EQ(r["localiser_restarts"], 0) << r.dump();
  const auto truth = ward.Truth();
  EXPECT_TRUE(RobotCollisions(truth, sim::SummariseTruth(truth, ward.facility())).empty());
}

// Odometry and a detection for a robot that never announced itself: ignored, counted, warned about
// (rate-limited); the fleet is not disturbed.
TEST(E2E, UnknownRobotIsIgnoredWithAWarning) {
  Ward ward("unknown", TestDomain(E2eSlot::kUnknown));
  ward.StartServe({"robot_1=e2e_w_goal"});
  ward.StartSim({"robot_1=bed@e2e_w"}, 0);
  Injector inject(ward.domain());
  ASSERT_TRUE(
      ward.WaitFor([&] { return CountOccurrences(ward.ServeLog(), "event=goal ") >= 1; }, 30.0));
  for (int i = 0; i < 20; ++i) {
    inject.Odometry("ghost_robot", 0.5);
    inject.Detection("isn_02", 15.0, "ghost_robot");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const bool arrived = ward.WaitFor([&] { return ward.AllArrived(1); }, 80.0);
  ward.StopServe();
  ward.StopSim();
  const json stats = ward.Stats();
  const std::string log = ward.ServeLog();
  EXPECT_TRUE(arrived) << log;
  EXPECT_GE(stats["unknown_robot_messages"].get<long>(), 20);
  EXPECT_NE(log.find("event=ignored type=RobotOdometry robot=ghost_robot"), std::string::npos)
      << log;
  EXPECT_NE(log.find("event=ignored type=Detection isn=isn_02 robot=ghost_robot"),
            std::string::npos)
      << log;
  EXPECT_LE(CountOccurrences(log, "robot=ghost_robot"), 10);  // rate-limited
  ASSERT_EQ(stats["robots"].size(), 1u);
  EXPECT_EQ(stats["robots"][0]["id"], "robot_1");
}

}  // namespace
}  // namespace wardfleet::cli
