// The job model: names, the state machine (every pair of states), the history, the cancel
// semantics and the checks of a request, each with the message it must give.

#include "wardfleet/fleet/job.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "wardfleet/map/facility.hpp"

namespace wardfleet::fleet {
namespace {

// Expects `f` to throw std::invalid_argument whose message contains every one of `parts`.
template <typename F>
void ExpectMessage(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "expected an error containing '" << parts.front() << "'";
  } catch (const std::invalid_argument& e) {
    for (const std::string& part : parts) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
          << "'" << part << "' not in: " << e.what();
    }
  }
}

JobRequest Transfer() {
  JobRequest r;
  r.id = "t-1";
  r.kind = JobKind::kPatientTransfer;
  r.priority = Priority::kUrgent;
  r.requester = "nurse.kim";
  r.pickup = "bay_03";
  r.dropoff = "radiology";
  return r;
}

const Actor kSystem{ActorKind::kSystem, "allocator"};
const Actor kStaff{ActorKind::kStaff, "porter.ali"};

// Takes a queued job along the forward path to `last`, one second a step.
void Advance(Job& job, JobState last, const std::string& robot) {
  constexpr JobState kPath[] = {JobState::kAssigned,  JobState::kToPickup,  JobState::kAtPickup,
                                JobState::kToDropoff, JobState::kAtDropoff, JobState::kCompleted};
  for (JobState s : kPath) {
    const bool staff = s == JobState::kToDropoff || s == JobState::kCompleted;
    ApplyTransition(job, s, job.history.back().t + Duration(1.0),
                    std::string("step ") + ToString(s), staff ? kStaff : kSystem,
                    s == JobState::kAssigned ? robot : "");
    if (s == last) return;
  }
}

constexpr JobState kAll[] = {JobState::kQueued,    JobState::kAssigned,  JobState::kToPickup,
                             JobState::kAtPickup,  JobState::kToDropoff, JobState::kAtDropoff,
                             JobState::kCompleted, JobState::kFailed,    JobState::kCancelled};

TEST(JobNames, RoundTripAndUnknownNamesAreNamed) {
  for (JobState s : kAll) EXPECT_EQ(ParseJobState(ToString(s)), s);
  EXPECT_STREQ(ToString(JobState::kToDropoff), "to_dropoff");
  EXPECT_EQ(ParseJobKind("patient_transfer"), JobKind::kPatientTransfer);
  EXPECT_EQ(ParseJobKind("material"), JobKind::kMaterial);
  EXPECT_EQ(ParsePriority("stat"), Priority::kStat);
  EXPECT_EQ(ParseActorKind("staff"), ActorKind::kStaff);
  ExpectMessage([] { ParsePriority("asap"); },
                {"unknown priority 'asap'", "routine, urgent or stat"});
  ExpectMessage([] { ParseJobKind("linen"); }, {"'linen'"});
  EXPECT_EQ(ServingRobotKind(JobKind::kPatientTransfer), RobotKind::kBed);
  EXPECT_EQ(ServingRobotKind(JobKind::kMaterial), RobotKind::kCart);
}

TEST(JobStateMachine, HasExactlyTheDocumentedTransitions) {
  using S = JobState;
  // docs/jobs.md, written out again: the forward path, back to queued while nothing is aboard,
  // failed and cancelled from every unfinished state.
  std::set<std::pair<S, S>> legal = {
      {S::kQueued, S::kAssigned},    {S::kAssigned, S::kToPickup},   {S::kToPickup, S::kAtPickup},
      {S::kAtPickup, S::kToDropoff}, {S::kToDropoff, S::kAtDropoff}, {S::kAtDropoff, S::kCompleted},
      {S::kAssigned, S::kQueued},    {S::kToPickup, S::kQueued},     {S::kAtPickup, S::kQueued},
  };
  for (S s : {S::kQueued, S::kAssigned, S::kToPickup, S::kAtPickup, S::kToDropoff, S::kAtDropoff}) {
    legal.insert({s, S::kFailed});
    legal.insert({s, S::kCancelled});
  }
  int count = 0;
  for (S from : kAll) {
    for (S to : kAll) {
      EXPECT_EQ(IsLegalTransition(from, to), legal.count({from, to}) == 1)
          << ToString(from) << " -> " << ToString(to);
      count += IsLegalTransition(from, to);
    }
  }
  EXPECT_EQ(count, 21);  // 6 forward + 3 back to queued + 6 x 2 to failed or cancelled
  EXPECT_TRUE(IsFinal(S::kCompleted) && IsFinal(S::kFailed) && IsFinal(S::kCancelled));
  EXPECT_FALSE(IsFinal(S::kAtDropoff));
}

