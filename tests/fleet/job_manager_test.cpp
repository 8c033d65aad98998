// The robot lifecycle that carries out jobs (fleet::JobManager): each job's legs with the real
// coordinator, with robots "teleported" by their reports (the physics is the simulation's,
// tests/fleet/ward_simulation_test.cpp), so that what is tested here is the bookkeeping: who does
// which job, what the store holds after each step, and what staff are told.

#include "wardfleet/fleet/job_manager.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/planner/planner.hpp"

namespace wardfleet::fleet {
namespace {

const Actor kNurse{ActorKind::kStaff, "nurse.kim"};
const Actor kRequester{ActorKind::kRequester, "ward-3 EHR"};

std::string TempPath(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("wardfleet-jm-" + std::to_string(::getpid()) + "-" + name + ".sqlite");
  for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(p.string() + s);
  return p.string();
}

// Straight-line travel at 0.8 m/s: fast and deterministic (allocation's own tests cover the cost).
std::optional<double> StraightLine(const std::string&, const Pose2& from,
                                   const std::string& place) {
  const map::Place& p = map::RequirePlace(map::DefaultFacility(), place);
  return std::hypot(p.pose.x - from.x, p.pose.y - from.y) / 0.8;
}

class JobManagerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    planner::SeedOmpl(3);
    world_ = new map::WorldMap(map::DefaultFacility());
  }
  static void TearDownTestSuite() { delete world_; }

  void SetUp() override {
    path_ = TempPath(::testing::UnitTest::GetInstance()->current_test_info()->name());
    Open();
  }
  void TearDown() override {
    manager_.reset();
    store_.reset();
    coordinator_.reset();
    for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path_ + s);
  }

  // A fresh coordinator and manager on the store file (a restart when called again).
  void Open(JobManagerSettings settings = {}, CoordinatorSettings coordination = {}) {
    manager_.reset();
    store_.reset();
    coordinator_ = std::make_unique<Coordinator>(*world_, coordination);
    store_ = std::make_unique<JobStore>(path_);
    manager_ = std::make_unique<JobManager>(*facility_, *coordinator_, store_.get(), StraightLine,
                                            settings);
    manager_->AddRobot("bed_1", RobotModel::Bed(), "parking_01");
    manager_->AddRobot("bed_2", RobotModel::Bed(), "parking_02");
    manager_->AddRobot("cart_1", RobotModel::Cart(), "parking_03");
    poses_.clear();
    for (const auto& [id, r] : manager_->robots()) poses_[id] = r.pose;
  }

  // The default ward without its one-lane main corridor (corridor_main_east): the rules for
  // robots meeting in a wide corridor, which a facility without one-lane corridors has.
  void UseFreeMainCorridor() {
    static const map::Facility free = [] {
      map::Facility f = map::DefaultFacility();
      std::erase_if(f.zones, [](const map::Area& z) { return z.one_lane; });
      return f;
    }();
    facility_ = &free;
    Open();
  }

  // One cycle at time t: every robot (but `silent`) reports its pose, at rest; the coordinator
  // runs its cycle on the same states.
  void Cycle(double t, const std::vector<std::string>& silent = {}) {
    std::vector<RobotReport> reports;
    std::vector<RobotObservation> observations;
    for (const auto& [id, pose] : poses_) {
      if (std::find(silent.begin(), silent.end(), id) != silent.end()) continue;
      reports.push_back({id, pose, 0.0, soc_.count(id) ? soc_[id] : 1.0, faulty_.count(id) > 0});
      controller::State x;
      x << pose.x, pose.y, pose.heading, 0.0, 0.0;
      // The steering angles are inputs of the model (u = (a_f, a_r, delta_f, delta_r)): they
      // stay as last commanded (a dock's sideways leg steers first); the pose is the test's.
      controller::Input u = controller::Input::Zero();
      if (auto it = inputs_.find(id); it != inputs_.end()) {
        u[controller::kDeltaF] = it->second[controller::kDeltaF];
        u[controller::kDeltaR] = it->second[controller::kDeltaR];
      }
      observations.push_back({id, x, u});
    }
    manager_->Update(TimeAt(t), reports);
    coordinator_->BeginCycle(TimeAt(t), observations, {});
    for (std::size_t k = 0; k < coordinator_->num_solves(); ++k) coordinator_->SolveOne(k);
    for (const RobotCommand& c : coordinator_->EndCycle()) inputs_[c.id] = c.input;
  }

  // The robot is put at its destination; two cycles let the coordinator see it arrive and the
  // manager act on it.
  void Arrive(const std::string& robot, double& t) {
    const ManagedRobot& r = manager_->Robot(robot);
    ASSERT_FALSE(r.destination().empty()) << robot << " has no destination";
    poses_[robot] = map::DefaultFacility().FindPlace(r.destination())->pose;
    Cycle(t += 0.1);
    Cycle(t += 0.1);
  }

  JobRequest Transfer(const std::string& id, const std::string& from, const std::string& to) {
    JobRequest q;
    q.id = id;
    q.kind = JobKind::kPatientTransfer;
    q.requester = "ward-3 EHR";
    q.pickup = from;
    q.dropoff = to;
    return q;
  }

  JobRequest Material(const std::string& id, const std::string& from, const std::string& to) {
    JobRequest q = Transfer(id, from, to);
    q.kind = JobKind::kMaterial;
    return q;
  }

  const Job& JobOf(const std::string& id) { return manager_->jobs().at(id); }

  // cart_1 stands `dx` m east of clean_pickup_01, turned by `dheading` rad, and is given material
  // job `id` from there to bay_02; returns the time of the cycle that allocated it.
  double PickupForCart1Near(const std::string& id, double dx, double dheading) {
    Pose2 near = map::DefaultFacility().FindPlace("clean_pickup_01")->pose;
    near.x += dx;
    near.heading += dheading;
    poses_["cart_1"] = near;
    double t = 0.0;
    Cycle(t);
    manager_->Submit(Material(id, "clean_pickup_01", "bay_02"), TimeAt(t));
    Cycle(t += 0.1);
    return t;
  }

  // The pose `s` m along the robot's route as the manager follows it.
  static Pose2 Along(const ManagedRobot& r, double s) {
    for (std::size_t i = 0; i + 1 < r.route.size(); ++i) {
      if (s > r.route_s[i + 1]) continue;
      const double len = r.route_s[i + 1] - r.route_s[i];
      const double f = len > 1e-9 ? (s - r.route_s[i]) / len : 0.0;
      const Pose2& a = r.route[i];
      const Pose2& b = r.route[i + 1];
      return {a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), f < 0.5 ? a.heading : b.heading};
    }
    return r.route.back();
  }

  // A transfer t-N and a material job m-N, then their bed and cart put face to face 3 m apart on
  // the main corridor, where they stand (the test's robots do not move). Returns the bed (empty,
  // with a failure, when the jobs did not go to a bed and cart_1).
  std::string FaceOff(const std::string& n, double& t) {
    Cycle(t);
    manager_->Submit(Transfer("t-" + n, "bay_08", "bay_09"), TimeAt(t));
    manager_->Submit(Material("m-" + n, "clean_pickup_01", "bay_02"), TimeAt(t));
    Cycle(t += 0.1);
    const std::string bed = JobOf("t-" + n).robot_id;
    EXPECT_FALSE(bed.empty());
    EXPECT_EQ(JobOf("m-" + n).robot_id, "cart_1");
    if (bed.empty() || JobOf("m-" + n).robot_id != "cart_1") return {};
    poses_[bed] = {45.3, 17.45, 0.0};  // room_08's door 1.8 m ahead
    poses_["cart_1"] = {48.3, 17.45, M_PI};
    return bed;
  }

  // The robot's use of the narrow sections (the manager's traffic rules are SectionTraffic).
  const SectionTraffic::Use& Uses(const std::string& id) const {
    return dynamic_cast<const SectionTraffic&>(manager_->traffic()).use(id);
  }

  // The index of the robot's first chain that passes `section` (or a segment of it), or
  // chains.size() when none does.
  std::size_t ChainWith(const ManagedRobot& r, const std::string& section) const {
    const std::vector<SectionChain>& chains = Uses(r.id).chains;
    for (std::size_t k = 0; k < chains.size(); ++k) {
      for (const Passage& p : chains[k].passages) {
        if (p.section == section || p.section.rfind(section + "/", 0) == 0) return k;
      }
    }
    return chains.size();
  }

  // The holders of a section, or of any segment of a corridor cut into segments (NAME/k).
  std::vector<std::string> Holders(const std::string& section) {
    std::set<std::string> out;
    for (const NarrowSection& n : manager_->reservations().sections()) {
      if (n.name != section && n.corridor != section) continue;
      for (const std::string& id : manager_->reservations().Holders(n.name)) out.insert(id);
    }
    return {out.begin(), out.end()};
  }

  // A go-to robot standing idle where it was sent, in the main corridor 3.5 m ahead of a bed on
  // its way east: the bed's wait for the one-lane corridor (ParkIdleKeepers), or its progress
  // watch on a two-way one, has it park out of the way. Before, on the two-way corridor, the bed
  // "found no place to back off to" and replanned every 20 s behind a cart at its goal (e2e,
  // session 16).
  // Cycles (up to 60 s) until `robot` is found in the way of `other` and moves off: that event,
  // described; empty when it never was.
  std::string InTheWayOf(const std::string& robot, const std::string& other, double& t) {
    manager_->TakeEvents();
    for (int k = 0; k < 600; ++k) {
      Cycle(t += 0.1);
      for (const FleetEvent& e : manager_->TakeEvents()) {
        const auto* in_the_way = std::get_if<event::InTheWay>(&e.what);
        if (e.robot_id == robot && in_the_way != nullptr && in_the_way->other == other) {
          return Describe(e);
        }
      }
    }
    return "";
  }

  void IdleInTheWayParks(bool go_to_first = false) {
    manager_->AddGoToRobot("bot", RobotModel::Cart());
    poses_["bot"] = {29.5, 17.45, 0.0};
    double t = 0.0;
    Cycle(t);
    if (go_to_first) {
      // Sent there first (to the place nearest, which the test moves the robot to): it has a place
      // to go back to after making way.
      manager_->GoTo("bot", "lift_a", TimeAt(t));
      poses_["bot"] = map::DefaultFacility().FindPlace("lift_a")->pose;
      Cycle(t += 0.1);
      Cycle(t += 0.1);
      ASSERT_EQ(manager_->Robot("bot").leg(), Leg::kNone);
      poses_["bot"] = {29.5, 17.45, 0.0};  // (pushed there by staff, say)
    }
    manager_->Submit(Transfer("t-95", "bay_08", "bay_09"), TimeAt(t));
    Cycle(t += 0.1);
    const std::string bed = JobOf("t-95").robot_id;
    ASSERT_FALSE(bed.empty());
    poses_[bed] = {26.0, 17.45, 0.0};
    const std::string parked = InTheWayOf("bot", bed, t);
    ASSERT_FALSE(parked.empty()) << "the go-to robot was not moved out of the way";
    const ManagedRobot& bot = manager_->Robot("bot");
    if (parked.find("makes way") != std::string::npos) {
      // Straight off the bed's way (the two-way corridor has room to pull over), then back.
      EXPECT_EQ(bot.leg(), Leg::kBackOff) << parked;
      EXPECT_TRUE(bot.shunt() != nullptr) << parked;
    } else {
      EXPECT_EQ(bot.leg(), Leg::kHome) << parked;
      const map::Place* park = map::DefaultFacility().FindPlace(bot.destination());
      ASSERT_NE(park, nullptr);
      EXPECT_TRUE(park->kind == map::PlaceKind::kParking || park->kind == map::PlaceKind::kCharger);
    }
    EXPECT_EQ(manager_->Robot(bed).leg(), Leg::kToPickup);  // its job goes on
  }

  static map::WorldMap* world_;
  const map::Facility* facility_ = &map::DefaultFacility();  // the manager's
  std::string path_;
  std::unique_ptr<Coordinator> coordinator_;
  std::unique_ptr<JobStore> store_;
  std::unique_ptr<JobManager> manager_;
  std::map<std::string, Pose2> poses_;
  std::map<std::string, controller::Input> inputs_;  // each robot's last command
  std::map<std::string, double> soc_;
  std::set<std::string> faulty_;  // robots that report a fault
};
map::WorldMap* JobManagerTest::world_ = nullptr;