TEST(JobHistory, RecordsEveryTransitionWithTimeCauseActorAndRobot) {
  Job job = NewJob(Transfer(), TimeAt(100.0));
  ASSERT_EQ(job.history.size(), 1u);
  EXPECT_EQ(job.history[0].from, std::nullopt);
  EXPECT_EQ(job.history[0].to, JobState::kQueued);
  EXPECT_EQ(job.history[0].actor, (Actor{ActorKind::kRequester, "nurse.kim"}));
  EXPECT_EQ(job.history[0].cause, "submitted");

  ApplyTransition(job, JobState::kAssigned, TimeAt(101.0), "allocated", kSystem, "bed_2");
  ApplyTransition(job, JobState::kToPickup, TimeAt(101.5), "route planned", kSystem);
  ApplyTransition(job, JobState::kAtPickup, TimeAt(160.0), "arrived", kSystem);
  ApplyTransition(job, JobState::kToDropoff, TimeAt(230.0), "patient aboard", kStaff);
  ApplyTransition(job, JobState::kAtDropoff, TimeAt(300.0), "arrived", kSystem);
  const Transition& last =
      ApplyTransition(job, JobState::kCompleted, TimeAt(330.0), "handed over", kStaff);
  EXPECT_EQ(&last, &job.history.back());
  EXPECT_EQ(job.state, JobState::kCompleted);
  ASSERT_EQ(job.history.size(), 7u);
  // Who moved this patient when: the staff member's confirmation at 230 s, on bed_2.
  EXPECT_EQ(job.history[4].from, JobState::kAtPickup);
  EXPECT_EQ(job.history[4].to, JobState::kToDropoff);
  EXPECT_DOUBLE_EQ(Seconds(job.history[4].t), 230.0);
  EXPECT_EQ(job.history[4].actor, kStaff);
  EXPECT_EQ(job.history[4].robot_id, "bed_2");  // kept from the assignment
  EXPECT_EQ(job.robot_id, "bed_2");
}

TEST(JobHistory, IllegalTransitionNamesTheJobItsStateAndTheAttempt) {
  Job job = NewJob(Transfer(), TimeAt(0.0));
  ExpectMessage([&] { ApplyTransition(job, JobState::kAtPickup, TimeAt(1.0), "arrived", kSystem); },
                {"job 't-1' is queued: it cannot go to at_pickup"});
  EXPECT_EQ(job.state, JobState::kQueued);
  EXPECT_EQ(job.history.size(), 1u);  // nothing recorded
  ApplyTransition(job, JobState::kCancelled, TimeAt(2.0), "no longer needed",
                  Actor{ActorKind::kRequester, "nurse.kim"});
  ExpectMessage(
      [&] { ApplyTransition(job, JobState::kAssigned, TimeAt(3.0), "allocated", kSystem, "b"); },
      {"job 't-1' is cancelled: it cannot go to assigned (it is finished)"});
}