TEST_F(JobManagerTest, APatientTransferGoesThroughEveryStateWithWhoAndWhen) {
  double t = 0.0;
  Cycle(t);
  manager_->Submit(Transfer("t-1", "bay_03", "radiology"), TimeAt(t));
  Cycle(t += 0.1);
  ASSERT_EQ(JobOf("t-1").state, JobState::kToPickup);
  const std::string bed = JobOf("t-1").robot_id;
  EXPECT_TRUE(bed == "bed_1" || bed == "bed_2") << bed;  // never the cart
  EXPECT_EQ(manager_->Robot(bed).mode(), RobotMode::kWorking);
  EXPECT_EQ(manager_->Robot(bed).destination(), "bay_03");
  EXPECT_THROW(manager_->Confirm("t-1", kNurse, TimeAt(t)), std::invalid_argument);

  Arrive(bed, t);
  ASSERT_EQ(JobOf("t-1").state, JobState::kAtPickup);
  manager_->Confirm("t-1", kNurse, TimeAt(t += 30.0));
  EXPECT_EQ(JobOf("t-1").state, JobState::kToDropoff);
  EXPECT_EQ(manager_->Robot(bed).destination(), "radiology");
  // With the patient aboard the bed drives with the comfort limits: its reference never exceeds
  // their speed (0.6 m/s; empty it cruises at 1.39 m/s).
  EXPECT_TRUE(manager_->Robot(bed).comfort);
  const planner::Trajectory* ref = coordinator_->Reference(bed);
  ASSERT_NE(ref, nullptr);
  double fastest = 0.0;
  for (const auto& p : ref->points) fastest = std::max({fastest, std::abs(p.v_f), std::abs(p.v_r)});
  EXPECT_GT(fastest, 0.3);
  EXPECT_LE(fastest, 0.6 + 0.35 * 1.2 + 1e-6);  // C.G. at 0.6 m/s, a wheel faster in turns
  Arrive(bed, t);
  ASSERT_EQ(JobOf("t-1").state, JobState::kAtDropoff);
  manager_->Confirm("t-1", Actor{ActorKind::kStaff, "radiographer.li"}, TimeAt(t += 20.0));
  EXPECT_EQ(JobOf("t-1").state, JobState::kCompleted);
  EXPECT_FALSE(manager_->Robot(bed).comfort);
  // The robot is free and goes home.
  EXPECT_EQ(manager_->Robot(bed).mode(), RobotMode::kIdle);
  EXPECT_EQ(manager_->Robot(bed).leg(), Leg::kHome);
  EXPECT_EQ(manager_->Robot(bed).destination(), manager_->Robot(bed).home);

  // The stored history answers "who moved this patient when".
  const Job stored = *store_->Find("t-1");
  std::vector<JobState> states;
  for (const Transition& tr : stored.history) states.push_back(tr.to);
  EXPECT_EQ(states,
            (std::vector<JobState>{JobState::kQueued, JobState::kAssigned, JobState::kToPickup,
                                   JobState::kAtPickup, JobState::kToDropoff, JobState::kAtDropoff,
                                   JobState::kCompleted}));
  const Transition& aboard = stored.history[4];
  EXPECT_EQ(aboard.actor, kNurse);
  EXPECT_EQ(aboard.robot_id, bed);
  EXPECT_NE(aboard.cause.find("patient aboard"), std::string::npos) << aboard.cause;
  EXPECT_EQ(stored.history[6].actor.name, "radiographer.li");
}

// Which end of the bed leads with the patient aboard is the fleet's rule (patient_lead): feet
// first, the rear leads on the way to the drop-off; head first, the front.
TEST_F(JobManagerTest, WithThePatientAboardTheRuleSaysWhichEndLeads) {
  for (const Lead rule : {Lead::kRear, Lead::kFront}) {
    JobManagerSettings settings;
    settings.patient_lead = rule;
    CoordinatorSettings either;
    either.either_end_leads = true;
    Open(settings, either);
    double t = 0.0;
    Cycle(t);
    const std::string id = std::string("t-") + ToString(rule);
    manager_->Submit(Transfer(id, "bay_03", "radiology"), TimeAt(t));
    Cycle(t += 0.1);
    const std::string bed = JobOf(id).robot_id;
    Arrive(bed, t);
    manager_->Confirm(id, kNurse, TimeAt(t += 30.0));
    ASSERT_EQ(JobOf(id).state, JobState::kToDropoff);
    EXPECT_EQ(coordinator_->Robot(bed)->rear_leads, rule == Lead::kRear) << ToString(rule);
    Arrive(bed, t);
    manager_->Confirm(id, kNurse, TimeAt(t += 20.0));
    ASSERT_EQ(JobOf(id).state, JobState::kCompleted);
  }
}