TEST(JobHistory, RejectsTimeGoingBackEmptyCauseAndAssignmentWithoutRobot) {
  Job job = NewJob(Transfer(), TimeAt(10.0));
  ExpectMessage(
      [&] { ApplyTransition(job, JobState::kAssigned, TimeAt(9.0), "allocated", kSystem, "b"); },
      {"job 't-1'", "before its last one"});
  ExpectMessage([&] { ApplyTransition(job, JobState::kAssigned, TimeAt(11.0), "", kSystem, "b"); },
                {"without a cause"});
  ExpectMessage(
      [&] { ApplyTransition(job, JobState::kAssigned, TimeAt(11.0), "allocated", kSystem); },
      {"assigned without a robot"});
  ExpectMessage([&] { ApplyTransition(job, JobState::kAssigned, TimeAt(11.0), "x", Actor{}, "b"); },
                {"without an actor name"});
  ApplyTransition(job, JobState::kAssigned, TimeAt(11.0), "allocated", kSystem, "bed_1");
  ExpectMessage(
      [&] { ApplyTransition(job, JobState::kToPickup, TimeAt(12.0), "go", kSystem, "bed_9"); },
      {"by robot 'bed_9', but it is assigned to 'bed_1'"});
  ExpectMessage([] { NewJob(JobRequest{}, TimeAt(0.0)); }, {"no id"});
}

TEST(JobHistory, GoingBackToQueuedUnassignsTheRobot) {
  Job job = NewJob(Transfer(), TimeAt(0.0));
  Advance(job, JobState::kToPickup, "bed_1");
  ApplyTransition(job, JobState::kQueued, TimeAt(3.0), "robot bed_1 offline", kSystem);
  EXPECT_TRUE(job.robot_id.empty());
  EXPECT_TRUE(job.history.back().robot_id.empty());
  ApplyTransition(job, JobState::kAssigned, TimeAt(4.0), "allocated", kSystem, "bed_2");
  EXPECT_EQ(job.robot_id, "bed_2");
}

TEST(JobCancel, WithThePatientAboardTheRobotReturnsToThePickup) {
  Job job = NewJob(Transfer(), TimeAt(0.0));
  Advance(job, JobState::kToDropoff, "bed_1");
  EXPECT_TRUE(LoadAboard(job));
  EXPECT_EQ(ReturnPlaceAfterCancel(job), std::nullopt);  // not cancelled yet
  ApplyTransition(job, JobState::kCancelled, TimeAt(5.0), "scan postponed", kStaff);
  EXPECT_TRUE(LoadAboard(job));
  EXPECT_EQ(ReturnPlaceAfterCancel(job), "bay_03");
}

TEST(JobCancel, BeforeAnythingIsAboardTheRobotIsFree) {
  Job job = NewJob(Transfer(), TimeAt(0.0));
  Advance(job, JobState::kAtPickup, "bed_1");
  ApplyTransition(job, JobState::kCancelled, TimeAt(4.0), "patient not ready", kStaff);
  EXPECT_FALSE(LoadAboard(job));
  EXPECT_EQ(ReturnPlaceAfterCancel(job), std::nullopt);
}

TEST(JobCancel, LoadedMaterialGoesBackToThePickupToo) {
  JobRequest r = Transfer();
  r.kind = JobKind::kMaterial;
  r.pickup = "clean_pickup_01";
  r.dropoff = "bay_07";
  Job job = NewJob(r, TimeAt(0.0));
  Advance(job, JobState::kAtDropoff, "cart_1");
  EXPECT_EQ(job.robot_id, "cart_1");
  ApplyTransition(job, JobState::kCancelled, TimeAt(6.0), "wrong room", kStaff);
  EXPECT_EQ(ReturnPlaceAfterCancel(job), "clean_pickup_01");
}

class JobValidation : public ::testing::Test {
 protected:
  const map::Facility& ward_ = map::DefaultFacility();
  const std::vector<RobotKind> both_{RobotKind::kBed, RobotKind::kCart};
};

TEST_F(JobValidation, AcceptsAGoodRequest) {
  JobRequest r = Transfer();
  r.earliest_start = TimeAt(50.0);
  r.deadline = TimeAt(600.0);
  EXPECT_NO_THROW(ValidateRequest(r, ward_, TimeAt(10.0), both_));
  r.id.clear();  // the store assigns one
  EXPECT_NO_THROW(ValidateRequest(r, ward_, TimeAt(10.0), both_));
}

TEST_F(JobValidation, UnknownPlaceIsNamedWithTheClosestPlaces) {
  JobRequest r = Transfer();
  r.dropoff = "soiled_dropof";
  ExpectMessage([&] { ValidateRequest(r, ward_, TimeAt(0.0), both_); },
                {"job 't-1': drop-off: unknown place 'soiled_dropof'", "closest: soiled_dropoff_01",
                 "soiled_dropoff_02"});
  r = Transfer();
  r.pickup = "bay_99";
  ExpectMessage([&] { ValidateRequest(r, ward_, TimeAt(0.0), both_); },
                {"pickup: unknown place 'bay_99'", "closest: "});
}

TEST_F(JobValidation, PickupEqualToDropoffIsRejected) {
  JobRequest r = Transfer();
  r.dropoff = r.pickup;
  ExpectMessage([&] { ValidateRequest(r, ward_, TimeAt(0.0), both_); },
                {"pickup and drop-off are the same place 'bay_03'"});
}

TEST_F(JobValidation, DeadlineAlreadyPassedIsRejected) {
  JobRequest r = Transfer();
  r.deadline = TimeAt(100.0);
  ExpectMessage([&] { ValidateRequest(r, ward_, TimeAt(120.0), both_); },
                {"the deadline t = 100", "has already passed (now t = 120"});
  ExpectMessage([&] { ValidateRequest(r, ward_, TimeAt(100.0), both_); }, {"has already passed"});
  EXPECT_NO_THROW(ValidateRequest(r, ward_, TimeAt(99.0), both_));
}

TEST_F(JobValidation, EarliestStartAfterDeadlineIsRejected) {
  JobRequest r = Transfer();
  r.earliest_start = TimeAt(700.0);
  r.deadline = TimeAt(600.0);
  ExpectMessage([&] { ValidateRequest(r, ward_, TimeAt(0.0), both_); },
                {"the earliest start t = 700", "is after the deadline t = 600"});
}

TEST_F(JobValidation, KindNoRobotServesIsRejected) {
  const std::vector<RobotKind> carts_only{RobotKind::kCart};
  ExpectMessage([&] { ValidateRequest(Transfer(), ward_, TimeAt(0.0), carts_only); },
                {"no robot serves patient_transfer jobs", "need a bed"});
  JobRequest m = Transfer();
  m.kind = JobKind::kMaterial;
  const std::vector<RobotKind> beds_only{RobotKind::kBed};
  ExpectMessage([&] { ValidateRequest(m, ward_, TimeAt(0.0), beds_only); },
                {"no robot serves material jobs", "need a cart"});
  EXPECT_NO_THROW(ValidateRequest(m, ward_, TimeAt(0.0), carts_only));
}

TEST_F(JobValidation, MalformedIdAndMissingRequesterAreRejected) {
  JobRequest r = Transfer();
  r.id = "t 1";
  ExpectMessage([&] { ValidateRequest(r, ward_, TimeAt(0.0), both_); }, {"job 't 1'", "not ' '"});
  r.id = std::string(65, 'a');
  ExpectMessage([&] { ValidateRequest(r, ward_, TimeAt(0.0), both_); },
                {"65 characters (at most 64)"});
  r = Transfer();
  r.requester.clear();
  ExpectMessage([&] { ValidateRequest(r, ward_, TimeAt(0.0), both_); },
                {"job 't-1': no requester"});
  r = Transfer();
  r.deadline = TimeAt(std::numeric_limits<double>::quiet_NaN());
  ExpectMessage([&] { ValidateRequest(r, ward_, TimeAt(0.0), both_); }, {"deadline", "not finite"});
}

}  // namespace
}  // namespace wardfleet::fleet