TEST_F(JobManagerTest, DriveLimitsAreCheckedNamingTheField) {
  DriveLimits bad;
  bad.acceleration = 0.0;
  try {
    coordinator_->SetDriveLimits("bed_1", bad);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("DriveLimits.acceleration"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(coordinator_->SetDriveLimits("bed_9", DriveLimits{}), std::invalid_argument);
}

TEST_F(JobManagerTest, AConfirmationNobodyWaitsForNamesTheJobAndItsState) {
  double t = 0.0;
  Cycle(t);
  manager_->Submit(Transfer("t-2", "bay_04", "lift_a"), TimeAt(t));
  Cycle(t += 0.1);
  try {
    manager_->Confirm("t-2", kNurse, TimeAt(t));
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "job 't-2' is to_pickup: the robot is not at the pickup yet");
  }
  try {
    manager_->Confirm("t-99", kNurse, TimeAt(t));
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown job 't-99'");
  }
}

TEST_F(JobManagerTest, CancelledWithThePatientAboardTheBedTakesThemBack) {
  double t = 0.0;
  Cycle(t);
  manager_->Submit(Transfer("t-3", "bay_05", "radiology"), TimeAt(t));
  Cycle(t += 0.1);
  const std::string bed = JobOf("t-3").robot_id;
  Arrive(bed, t);
  manager_->Confirm("t-3", kNurse, TimeAt(t += 10.0));
  Cycle(t += 0.1);
  manager_->Cancel("t-3", kRequester, TimeAt(t += 5.0));
  EXPECT_EQ(JobOf("t-3").state, JobState::kCancelled);
  EXPECT_EQ(manager_->Robot(bed).leg(), Leg::kReturnLoad);
  EXPECT_EQ(manager_->Robot(bed).destination(), "bay_05");
  EXPECT_EQ(manager_->Robot(bed).mode(), RobotMode::kWorking);
  Arrive(bed, t);
  EXPECT_EQ(manager_->Robot(bed).leg(), Leg::kAtReturn);
  manager_->Confirm("t-3", kNurse, TimeAt(t += 10.0));  // the patient is back in the bay
  EXPECT_EQ(manager_->Robot(bed).mode(), RobotMode::kIdle);
  EXPECT_THROW(manager_->Cancel("t-3", kRequester, TimeAt(t)), std::invalid_argument);

  // Cancelled before anything is aboard: the robot is free at once.
  manager_->Submit(Transfer("t-4", "bay_06", "lift_b"), TimeAt(t));
  Cycle(t += 0.1);
  const std::string other = JobOf("t-4").robot_id;
  ASSERT_FALSE(other.empty());
  manager_->Cancel("t-4", kRequester, TimeAt(t += 1.0));
  EXPECT_EQ(manager_->Robot(other).mode(), RobotMode::kIdle);
  EXPECT_TRUE(manager_->Robot(other).job_id.empty());
}

TEST_F(JobManagerTest, ARobotThatGoesOfflineHasItsJobReassigned) {
  JobManagerSettings s;
  s.offline_timeout = 1.0;
  Open(s);
  double t = 0.0;
  Cycle(t);
  manager_->Submit(Transfer("t-5", "bay_07", "lift_a"), TimeAt(t));
  Cycle(t += 0.1);
  const std::string first = JobOf("t-5").robot_id;
  const std::string second = first == "bed_1" ? "bed_2" : "bed_1";
  for (int k = 0; k < 15; ++k) Cycle(t += 0.1, {first});
  EXPECT_EQ(manager_->Robot(first).mode(), RobotMode::kOffline);
  EXPECT_EQ(JobOf("t-5").state, JobState::kToPickup);
  EXPECT_EQ(JobOf("t-5").robot_id, second);
  const Job stored = *store_->Find("t-5");
  bool requeued = false;
  for (const Transition& tr : stored.history) {
    requeued = requeued || (tr.to == JobState::kQueued &&
                            tr.cause.find(first + " offline") != std::string::npos);
  }
  EXPECT_TRUE(requeued);
  // Back online: idle, and home.
  Cycle(t += 0.1);
  EXPECT_EQ(manager_->Robot(first).mode(), RobotMode::kIdle);
}

TEST_F(JobManagerTest, ARobotLostWithThePatientAboardRaisesAnAlarm) {
  JobManagerSettings s;
  s.offline_timeout = 1.0;
  Open(s);
  double t = 0.0;
  Cycle(t);
  manager_->Submit(Transfer("t-6", "bay_08", "lift_b"), TimeAt(t));
  Cycle(t += 0.1);
  const std::string bed = JobOf("t-6").robot_id;
  Arrive(bed, t);
  manager_->Confirm("t-6", kNurse, TimeAt(t += 5.0));
  manager_->TakeEvents();
  for (int k = 0; k < 15; ++k) Cycle(t += 0.1, {bed});
  EXPECT_EQ(JobOf("t-6").state, JobState::kFailed);
  EXPECT_NE(JobOf("t-6").failure_reason.find("with the patient aboard"), std::string::npos)
      << JobOf("t-6").failure_reason;
  bool alarm = false;
  for (const FleetEvent& e : manager_->TakeEvents())
    alarm = alarm || (e.alarm && e.job_id == "t-6");
  EXPECT_TRUE(alarm);
}

TEST_F(JobManagerTest, ARestartResumesEveryAcknowledgedJobWithoutDuplicates) {
  double t = 0.0;
  Cycle(t);
  manager_->Submit(Transfer("t-7", "bay_09", "lift_a"), TimeAt(t));
  Cycle(t += 0.1);
  const std::string bed = JobOf("t-7").robot_id;
  Arrive(bed, t);
  manager_->Confirm("t-7", kNurse, TimeAt(t += 5.0));  // to_dropoff, the patient aboard
  JobRequest material;
  material.id = "m-1";
  material.kind = JobKind::kMaterial;
  material.requester = "supply desk";
  material.pickup = "clean_pickup_01";
  material.dropoff = "bay_02";
  material.earliest_start = TimeAt(t + 3600.0);  // stays queued
  manager_->Submit(material, TimeAt(t));
  const Pose2 where = poses_[bed];

  // The server dies here; a new one opens the same store.
  Open();
  poses_[bed] = where;
  EXPECT_EQ(manager_->Recover(TimeAt(t += 10.0)), 2);
  EXPECT_EQ(JobOf("t-7").state, JobState::kToDropoff);
  EXPECT_EQ(JobOf("t-7").robot_id, bed);
  EXPECT_EQ(manager_->Robot(bed).leg(), Leg::kToDropoff);
  EXPECT_EQ(manager_->Robot(bed).destination(), "lift_a");
  EXPECT_EQ(JobOf("m-1").state, JobState::kQueued);
  // A client retrying its request gets the original answer, not a second job.
  const JobStore::SubmitResult again = manager_->Submit(material, TimeAt(t));
  EXPECT_FALSE(again.created);
  EXPECT_EQ(store_->Count(), 2);
  Cycle(t += 0.1);
  Arrive(bed, t);
  manager_->Confirm("t-7", kNurse, TimeAt(t += 5.0));
  EXPECT_EQ(JobOf("t-7").state, JobState::kCompleted);
}

TEST_F(JobManagerTest, BadRequestsAreRefusedWithWhatIsWrong) {
  const double t = 100.0;
  Cycle(t);
  auto message = [&](const JobRequest& q) {
    try {
      manager_->Submit(q, TimeAt(t));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message(Transfer("b-1", "bay_99", "lift_a")).find("unknown place 'bay_99'"),
            std::string::npos);
  JobRequest late = Transfer("b-2", "bay_01", "lift_a");
  late.deadline = TimeAt(50.0);
  EXPECT_NE(message(late).find("has already passed"), std::string::npos) << message(late);
  manager_->Submit(Transfer("b-3", "bay_01", "lift_a"), TimeAt(t));
  EXPECT_NE(message(Transfer("b-3", "bay_02", "lift_a")).find("different content"),
            std::string::npos);
  EXPECT_EQ(store_->Count(), 1);  // nothing refused was stored
}

TEST_F(JobManagerTest, ALowBatteryRobotChargesAndIsNotGivenAJobItCannotFinish) {
  double t = 0.0;
  soc_["bed_1"] = 0.16;  // above the reserve, below the charge threshold
  soc_["bed_2"] = 1.0;
  Cycle(t);
  EXPECT_EQ(manager_->Robot("bed_1").mode(), RobotMode::kCharging);
  EXPECT_EQ(manager_->Robot("bed_1").leg(), Leg::kToCharger);
  manager_->Submit(Transfer("t-8", "bay_01", "radiology"), TimeAt(t));
  Cycle(t += 0.1);
  EXPECT_EQ(JobOf("t-8").robot_id, "bed_2");
  Arrive("bed_1", t);
  EXPECT_EQ(manager_->Robot("bed_1").leg(), Leg::kCharge);
  soc_["bed_1"] = 0.95;
  Cycle(t += 0.1);
  EXPECT_EQ(manager_->Robot("bed_1").mode(), RobotMode::kIdle);
  EXPECT_EQ(manager_->Robot("bed_1").leg(), Leg::kHome);
}

TEST_F(JobManagerTest, PauseResumeAndEmergencyStop) {
  double t = 0.0;
  Cycle(t);
  manager_->Submit(Transfer("t-9", "bay_10", "lift_a"), TimeAt(t));
  Cycle(t += 0.1);
  const std::string bed = JobOf("t-9").robot_id;
  manager_->Pause(bed, TimeAt(t));
  EXPECT_EQ(manager_->Robot(bed).mode(), RobotMode::kPaused);
  EXPECT_EQ(coordinator_->Robot(bed)->activity, Activity::kIdle);
  manager_->Resume(bed, TimeAt(t += 1.0));
  EXPECT_EQ(manager_->Robot(bed).mode(), RobotMode::kWorking);
  EXPECT_EQ(manager_->Robot(bed).destination(), "bay_10");
  EXPECT_NE(coordinator_->Robot(bed)->activity, Activity::kIdle);  // driving (or turning) again

  const std::vector<std::string> stopped = manager_->EmergencyStop("", TimeAt(t));
  EXPECT_EQ(stopped.size(), 3u);
  for (const auto& [id, r] : manager_->robots()) EXPECT_EQ(r.mode(), RobotMode::kPaused) << id;
  EXPECT_EQ(manager_->ReleaseEmergency(TimeAt(t += 1.0)).size(), 3u);
  EXPECT_EQ(manager_->Robot(bed).mode(), RobotMode::kWorking);
  try {
    manager_->EmergencyStop("room_99", TimeAt(t));
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown room or zone 'room_99'"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(manager_->Pause("bed_9", TimeAt(t)), std::invalid_argument);
}

TEST_F(JobManagerTest, TwoJobsForOneBayDoNotSendTwoRobotsThere) {
  double t = 0.0;
  Cycle(t);
  manager_->Submit(Transfer("t-10", "bay_11", "lift_a"), TimeAt(t));
  manager_->Submit(Transfer("t-11", "bay_11", "lift_b"), TimeAt(t));
  Cycle(t += 0.1);
  int going = 0;
  for (const auto& [id, r] : manager_->robots()) going += r.destination() == "bay_11" ? 1 : 0;
  EXPECT_EQ(going, 1);
  EXPECT_EQ(JobOf("t-11").state, JobState::kQueued);
}

TEST_F(JobManagerTest, TheSectionLookaheadIsCheckedNamingTheField) {
  JobManagerSettings s;
  s.section_use.lookahead = 0.0;
  try {
    Open(s);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SectionUseSettings.lookahead"), std::string::npos)
        << e.what();
  }
  // Too short for a 2.6 m bed to stop at its wait pose (1.3 + 0.6 + 1 m = 2.9 m).
  s.section_use.lookahead = 2.5;
  try {
    Open(s);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SectionUseSettings.lookahead"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("bed_1"), std::string::npos) << e.what();
  }
}

// Each deadlock and section-use setting is checked, the message naming the settings and the field.
TEST(JobManagerSettingsTest, DeadlockAndSectionUseSettingsAreCheckedNamingTheField) {
  auto message = [](const JobManagerSettings& s) {
    try {
      s.Validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("valid");
  };
  EXPECT_EQ(message(JobManagerSettings{}), "valid");
  JobManagerSettings s;
  s.deadlock.stuck_time = 0.0;
  EXPECT_EQ(message(s),
            "DeadlockSettings.stuck_time = 0 is out of range: expected a positive, finite value");
  s = {};
  s.deadlock.shunt_wait = std::numeric_limits<double>::infinity();
  EXPECT_EQ(message(s),
            "DeadlockSettings.shunt_wait = inf is out of range: expected a positive, finite value");
  s = {};
  s.deadlock.shunt_lengths = {1.0, 0.5};
  EXPECT_EQ(message(s),
            "DeadlockSettings.shunt_lengths[1] = 0.5 is out of range: expected more than "
            "shunt_lengths[0] = 1");
  s = {};
  s.deadlock.back_out_lengths.clear();
  EXPECT_EQ(message(s), "DeadlockSettings.back_out_lengths is empty: expected one length or more");
  s = {};
  s.deadlock.sidestep_lengths = {-0.3, 0.5};
  EXPECT_EQ(message(s),
            "DeadlockSettings.sidestep_lengths[0] = -0.3 is out of range: expected a positive, "
            "finite value");
  s = {};
  s.section_use.mouth_depth = -1.0;
  EXPECT_EQ(
      message(s),
      "SectionUseSettings.mouth_depth = -1 is out of range: expected a positive, finite value");
  s = {};
  s.section_use.wait_offsets = {0.0, std::nan("")};
  EXPECT_EQ(message(s),
            "SectionUseSettings.wait_offsets[1] = nan is out of range: expected [-10, 10]");
  s = {};
  s.section_use.wait_offsets.clear();
  EXPECT_EQ(message(s), "SectionUseSettings.wait_offsets is empty: expected one or more");
  s = {};
  s.standing_at = 0.0;
  EXPECT_EQ(
      message(s),
      "JobManagerSettings.standing_at = 0 is out of range: expected a positive, finite value");
}

// The soiled utility room's door: a bed sent to a pickup inside the room from the main corridor
// does not hold the door (nor the corridors before it) while it is more than section_use.lookahead
// from them, so the cart standing in the room by the door gets it and leaves first; the bed asks
// only when it comes near and then waits for the cart.
TEST_F(JobManagerTest, ARobotFarFromADoorDoesNotHoldItSoOneBesideTheDoorGoesFirst) {
  UseFreeMainCorridor();
  double t = 0.0;
  const Pose2 dropoff = map::DefaultFacility().FindPlace("soiled_dropoff_01")->pose;
  poses_["cart_1"] = {dropoff.x, dropoff.y - 0.5, dropoff.heading};
  Cycle(t);
  manager_->Submit(Transfer("t-20", "soiled_dropoff_02", "bay_12"), TimeAt(t));
  Cycle(t += 0.1);
  const std::string bed = JobOf("t-20").robot_id;
  ASSERT_FALSE(bed.empty());
  // (Its route begins with the main corridor's parking junctions, in front of its alcove: it holds
  // those at once.)
  const std::size_t door_chain = ChainWith(manager_->Robot(bed), "soiled_utility_door");
  {
    const ManagedRobot& b = manager_->Robot(bed);
    ASSERT_LT(door_chain, Uses(b.id).chains.size());
    EXPECT_GT(Uses(b.id).chains[door_chain].entry_s, manager_->settings().section_use.lookahead);
    for (const Passage& p : manager_->reservations().Claimed(bed)) {
      EXPECT_NE(p.section, "soiled_utility_door");  // not the door's chain yet
    }
    EXPECT_FALSE(Uses(b.id).waiting);
  }
  // The cart is loaded where it stands and leaves through the door: granted at once.
  manager_->Submit(Material("m-1", "soiled_dropoff_01", "bay_17"), TimeAt(t));
  Cycle(t += 0.1);
  ASSERT_EQ(JobOf("m-1").robot_id, "cart_1");
  Arrive("cart_1", t);
  // The 0.5 m leg is seen arrived a cycle later than Arrive allows for.
  for (int k = 0; k < 5 && JobOf("m-1").state != JobState::kAtPickup; ++k) Cycle(t += 0.1);
  ASSERT_EQ(JobOf("m-1").state, JobState::kAtPickup);
  manager_->Confirm("m-1", kNurse, TimeAt(t));
  Cycle(t += 0.1);
  EXPECT_EQ(Holders("soiled_utility_door"), std::vector<std::string>{"cart_1"});
  EXPECT_FALSE(Uses("cart_1").waiting);
  // The bed comes within section_use.lookahead of its chain: it asks, and waits for the cart,
  // before the chain's entry and holding nothing.
  const double entry = Uses(bed).chains[door_chain].entry_s;
  poses_[bed] = Along(manager_->Robot(bed), entry - 5.0);
  Cycle(t += 0.1);
  Cycle(t += 0.1);
  EXPECT_TRUE(Uses(bed).waiting);
  EXPECT_EQ(manager_->reservations().BlockedBy(bed), "cart_1");
  EXPECT_FALSE(manager_->reservations().Granted(bed));
  EXPECT_EQ(Holders("soiled_utility_door"), std::vector<std::string>{"cart_1"});
}

// Out of room_06 and along the 3 m main corridor into room_10: two chains (each door), reserved
// one after the other, never both at once (the doors of rooms 01 to 03 are in the junctions at the
// corridor's west end: their routes have more sections).
TEST_F(JobManagerTest, TwoChainsOnOneRouteAreReservedOneAfterTheOther) {
  UseFreeMainCorridor();
  double t = 0.0;
  Cycle(t);
  manager_->Submit(Transfer("t-21", "bay_06", "bay_10"), TimeAt(t));
  Cycle(t += 0.1);
  const std::string bed = JobOf("t-21").robot_id;
  ASSERT_FALSE(bed.empty());
  Arrive(bed, t);
  manager_->Confirm("t-21", kNurse, TimeAt(t));
  const ManagedRobot& b = manager_->Robot(bed);
  ASSERT_EQ(Uses(b.id).chains.size(), 2u);
  ASSERT_EQ(Uses(b.id).chains[0].passages.size(), 1u);
  ASSERT_EQ(Uses(b.id).chains[1].passages.size(), 1u);
  EXPECT_EQ(Uses(b.id).chains[0].passages[0].section, "room_06_door");
  EXPECT_EQ(Uses(b.id).chains[1].passages[0].section, "room_10_door");
  EXPECT_EQ(Holders("room_06_door"), std::vector<std::string>{bed});
  EXPECT_TRUE(Holders("room_10_door").empty());
  const Passage first = Uses(b.id).chains[0].passages[0];
  const double second_entry = Uses(b.id).chains[1].entry_s;
  // Through the door, then out along the corridor: the first door is released, and the second,
  // still far ahead, is not asked for yet.
  poses_[bed] = Along(b, 0.5 * (first.entry_s + first.exit_s));
  Cycle(t += 0.1);
  EXPECT_EQ(Holders("room_06_door"), std::vector<std::string>{bed});
  EXPECT_TRUE(Holders("room_10_door").empty());
  poses_[bed] = {42.0, 17.45, 0.0};  // the main corridor, 5 m east of room_06_door
  Cycle(t += 0.1);
  Cycle(t += 0.1);
  EXPECT_TRUE(Holders("room_06_door").empty());
  EXPECT_TRUE(Holders("room_10_door").empty());
  EXPECT_TRUE(manager_->reservations().Claimed(bed).empty());
  EXPECT_FALSE(Uses(bed).waiting);
  // Within section_use.lookahead of the second door: it holds that one alone.
  poses_[bed] = {map::DefaultFacility().FindPlace("bay_10")->pose.x - 5.0, 17.45, 0.0};
  Cycle(t += 0.1);
  Cycle(t += 0.1);
  EXPECT_EQ(Holders("room_10_door"), std::vector<std::string>{bed});
  EXPECT_TRUE(Holders("room_06_door").empty());
  EXPECT_FALSE(Uses(bed).waiting);
  EXPECT_GT(second_entry, first.exit_s + 15.0);
}

// A bed standing in the side corridor when its leg starts is inside its first chain: it is granted
// the whole chain at once (the corridor and the door of the room it goes to, 6 m ahead, beyond a
// section_use.lookahead of 3 m), ranked ahead of every waiting robot.
TEST_F(JobManagerTest, ARobotInsideASectionWhenItsLegStartsGetsItsChainAtOnce) {
  JobManagerSettings s;
  s.section_use.lookahead = 3.0;
  Open(s);
  poses_["bed_1"] = {20.0, 7.25, 0.0};
  double t = 0.0;
  Cycle(t);
  manager_->Submit(Transfer("t-22", "bay_14", "lift_b"), TimeAt(t));
  Cycle(t += 0.1);
  ASSERT_EQ(JobOf("t-22").robot_id, "bed_1");
  const ManagedRobot& b = manager_->Robot("bed_1");
  ASSERT_FALSE(Uses(b.id).chains.empty());
  EXPECT_NEAR(Uses(b.id).chains[0].entry_s, 0.0, 1e-9);
  EXPECT_FALSE(Uses(b.id).waiting);
  EXPECT_TRUE(manager_->reservations().Granted("bed_1"));
  EXPECT_EQ(Holders("corridor_side"), std::vector<std::string>{"bed_1"});
  EXPECT_EQ(Holders("room_14_door"), std::vector<std::string>{"bed_1"});
  EXPECT_LT(Uses(b.id).rank, -1e100);  // inside: ahead of every waiting robot
}

// A bed coming along the main corridor for the middle cross corridor, which a cart coming up it
// holds, waits with its footprint clear of the cross corridor's mouth (the corridor counted 1.5 m
// longer, into the main corridor): not at the corner where the cart turns out (30 jobs, seed 1).
TEST_F(JobManagerTest, ARobotRefusedACorridorWaitsClearOfItsMouth) {
  UseFreeMainCorridor();
  poses_["cart_1"] = {33.0, 12.0, M_PI / 2};  // inside the middle cross corridor, facing north
  double t = 0.0;
  Cycle(t);
  manager_->Submit(Material("m-30", "bay_05", "bay_06"), TimeAt(t));
  Cycle(t += 0.1);
  ASSERT_EQ(JobOf("m-30").robot_id, "cart_1");
  EXPECT_EQ(Holders("corridor_cross_middle"), std::vector<std::string>{"cart_1"});
  manager_->Submit(Transfer("t-30", "bay_16", "bay_14"), TimeAt(t));
  Cycle(t += 0.1);
  const std::string bed = JobOf("t-30").robot_id;
  ASSERT_FALSE(bed.empty());
  const ManagedRobot& b = manager_->Robot(bed);
  // (Its route from its alcove begins with the main corridor's parking junctions.)
  const std::size_t cross = ChainWith(b, "corridor_cross_middle");
  ASSERT_LT(cross, Uses(b.id).chains.size());
  ASSERT_EQ(Uses(b.id).chains[cross].passages.front().section,
            "corridor_cross_middle/3");  // north end
  poses_[bed] = Along(b, Uses(b.id).chains[cross].entry_s - 6.0);
  Cycle(t += 0.1);
  Cycle(t += 0.1);
  ASSERT_TRUE(Uses(bed).waiting);
  const std::optional<RobotView> view = coordinator_->Robot(bed);
  ASSERT_TRUE(view && view->goal);
  const controller::ConvexPolygon footprint =
      controller::ConvexPolygon::Rectangle(*view->goal, 2.6, 1.0);
  const std::vector<controller::Vec2> mouth{
      {31.8, 8.45}, {34.2, 8.45}, {34.2, 17.45}, {31.8, 17.45}};
  const controller::DistanceResult d =
      controller::Distance(footprint, controller::ConvexPolygon::FromVertices(mouth));
  EXPECT_FALSE(d.overlap) << view->goal->x << ", " << view->goal->y;
  EXPECT_GE(d.distance, 0.1 - 1e-6) << view->goal->x << ", " << view->goal->y;
  EXPECT_LT(view->goal->x, 31.8);  // it came from the west: it waits west of the mouth
}

// Two robots face each other 3 m apart on the main corridor and do not move (the test's robots
// stand where they are put): after stuck_time the one that yields makes way by a straight move
// along its own axis, away from the other, with no turn; it waits at its end until the other has
// moved on, then resumes its leg.
TEST_F(JobManagerTest, AStuckRobotMakesWayByAStraightMoveThenResumes) {
  UseFreeMainCorridor();
  double t = 0.0;
  const std::string bed = FaceOff("40", t);
  ASSERT_FALSE(bed.empty());
  manager_->TakeEvents();
  std::string yielder, other;
  for (int k = 0; k < 300 && yielder.empty(); ++k) {
    Cycle(t += 0.1);
    for (const FleetEvent& e : manager_->TakeEvents()) {
      const auto* makes_way = std::get_if<event::MakesWay>(&e.what);
      if (makes_way == nullptr) continue;
      yielder = e.robot_id;
      other = yielder == bed ? "cart_1" : bed;
      EXPECT_EQ(makes_way->other, other) << Describe(e);
    }
  }
  ASSERT_FALSE(yielder.empty()) << "nobody made way";
  const ManagedRobot& y = manager_->Robot(yielder);
  EXPECT_EQ(y.leg(), Leg::kBackOff);
  ASSERT_TRUE(y.shunt() != nullptr);
  const Pose2 from = poses_[yielder];
  const std::optional<RobotView> view = coordinator_->Robot(yielder);
  ASSERT_TRUE(view && view->goal);
  // Straight, with the same heading: sideways by 0.3 to 1.2 m (the bed turns into room_08's door
  // 1.8 m ahead of it: the cart pulls off its way, or the bed off the cart's), or along its own
  // axis by 1 to 3 m; either way where it ends its footprint is off the other's next metres.
  const double dx = view->goal->x - from.x, dy = view->goal->y - from.y;
  const double along = dx * std::cos(from.heading) + dy * std::sin(from.heading);
  const double across = -dx * std::sin(from.heading) + dy * std::cos(from.heading);
  EXPECT_NEAR(view->goal->heading, from.heading, 1e-9);
  if (std::abs(across) > 1e-6) {
    EXPECT_NEAR(along, 0.0, 1e-6);
    EXPECT_GE(std::abs(across), 0.3 - 1e-9);
    EXPECT_LE(std::abs(across), 1.2 + 1e-9);
  } else {
    EXPECT_GE(std::abs(along), 1.0 - 1e-9);
    EXPECT_LE(std::abs(along), 3.0 + 1e-9);
  }
  const ManagedRobot& o_robot = manager_->Robot(other);
  ASSERT_GE(o_robot.route.size(), 2u);
  const controller::ConvexPolygon end =
      controller::ConvexPolygon::Rectangle(*view->goal, y.length, y.width);
  for (std::size_t i = 0; i < o_robot.route.size(); ++i) {
    const double s = o_robot.route_s[i];
    if (s < o_robot.route_progress || s > o_robot.route_progress + 4.0) continue;
    const controller::ConvexPolygon theirs =
        controller::ConvexPolygon::Rectangle(o_robot.route[i], o_robot.length, o_robot.width);
    EXPECT_FALSE(controller::Distance(end, theirs).overlap) << "at " << s << " m of " << other;
  }
  const Pose2 o = poses_[other];
  // There (5 s: a sideways move steers its wheels across first): it waits while the other
  // stands, and resumes once the other has moved on.
  poses_[yielder] = *view->goal;
  for (int k = 0; k < 50; ++k) Cycle(t += 0.1);
  EXPECT_EQ(coordinator_->Robot(yielder)->activity, Activity::kArrived);
  EXPECT_EQ(manager_->Robot(yielder).leg(), Leg::kBackOff);
  poses_[other] = {o.x + 1.5 * std::cos(o.heading), o.y + 1.5 * std::sin(o.heading), o.heading};
  Cycle(t += 0.1);
  Cycle(t += 0.1);
  EXPECT_NE(manager_->Robot(yielder).leg(), Leg::kBackOff);
  EXPECT_FALSE(manager_->Robot(yielder).shunt() != nullptr);
}

// Paused while it makes way, a robot resumes the leg it made way from (not the shunt, which has
// no place to go back to).
TEST_F(JobManagerTest, ARobotPausedWhileMakingWayResumesItsLeg) {
  UseFreeMainCorridor();
  double t = 0.0;
  const std::string bed = FaceOff("41", t);
  ASSERT_FALSE(bed.empty());
  std::string yielder;
  for (int k = 0; k < 300 && yielder.empty(); ++k) {
    Cycle(t += 0.1);
    for (const auto& [id, r] : manager_->robots()) {
      if (r.shunt() != nullptr) yielder = id;
    }
  }
  ASSERT_FALSE(yielder.empty()) << "nobody made way";
  const Leg before = manager_->Robot(yielder).back_off()->then.leg;
  EXPECT_NE(before, Leg::kBackOff);
  manager_->Pause(yielder, TimeAt(t));
  EXPECT_NO_THROW(manager_->Resume(yielder, TimeAt(t += 0.1)));
  EXPECT_EQ(manager_->Robot(yielder).leg(), before);
  EXPECT_FALSE(manager_->Robot(yielder).shunt() != nullptr);
}

TEST_F(JobManagerTest, ARobotDeadInTheWayRaisesAnAlarmAndOnceRemovedIsNoObstacle) {
  JobManagerSettings s;
  s.offline_timeout = 1.0;
  Open(s);
  // bed_1 stands in the parking junction of the main corridor, docked halfway out of parking_01
  // (30 jobs, seed 1, bed_1 offline at 900 s); cart_1 stands at its home, parking_03.
  poses_["bed_1"] = {18.225, 16.77, 0.0};
  double t = 0.0;
  Cycle(t);
  const std::vector<std::string> junctions{"junction_main_parking_01", "junction_main_parking_02"};
  ASSERT_EQ(manager_->reservations().Occupied("bed_1"), junctions);
  manager_->TakeEvents();
  for (int k = 0; k < 15; ++k) Cycle(t += 0.1, {"bed_1", "cart_1"});
  ASSERT_EQ(manager_->Robot("bed_1").mode(), RobotMode::kOffline);
  ASSERT_EQ(manager_->Robot("cart_1").mode(), RobotMode::kOffline);
  std::vector<std::string> alarms;
  for (const FleetEvent& e : manager_->TakeEvents()) {
    if (e.alarm) alarms.push_back(e.robot_id + ": " + Describe(e));
  }
  // One alarm, for bed_1: cart_1 is offline where it parks, out of the way.
  ASSERT_EQ(alarms.size(), 1u) << ::testing::PrintToString(alarms);
  EXPECT_EQ(alarms[0],
            "bed_1: alarm: bed_1 offline at (18.2, 16.8) in junction_main_parking_01, "
            "junction_main_parking_02, in the others' way: staff to move it off the floor, then "
            "confirm with `wardfleet removed "
            "bed_1`");
  EXPECT_TRUE(manager_->Robot("bed_1").stranded_since.has_value());
  EXPECT_FALSE(manager_->Robot("cart_1").stranded_since.has_value());
  // Standing dead in the junction, it is an obstacle there for the reservations, and on the floor
  // for every other robot.
  EXPECT_EQ(manager_->reservations().Occupied("bed_1"), junctions);
  auto others_on_floor = [&](const std::string& id) {
    std::vector<std::string> out;
    const JobManager& manager = *manager_;
    for (const ManagedRobot& o : manager.OthersOnFloor(id)) out.push_back(o.id);
    return out;
  };
  EXPECT_EQ(others_on_floor("cart_1"), (std::vector<std::string>{"bed_1", "bed_2"}));
  EXPECT_TRUE(manager_->Robot("bed_1").out_of_service());
  EXPECT_TRUE(manager_->Robot("bed_1").on_floor());

  auto message = [&](const std::string& robot) {
    try {
      manager_->Removed(robot, kNurse, TimeAt(t));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("removed");
  };
  EXPECT_EQ(message("bed_2"),
            "robot bed_2 is idle: only a robot offline or in error is removed from the floor");
  EXPECT_EQ(message("bed_9"), "unknown robot 'bed_9'");
  EXPECT_EQ(message("bed_1"), "removed");
  EXPECT_EQ(message("bed_1"), "removed");  // a repeat does nothing
  std::vector<std::string> said;
  for (const FleetEvent& e : manager_->TakeEvents()) said.push_back(Describe(e));
  EXPECT_EQ(said, std::vector<std::string>{"removed from the floor at (18.2, 16.8) by nurse.kim"});
  Cycle(t += 0.1, {"bed_1", "cart_1"});
  EXPECT_TRUE(manager_->Robot("bed_1").removed);
  EXPECT_TRUE(manager_->reservations().Occupied("bed_1").empty());
  EXPECT_EQ(manager_->StandingAt(manager_->Robot("bed_1")), nullptr);
  EXPECT_FALSE(manager_->Robot("bed_1").on_floor());
  EXPECT_TRUE(manager_->Robot("bed_1").takes_no_place());
  EXPECT_EQ(others_on_floor("cart_1"), (std::vector<std::string>{"bed_2"}));
  EXPECT_EQ(others_on_floor("bed_1"), (std::vector<std::string>{"bed_2", "cart_1"}));

  // Staff brought it back to parking_01 and it reports again: in the fleet, where it reports.
  poses_["bed_1"] = map::DefaultFacility().FindPlace("parking_01")->pose;
  Cycle(t += 0.1, {"cart_1"});
  EXPECT_EQ(manager_->Robot("bed_1").mode(), RobotMode::kIdle);
  EXPECT_FALSE(manager_->Robot("bed_1").removed);
  EXPECT_FALSE(manager_->Robot("bed_1").stranded_since.has_value());
  EXPECT_EQ(manager_->StandingAt(manager_->Robot("bed_1"))->name, "parking_01");
}

TEST_F(JobManagerTest, AnIdleRobotThatJoinsAwayFromItsHomeGoesHome) {
  // bed_1 joins in the main corridor, in a one-lane segment (the server adds a robot where it
  // finds it); bed_2 joins at its home.
  poses_["bed_1"] = {30.0, 17.45, 0.0};
  double t = 0.0;
  Cycle(t);
  EXPECT_EQ(manager_->Robot("bed_1").leg(), Leg::kHome);
  EXPECT_EQ(manager_->Robot("bed_1").destination(), "parking_01");
  EXPECT_EQ(manager_->Robot("bed_1").mode(), RobotMode::kIdle);
  EXPECT_EQ(manager_->Robot("bed_2").leg(), Leg::kNone);
  // Later reports do not send it again: a job takes it from wherever it is.
  Cycle(t += 0.1);
  EXPECT_EQ(manager_->Robot("bed_2").leg(), Leg::kNone);
}

// A parking place asks no heading of a robot that drives the same either way round (beds and
// carts): it parks facing the way it comes. A charger keeps its heading. A cart told to park out
// of a bed's way in the alcove beside it first turned round in the one-lane corridor, into the
// junction the bed held, and the two stood for good (e2e crossing, session 18).
TEST_F(JobManagerTest, ARobotParksFacingTheWayItComes) {
  const map::Place& parking_01 = *map::DefaultFacility().FindPlace("parking_01");
  poses_["bed_1"] = {30.0, 17.45, 0.0};    // east of its home, facing east
  poses_["cart_1"] = {40.0, 17.45, M_PI};  // west of its home, facing west
  double t = 0.0;
  Cycle(t);
  ASSERT_EQ(manager_->Robot("bed_1").destination(), "parking_01");
  std::optional<RobotView> view = coordinator_->Robot("bed_1");
  ASSERT_TRUE(view && view->goal);
  EXPECT_NEAR(view->goal->x, parking_01.pose.x, 1e-9);
  EXPECT_NEAR(std::abs(controller::WrapAngle(view->goal->heading - parking_01.pose.heading)), M_PI,
              1e-9)
      << "it comes from the east: it parks facing west";
  // From the west it parks as the place faces, whichever way it faces now.
  ASSERT_EQ(manager_->Robot("cart_1").destination(), "parking_03");
  view = coordinator_->Robot("cart_1");
  ASSERT_TRUE(view && view->goal);
  EXPECT_NEAR(view->goal->heading, map::DefaultFacility().FindPlace("parking_03")->pose.heading,
              1e-9);
}

TEST_F(JobManagerTest, AChargerKeepsItsHeadingWhicheverWayTheRobotComes) {
  double t = 0.0;
  manager_->AddGoToRobot("bot", RobotModel::Cart());
  poses_["bot"] = {58.0, 17.45, M_PI};  // east of the chargers, facing west
  Cycle(t);
  manager_->GoTo("bot", "charger_02", TimeAt(t += 0.1));
  const std::optional<RobotView> view = coordinator_->Robot("bot");
  ASSERT_TRUE(view && view->goal);
  EXPECT_NEAR(view->goal->heading, map::DefaultFacility().FindPlace("charger_02")->pose.heading,
              1e-9)
      << "a charger's contacts are on one side";
}

// --- Go-to robots (`serve --goal`, the tour): the same lifecycle, without jobs ---------------

// A go-to robot (AddGoToRobot) drives where GoTo sends it and stays there: it has no home to go
// back to and is given no job.
TEST_F(JobManagerTest, AGoToRobotDrivesToItsPlaceAndStaysThere) {
  manager_->AddGoToRobot("bot", RobotModel::Cart());
  poses_["bot"] = map::DefaultFacility().FindPlace("charger_02")->pose;
  double t = 0.0;
  Cycle(t);
  EXPECT_FALSE(manager_->Robot("bot").takes_jobs());
  EXPECT_EQ(manager_->Robot("bot").leg(), Leg::kNone);  // not sent anywhere on its first report
  manager_->GoTo("bot", "lift_a", TimeAt(t += 0.1));
  EXPECT_EQ(manager_->Robot("bot").leg(), Leg::kGoTo);
  EXPECT_EQ(manager_->Robot("bot").mode(), RobotMode::kWorking);
  EXPECT_EQ(manager_->Robot("bot").go_to, "lift_a");
  EXPECT_EQ(manager_->Robot("bot").destination(), "lift_a");
  // A material job goes to the job robot (cart_1), never to the go-to robot.
  manager_->Submit(Material("m-90", "clean_pickup_01", "bay_02"), TimeAt(t));
  Cycle(t += 0.1);
  EXPECT_EQ(JobOf("m-90").robot_id, "cart_1");
  manager_->TakeEvents();
  Arrive("bot", t);
  const ManagedRobot& bot = manager_->Robot("bot");
  EXPECT_EQ(bot.leg(), Leg::kNone);
  EXPECT_EQ(bot.mode(), RobotMode::kIdle);
  EXPECT_FALSE(bot.go_to.has_value());
  EXPECT_EQ(bot.destination(), "lift_a");  // the place stays its own
  bool arrived = false;
  for (const FleetEvent& e : manager_->TakeEvents()) {
    const auto* at = std::get_if<event::Arrived>(&e.what);
    arrived = arrived || (e.robot_id == "bot" && at != nullptr && at->place == "lift_a");
  }
  EXPECT_TRUE(arrived);
  for (int k = 0; k < 20; ++k) Cycle(t += 0.1);
  EXPECT_EQ(manager_->Robot("bot").leg(), Leg::kNone);
  EXPECT_EQ(manager_->Robot("bot").destination(), "lift_a");
  EXPECT_TRUE(manager_->Robot("bot").job_id.empty());
}

TEST_F(JobManagerTest, GoToIsRefusedNamingTheUnknownRobotOrPlaceOrTheJobItDoes) {
  double t = 0.0;
  Cycle(t);
  auto message = [&](const std::string& robot, const std::string& place) -> std::string {
    try {
      manager_->GoTo(robot, place, TimeAt(t));
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(accepted)";
  };
  EXPECT_NE(message("bed_9", "lift_a").find("bed_9"), std::string::npos);
  EXPECT_NE(message("bed_1", "lift_q").find("lift_q"), std::string::npos);
  manager_->Submit(Transfer("t-91", "bay_07", "lift_a"), TimeAt(t));
  Cycle(t += 0.1);
  const std::string bed = JobOf("t-91").robot_id;
  ASSERT_FALSE(bed.empty());
  const std::string doing = message(bed, "lift_b");
  EXPECT_NE(doing.find("job t-91"), std::string::npos) << doing;
  EXPECT_EQ(manager_->Robot(bed).leg(), Leg::kToPickup);  // its job goes on
  // Without a store: no job robots, and every request is refused, naming why.
  JobManager no_jobs(*facility_, *coordinator_, nullptr, StraightLine);
  EXPECT_THROW(no_jobs.AddRobot("bed_5", RobotModel::Bed(), "parking_01"), std::invalid_argument);
  EXPECT_NO_THROW(no_jobs.AddGoToRobot("bot_5", RobotModel::Bed()));
  try {
    no_jobs.Submit(Transfer("t-92", "bay_07", "lift_a"), TimeAt(t));
    ADD_FAILURE() << "a request without a store was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no job store"), std::string::npos) << e.what();
  }
}

// A go-to robot that goes offline on its way keeps its order and goes on when it reports again
// (before, the server resent the goal itself, from flags of its own).
TEST_F(JobManagerTest, AGoToRobotOfflineOnItsWayGoesOnWhenBack) {
  JobManagerSettings s;
  s.offline_timeout = 1.0;
  Open(s);
  manager_->AddGoToRobot("bot", RobotModel::Cart());
  poses_["bot"] = map::DefaultFacility().FindPlace("charger_02")->pose;
  double t = 0.0;
  Cycle(t);
  manager_->GoTo("bot", "lift_a", TimeAt(t += 0.1));
  for (int k = 0; k < 15; ++k) Cycle(t += 0.1, {"bot"});
  EXPECT_EQ(manager_->Robot("bot").mode(), RobotMode::kOffline);
  EXPECT_EQ(manager_->Robot("bot").go_to, "lift_a");
  EXPECT_EQ(manager_->Robot("bot").leg(), Leg::kNone);
  Cycle(t += 0.1);
  EXPECT_EQ(manager_->Robot("bot").mode(), RobotMode::kWorking);
  EXPECT_EQ(manager_->Robot("bot").leg(), Leg::kGoTo);
  EXPECT_EQ(manager_->Robot("bot").destination(), "lift_a");
  // Sent while paused: it goes once resumed.
  manager_->Pause("bot", TimeAt(t += 0.1));
  manager_->GoTo("bot", "lift_b", TimeAt(t += 0.1));
  EXPECT_EQ(manager_->Robot("bot").mode(), RobotMode::kPaused);
  manager_->Resume("bot", TimeAt(t += 0.1));
  EXPECT_EQ(manager_->Robot("bot").leg(), Leg::kGoTo);
  EXPECT_EQ(manager_->Robot("bot").destination(), "lift_b");
}

// Two go-to robots face to face are a deadlock like two job robots: the lifecycle's deadlock
// resolution makes one of them make way (before, the server's own stuck watch did, after a
// dance of replans: the e2e crossing run of session 15).
TEST_F(JobManagerTest, TwoGoToRobotsFaceToFaceOneMakesWay) {
  UseFreeMainCorridor();
  manager_->AddGoToRobot("bot_bed", RobotModel::Bed());
  manager_->AddGoToRobot("bot_cart", RobotModel::Cart());
  poses_["bot_bed"] = {45.3, 17.45, 0.0};  // room_08's door 1.8 m ahead
  poses_["bot_cart"] = {48.3, 17.45, M_PI};
  double t = 0.0;
  Cycle(t);
  manager_->GoTo("bot_bed", "bay_08", TimeAt(t));
  manager_->GoTo("bot_cart", "clean_pickup_01", TimeAt(t));
  manager_->TakeEvents();
  std::string yielder;
  for (int k = 0; k < 300 && yielder.empty(); ++k) {
    Cycle(t += 0.1);
    for (const FleetEvent& e : manager_->TakeEvents()) {
      if (std::holds_alternative<event::MakesWay>(e.what)) yielder = e.robot_id;
    }
  }
  ASSERT_FALSE(yielder.empty()) << "nobody made way";
  EXPECT_TRUE(yielder == "bot_bed" || yielder == "bot_cart") << yielder;
  EXPECT_EQ(manager_->Robot(yielder).leg(), Leg::kBackOff);
  EXPECT_EQ(manager_->Robot(yielder).back_off()->then.leg, Leg::kGoTo);
  EXPECT_TRUE(manager_->Robot(yielder).go_to.has_value());
}

TEST_F(JobManagerTest, AnIdleGoToRobotInTheWayParksOnTheOneLaneCorridor) { IdleInTheWayParks(); }

TEST_F(JobManagerTest, AnIdleGoToRobotInTheWayParksOnTheTwoWayCorridor) {
  UseFreeMainCorridor();
  IdleInTheWayParks();
}

TEST_F(JobManagerTest, AnIdleGoToRobotInTheWayMakesWayAndGoesBackToItsPlace) {
  UseFreeMainCorridor();
  IdleInTheWayParks(/*go_to_first=*/true);
  const ManagedRobot& bot = manager_->Robot("bot");
  ASSERT_EQ(bot.leg(), Leg::kBackOff);  // the two-way corridor has room to pull over
  EXPECT_EQ(bot.back_off()->then.leg, Leg::kGoTo);
  EXPECT_EQ(bot.back_off()->then.place, "lift_a");
  EXPECT_EQ(bot.go_to, "lift_a");
  EXPECT_EQ(bot.mode(), RobotMode::kWorking);
}

// A job robot idle at its own parking place is in the way too when that place lies in another's
// way: it makes way by a straight move and goes back to its place. Before, a robot at a parking
// place never moved for another, and a bed parked in an alcove facing radiology's door stood in
// the turning sweep of every bed going in or out (generated grid floor, seed 1: the bed stood for
// good, "no free place to back off to").
TEST_F(JobManagerTest, AJobRobotIdleAtItsParkingPlaceInTheWayMakesWayAndGoesBack) {
  static const map::Facility in_the_way = [] {
    map::Facility f = map::DefaultFacility();
    std::erase_if(f.zones, [](const map::Area& z) { return z.one_lane; });
    for (map::Place& p : f.places) {
      if (p.name == "parking_03") {
        p.pose = {29.5, 17.45, 0.0};  // cart_1's home, in the main corridor
        p.approach.reset();
      }
    }
    return f;
  }();
  facility_ = &in_the_way;
  Open();
  poses_["cart_1"] = {29.5, 17.45, 0.0};
  double t = 0.0;
  Cycle(t);
  Cycle(t += 0.1);
  ASSERT_EQ(manager_->Robot("cart_1").leg(), Leg::kNone);
  ASSERT_EQ(manager_->Robot("cart_1").destination(), "parking_03");
  manager_->Submit(Transfer("t-96", "bay_08", "bay_09"), TimeAt(t));
  Cycle(t += 0.1);
  const std::string bed = JobOf("t-96").robot_id;
  ASSERT_FALSE(bed.empty());
  poses_[bed] = {26.0, 17.45, 0.0};  // behind the cart, on its way to bay_08
  const std::string moved = InTheWayOf("cart_1", bed, t);
  ASSERT_FALSE(moved.empty()) << "the cart at its parking place was not moved out of the way";
  EXPECT_EQ(moved, "in the way of " + bed + ": makes way, then back to parking_03");
  const ManagedRobot& cart = manager_->Robot("cart_1");
  ASSERT_EQ(cart.leg(), Leg::kBackOff);
  EXPECT_TRUE(cart.shunt() != nullptr);
  EXPECT_EQ(cart.back_off()->then.place, "parking_03");
  EXPECT_EQ(manager_->Robot(bed).leg(), Leg::kToPickup);  // its job goes on
}

// Held until Recover (the server waits for the robots of the stored jobs), a robot that takes
// jobs stands where it reports: sent home at its first report, a bed whose stored job waited at
// the pickup drove home while the job said at_pickup. Recover then sends home only the robots it
// gave no job.
TEST_F(JobManagerTest, HeldUntilRecoverARobotAtItsPickupIsNotSentHome) {
  double t = 0.0;
  Cycle(t);
  manager_->Submit(Transfer("t-93", "bay_09", "lift_a"), TimeAt(t));
  Cycle(t += 0.1);
  const std::string bed = JobOf("t-93").robot_id;
  ASSERT_FALSE(bed.empty());
  Arrive(bed, t);
  ASSERT_EQ(JobOf("t-93").state, JobState::kAtPickup);
  const Pose2 at_bay = poses_[bed];
  const std::string other = bed == "bed_1" ? "bed_2" : "bed_1";

  // A restart: the new manager holds its job robots until Recover.
  Open();
  manager_->HoldJobsUntilRecover();
  poses_[bed] = at_bay;
  poses_[other] = {30.0, 17.45, 0.0};  // joins in the main corridor, away from its home
  for (int k = 0; k < 5; ++k) Cycle(t += 0.1);
  EXPECT_TRUE(manager_->jobs_held());
  EXPECT_EQ(manager_->Robot(bed).leg(), Leg::kNone);
  EXPECT_EQ(manager_->Robot(other).leg(), Leg::kNone);
  EXPECT_FALSE(coordinator_->Robot(bed)->goal.has_value());
  EXPECT_EQ(manager_->Recover(TimeAt(t += 0.1)), 1);
  EXPECT_FALSE(manager_->jobs_held());
  EXPECT_EQ(manager_->Robot(bed).leg(), Leg::kAtPickup);
  EXPECT_FALSE(coordinator_->Robot(bed)->goal.has_value()) << "the bed drives away from its pickup";
  EXPECT_EQ(manager_->Robot(other).leg(), Leg::kHome);
  manager_->Confirm("t-93", kNurse, TimeAt(t += 1.0));
  EXPECT_EQ(manager_->Robot(bed).leg(), Leg::kToDropoff);
}

// --- The transitions of a robot's state (fleet/task.hpp; docs/lifecycle.md, "States") ----------

TEST_F(JobManagerTest, ARobotLowOnBatteryOnItsWayToItsHomeChargerChargesThere) {
  manager_->AddRobot("cart_2", RobotModel::Cart(), "charger_02");
  poses_["cart_2"] = map::DefaultFacility().FindPlace("charger_03")->pose;  // away from home
  double t = 0.0;
  Cycle(t);
  ASSERT_EQ(manager_->Robot("cart_2").leg(), Leg::kHome);
  ASSERT_EQ(manager_->Robot("cart_2").destination(), "charger_02");
  soc_["cart_2"] = 0.2;  // below the charge threshold on the way
  Cycle(t += 0.1);
  // It goes on to its home charger as to a charger: before, it arrived "parked" in mode charging
  // and stood there for good, never charging and never given a job (30 jobs, seed 7).
  EXPECT_EQ(manager_->Robot("cart_2").mode(), RobotMode::kCharging);
  EXPECT_EQ(manager_->Robot("cart_2").leg(), Leg::kToCharger);
  EXPECT_EQ(manager_->Robot("cart_2").destination(), "charger_02");
  Arrive("cart_2", t);
  EXPECT_EQ(manager_->Robot("cart_2").leg(), Leg::kCharge);
  soc_["cart_2"] = 0.95;
  Cycle(t += 0.1);
  EXPECT_EQ(manager_->Robot("cart_2").mode(), RobotMode::kIdle);
  EXPECT_EQ(manager_->Robot("cart_2").leg(), Leg::kNone);  // at home already
  // Standing at its home charger when it runs low: it charges there at once.
  soc_["cart_2"] = 0.2;
  Cycle(t += 0.1);
  EXPECT_EQ(manager_->Robot("cart_2").mode(), RobotMode::kCharging);
  EXPECT_EQ(manager_->Robot("cart_2").leg(), Leg::kCharge);
}

TEST_F(JobManagerTest, ARobotSentWhereItStandsArrivesInTheNextUpdate) {
  // cart_1 stands at the pickup of the job it is given: no route, it arrives in the next Update.
  poses_["cart_1"] = map::DefaultFacility().FindPlace("clean_pickup_01")->pose;
  double t = 0.0;
  Cycle(t);
  manager_->Submit(Material("m-1", "clean_pickup_01", "bay_02"), TimeAt(t));
  Cycle(t += 0.1);
  ASSERT_EQ(JobOf("m-1").robot_id, "cart_1");
  EXPECT_EQ(manager_->Robot("cart_1").leg(), Leg::kToPickup);
  EXPECT_TRUE(manager_->Robot("cart_1").there_already());
  Cycle(t += 0.1);
  EXPECT_EQ(manager_->Robot("cart_1").leg(), Leg::kAtPickup);
  EXPECT_FALSE(manager_->Robot("cart_1").there_already());
  EXPECT_EQ(JobOf("m-1").state, JobState::kAtPickup);
}

// "There" is where the coordinator counts a robot arrived (its goal tolerances, 0.3 m and 0.2
// rad), not a tighter rule of the job manager's own: a cart that had arrived at a bay 0.1 m off its
// pose and was sent there again got a 0.1 m docking move, stood 20 s and was counted stuck
// (generated grid floor, 30 jobs, seed 3).
TEST_F(JobManagerTest, ARobotWithinTheArrivalTolerancesOfAPlaceIsThereAlready) {
  double t = PickupForCart1Near("m-1", 0.2, 0.15);
  ASSERT_EQ(JobOf("m-1").robot_id, "cart_1");
  EXPECT_TRUE(manager_->Robot("cart_1").there_already());
  Cycle(t += 0.1);
  EXPECT_EQ(JobOf("m-1").state, JobState::kAtPickup);
}

TEST_F(JobManagerTest, ARobotBeyondTheArrivalTolerancesOfAPlaceIsGivenARoute) {
  PickupForCart1Near("m-2", 0.4, 0.0);
  ASSERT_EQ(JobOf("m-2").robot_id, "cart_1");
  EXPECT_FALSE(manager_->Robot("cart_1").there_already());
  EXPECT_EQ(JobOf("m-2").state, JobState::kToPickup);
}

TEST_F(JobManagerTest, ARobotWhoseHomeIsTakenParksAtTheNearestFreePlace) {
  // bed_2 stands at bed_1's home; bed_1 joins away from its home and is sent home.
  poses_["bed_2"] = map::DefaultFacility().FindPlace("parking_01")->pose;
  poses_["bed_1"] = map::DefaultFacility().FindPlace("bay_05")->pose;
  double t = 0.0;
  Cycle(t, {"bed_1"});
  manager_->TakeEvents();
  Cycle(t += 0.1);
  const ManagedRobot& bed = manager_->Robot("bed_1");
  EXPECT_EQ(bed.leg(), Leg::kHome);
  EXPECT_NE(bed.destination(), "parking_01");
  const map::Place* park = map::DefaultFacility().FindPlace(bed.destination());
  ASSERT_NE(park, nullptr);
  EXPECT_TRUE(park->kind == map::PlaceKind::kParking || park->kind == map::PlaceKind::kCharger);
  EXPECT_FALSE(bed.pending());
  bool said = false;
  for (const FleetEvent& e : manager_->TakeEvents()) {
    if (const auto* h = std::get_if<event::HomeTaken>(&e.what)) {
      said = e.robot_id == "bed_1" && h->home == "parking_01" && h->other == "bed_2" &&
             h->parks_at == bed.destination();
    }
  }
  EXPECT_TRUE(said);
}

TEST_F(JobManagerTest, AGoToSentWhilePausedIsWhereItGoesWhenResumed) {
  manager_->AddGoToRobot("bot", RobotModel::Cart());
  poses_["bot"] = map::DefaultFacility().FindPlace("charger_02")->pose;
  double t = 0.0;
  Cycle(t);
  manager_->Pause("bot", TimeAt(t));
  ASSERT_NE(manager_->Robot("bot").paused(), nullptr);
  EXPECT_EQ(manager_->Robot("bot").paused()->was, RobotMode::kIdle);
  manager_->GoTo("bot", "lift_a", TimeAt(t += 0.1));
  // Paused, it stays: the order waits in its pause.
  EXPECT_EQ(manager_->Robot("bot").mode(), RobotMode::kPaused);
  EXPECT_EQ(manager_->Robot("bot").leg(), Leg::kNone);
  ASSERT_TRUE(manager_->Robot("bot").paused()->resume.has_value());
  EXPECT_EQ(manager_->Robot("bot").paused()->resume->leg, Leg::kGoTo);
  manager_->Resume("bot", TimeAt(t += 0.1));
  EXPECT_EQ(manager_->Robot("bot").mode(), RobotMode::kWorking);
  EXPECT_EQ(manager_->Robot("bot").leg(), Leg::kGoTo);
  EXPECT_EQ(manager_->Robot("bot").destination(), "lift_a");
}

TEST_F(JobManagerTest, ARobotThatReportsAFaultIsInErrorUntilItClears) {
  double t = 0.0;
  Cycle(t);
  manager_->Submit(Material("m-2", "clean_pickup_01", "bay_02"), TimeAt(t));
  Cycle(t += 0.1);
  ASSERT_EQ(JobOf("m-2").robot_id, "cart_1");
  faulty_.insert("cart_1");
  Cycle(t += 0.1);
  // In error: held, its job (nothing aboard yet) back in the queue, and no task.
  EXPECT_EQ(manager_->Robot("cart_1").mode(), RobotMode::kError);
  EXPECT_TRUE(manager_->Robot("cart_1").out_of_service());
  EXPECT_EQ(manager_->Robot("cart_1").leg(), Leg::kNone);
  EXPECT_TRUE(manager_->Robot("cart_1").job_id.empty());
  EXPECT_EQ(JobOf("m-2").state, JobState::kQueued);
  faulty_.clear();
  Cycle(t += 0.1);
  // Cleared: back in the fleet, idle, and given the job again.
  EXPECT_EQ(manager_->Robot("cart_1").mode(), RobotMode::kWorking);
  EXPECT_EQ(JobOf("m-2").robot_id, "cart_1");
}

TEST_F(JobManagerTest, ARobotBackingOffToARefugeGoesBackToItsLegWhenThere) {
  UseFreeMainCorridor();
  // No straight move fits (every length is longer than the corridor is wide or long): the robot
  // that yields backs off to a refuge instead.
  JobManagerSettings settings;
  settings.deadlock.shunt_lengths = {30.0};
  settings.deadlock.sidestep_lengths = {30.0};
  Open(settings);
  double t = 0.0;
  const std::string bed = FaceOff("42", t);
  ASSERT_FALSE(bed.empty());
  manager_->TakeEvents();
  std::string yielder, refuge;
  for (int k = 0; k < 300 && yielder.empty(); ++k) {
    Cycle(t += 0.1);
    for (const FleetEvent& e : manager_->TakeEvents()) {
      if (const auto* b = std::get_if<event::BacksOffTo>(&e.what)) {
        yielder = e.robot_id;
        refuge = b->place;
      }
    }
  }
  ASSERT_FALSE(yielder.empty()) << "nobody backed off";
  const ManagedRobot& y = manager_->Robot(yielder);
  ASSERT_NE(y.back_off(), nullptr);
  EXPECT_EQ(y.back_off()->refuge, refuge);
  EXPECT_FALSE(y.back_off()->move.has_value());
  EXPECT_EQ(y.destination(), refuge);
  const Errand then = y.back_off()->then;
  EXPECT_EQ(then.leg, Leg::kToPickup);
  EXPECT_EQ(then.place, yielder == bed ? "bay_08" : "clean_pickup_01");
  // The place it goes back to stays its own meanwhile.
  EXPECT_EQ(manager_->Robot(yielder == bed ? "cart_1" : bed).destination(),
            yielder == bed ? "clean_pickup_01" : "bay_08");
  // There: where the coordinator sends it (its goal pose at the refuge).
  const std::optional<RobotView> view = coordinator_->Robot(yielder);
  ASSERT_TRUE(view && view->goal);
  poses_[yielder] = *view->goal;
  // (The coordinator first has it turn towards its route, which the test's robots, standing
  // where they are put, never do: it calls it arrived after some seconds.)
  inputs_.erase(yielder);
  for (int k = 0; k < 300 && manager_->Robot(yielder).back_off() != nullptr; ++k) Cycle(t += 0.1);
  EXPECT_EQ(manager_->Robot(yielder).leg(), Leg::kToPickup);
  EXPECT_EQ(manager_->Robot(yielder).destination(), then.place);
  EXPECT_EQ(manager_->Robot(yielder).back_off(), nullptr);
}

TEST_F(JobManagerTest, AJoblessRobotStuckAtAParkingPlaceStaysThereOutOfTheWay) {
  // cart_1 joins at charger_01, is sent home to parking_03 and does not move (the test's robots
  // stand where they are put): stuck there, at a charger with no job, it stays.
  poses_["cart_1"] = map::DefaultFacility().FindPlace("charger_01")->pose;
  double t = 0.0;
  Cycle(t);
  ASSERT_EQ(manager_->Robot("cart_1").leg(), Leg::kHome);
  manager_->TakeEvents();
  bool stayed = false;
  for (int k = 0; k < 300 && !stayed; ++k) {
    Cycle(t += 0.1);
    for (const FleetEvent& e : manager_->TakeEvents()) {
      const auto* s = std::get_if<event::StaysOutOfTheWay>(&e.what);
      stayed = stayed || (e.robot_id == "cart_1" && s != nullptr && s->place == "charger_01");
    }
  }
  ASSERT_TRUE(stayed);
  EXPECT_EQ(manager_->Robot("cart_1").leg(), Leg::kNone);
  EXPECT_EQ(manager_->Robot("cart_1").destination(), "charger_01");
  EXPECT_EQ(manager_->Robot("cart_1").mode(), RobotMode::kIdle);
}

}  // namespace
}  // namespace wardfleet::fleet
