// Message validation (server/src/validation.cpp): every field that can be corrupt is named.

#include "wardfleet/server/validation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "wardfleet/proto/dds.hpp"

namespace wardfleet::server {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

wardfleet_msg_RobotOdometry GoodOdometry() {
  wardfleet_msg_RobotOdometry m{};
  proto::SetId(m.robot_id, "bed_1");
  m.stamp_ns = 5'000'000'000;
  m.v_f = 1.0;
  m.v_r = 0.9;
  m.delta_f = 0.2;
  m.delta_r = -0.2;
  m.mode = wardfleet_msg_MODE_DRIVING;
  m.battery = 0.8;
  m.last_command_seq = 3;
  m.last_command_applied_ns = 4'990'000'000;
  return m;
}

TEST(Validation, GoodOdometryPasses) { EXPECT_FALSE(Check(GoodOdometry()).has_value()); }

TEST(Validation, OdometryFieldsAreNamed) {
  struct Case {
    void (*corrupt)(wardfleet_msg_RobotOdometry&);
    const char* field;
    const char* reason_part;
  };
  const Case cases[] = {
      {[](auto& m) { m.v_f = kNan; }, "v_f", "NaN"},
      {[](auto& m) { m.v_r = -kInf; }, "v_r", "-inf"},
      {[](auto& m) { m.v_r = 7.0; }, "v_r", "outside"},
      {[](auto& m) { m.delta_f = kInf; }, "delta_f", "+inf"},
      {[](auto& m) { m.delta_r = 4.0; }, "delta_r", "outside"},
      {[](auto& m) { m.battery = 1.5; }, "battery", "outside"},
      {[](auto& m) { m.mode = static_cast<wardfleet_msg_RobotMode>(42); }, "mode", "42"},
      {[](auto& m) { m.stamp_ns = -1; }, "stamp_ns", "negative"},
      {[](auto& m) { m.last_command_applied_ns = m.stamp_ns + 1; }, "last_command_applied_ns",
       "later"},
      {[](auto& m) { m.robot_id[0] = '\0'; }, "robot_id", "empty"},
      {[](auto& m) { std::memset(m.robot_id, 'a', sizeof m.robot_id); }, "robot_id",
       "NUL-terminated"},
  };
  for (const Case& c : cases) {
    auto m = GoodOdometry();
    c.corrupt(m);
    const auto invalid = Check(m);
    ASSERT_TRUE(invalid.has_value()) << c.field;
    EXPECT_EQ(invalid->field, c.field);
    EXPECT_NE(invalid->reason.find(c.reason_part), std::string::npos) << invalid->ToString();
  }
}

TEST(Validation, RobotInfo) {
  wardfleet_msg_RobotInfo m{};
  proto::SetId(m.robot_id, "cart_2");
  m.kind = wardfleet_msg_ROBOT_CART;
  m.length = 1.2;
  m.width = 0.7;
  m.l_f = 0.45;
  m.l_r = 0.45;
  m.emergency_deceleration = 2.0;
  EXPECT_FALSE(Check(m).has_value());
  auto bad = m;
  bad.width = 0.0;
  EXPECT_EQ(Check(bad)->field, "width");
  bad = m;
  bad.l_r = kNan;
  EXPECT_EQ(Check(bad)->field, "l_r");
  bad = m;
  bad.kind = static_cast<wardfleet_msg_RobotKind>(7);
  EXPECT_EQ(Check(bad)->field, "kind");
  bad = m;
  bad.emergency_deceleration = -1.0;
  EXPECT_EQ(Check(bad)->field, "emergency_deceleration");
}

TEST(Validation, DetectionsNameTheElement) {
  wardfleet_msg_Detection d[3]{};
  for (auto& x : d) {
    x.object_class = wardfleet_msg_OBJECT_PERSON;
    x.x = 10;
    x.y = 5;
    x.length = 0.5;
    x.width = 0.5;
    x.cov_xx = x.cov_yy = 0.0009;
  }
  wardfleet_msg_IsnDetections m{};
  proto::SetId(m.isn_id, "isn_01");
  m.stamp_ns = 1;
  m.detections._buffer = d;
  m.detections._length = m.detections._maximum = 3;
  EXPECT_FALSE(Check(m).has_value());
  d[2].y = kNan;
  EXPECT_EQ(Check(m)->field, "detections[2].y");
  d[2].y = 5;
  d[1].cov_xy = 0.001;  // |cov_xy| > sqrt(cov_xx cov_yy): not positive definite
  EXPECT_EQ(Check(m)->field, "detections[1].cov_xy");
  d[1].cov_xy = 0;
  proto::SetId(d[0].robot_id, "bed_1");
  proto::SetId(d[2].robot_id, "bed_1");
  EXPECT_EQ(Check(m)->field, "detections[2].robot_id");
  d[2].robot_id[0] = '\0';
  d[0].length = -1;
  EXPECT_EQ(Check(m)->field, "detections[0].length");
}

TEST(Validation, CloudPoints) {
  wardfleet_msg_Point3f p[2] = {{1, 2, 0.5f}, {1, 2, std::numeric_limits<float>::infinity()}};
  wardfleet_msg_IsnCloud m{};
  proto::SetId(m.isn_id, "isn_01");
  m.origin_z = 3.0;
  m.points._buffer = p;
  m.points._length = m.points._maximum = 2;
  EXPECT_EQ(Check(m)->field, "points[1].z");
  p[1].z = 0.5f;
  EXPECT_FALSE(Check(m).has_value());
  m.origin_x = kNan;
  EXPECT_EQ(Check(m)->field, "origin_x");
}

wardfleet_msg_JobRequest GoodJobRequest() {
  wardfleet_msg_JobRequest m{};
  proto::SetId(m.request_id, "req-1");
  proto::SetId(m.job_id, "t-1");
  m.kind = wardfleet_msg_JOB_PATIENT_TRANSFER;
  m.priority = wardfleet_msg_PRIORITY_STAT;
  proto::SetId(m.requester, "ward 3");
  proto::SetId(m.pickup, "bay_03");
  proto::SetId(m.dropoff, "radiology_01");
  m.has_deadline = true;
  m.deadline = 1.8e9;  // Unix s
  return m;
}

TEST(Validation, GoodJobRequestPasses) {
  EXPECT_FALSE(Check(GoodJobRequest()).has_value());
  // Empty places, requester and job id are the job manager's to name, not a corrupt message.
  wardfleet_msg_JobRequest m = GoodJobRequest();
  m.job_id[0] = m.requester[0] = m.pickup[0] = '\0';
  EXPECT_FALSE(Check(m).has_value());
  // A time without its flag is not read.
  m.has_earliest_start = false;
  m.earliest_start = kNan;
  EXPECT_FALSE(Check(m).has_value());
}

// A relative time ("+45m", "-10m") is an offset from the job's submission: negative ones pass the
// wire check (the job manager then says the deadline has passed), Unix times may not be negative.
TEST(Validation, ARelativeTimeMayBeNegative) {
  wardfleet_msg_JobRequest m = GoodJobRequest();
  m.has_deadline = true;
  m.deadline_relative = true;
  m.deadline = -600.0;
  EXPECT_FALSE(Check(m).has_value());
  m.deadline_relative = false;
  ASSERT_TRUE(Check(m).has_value());
  EXPECT_EQ(Check(m)->field, "deadline");
}

TEST(Validation, JobRequestFieldsAreNamed) {
  struct Case {
    void (*corrupt)(wardfleet_msg_JobRequest&);
    const char* field;
    const char* reason_part;
  };
  const Case cases[] = {
      {[](auto& m) { m.request_id[0] = '\0'; }, "request_id", "empty"},
      {[](auto& m) { std::memset(m.pickup, 'x', sizeof m.pickup); }, "pickup", "NUL"},
      {[](auto& m) { m.kind = static_cast<wardfleet_msg_JobKind>(7); }, "kind", "not a JobKind"},
      {[](auto& m) { m.priority = static_cast<wardfleet_msg_JobPriority>(-1); }, "priority",
       "not a JobPriority"},
      {[](auto& m) { m.deadline = kNan; }, "deadline", "NaN"},
      {[](auto& m) { m.deadline = kInf; }, "deadline", "+inf"},
      {[](auto& m) {
         m.has_earliest_start = true;
         m.earliest_start = -5.0;
       },
       "earliest_start", "outside"},
      {[](auto& m) {
         const unsigned char two = 2;
         std::memcpy(&m.has_deadline, &two, 1);
       },
       "has_deadline", "not a boolean"},
      {[](auto& m) {
         m.deadline_relative = true;
         m.deadline = -2e9;
       },
       "deadline", "outside"},
  };
  for (const Case& c : cases) {
    wardfleet_msg_JobRequest m = GoodJobRequest();
    c.corrupt(m);
    const auto invalid = Check(m);
    ASSERT_TRUE(invalid.has_value()) << c.field;
    EXPECT_EQ(invalid->field, c.field);
    EXPECT_NE(invalid->reason.find(c.reason_part), std::string::npos) << invalid->ToString();
  }
}

TEST(Validation, JobCommandFieldsAreNamed) {
  wardfleet_msg_JobCommand m{};
  proto::SetId(m.command_id, "cmd-1");
  m.kind = wardfleet_msg_COMMAND_CONFIRM;
  proto::SetId(m.actor, "nurse.kim");
  proto::SetId(m.target, "t-1");
  EXPECT_FALSE(Check(m).has_value());
  wardfleet_msg_JobCommand no_target = m;
  no_target.target[0] = '\0';
  EXPECT_EQ(Check(no_target)->field, "target");
  no_target.kind = wardfleet_msg_COMMAND_EMERGENCY_STOP;  // empty: the whole fleet
  EXPECT_FALSE(Check(no_target).has_value());
  wardfleet_msg_JobCommand no_actor = m;
  no_actor.actor[0] = '\0';
  EXPECT_EQ(Check(no_actor)->field, "actor");
  wardfleet_msg_JobCommand bad_kind = m;
  bad_kind.kind = static_cast<wardfleet_msg_JobCommandKind>(9);
  EXPECT_EQ(Check(bad_kind)->field, "kind");
  wardfleet_msg_JobCommand removed = m;
  removed.kind = wardfleet_msg_COMMAND_REMOVED;
  EXPECT_FALSE(Check(removed).has_value());
}

TEST(Validation, FleetAlarmFieldsAreNamed) {
  wardfleet_msg_FleetAlarm m{};
  proto::SetId(m.alarm_id, "serve-a-1/1");
  m.raised_at = 1.8e9;
  proto::SetId(m.robot_id, "bed_1");
  m.open = true;
  m.closed_at = std::numeric_limits<double>::quiet_NaN();  // not read while open
  EXPECT_FALSE(Check(m).has_value());
  wardfleet_msg_FleetAlarm closed = m;
  closed.open = false;
  EXPECT_EQ(Check(closed)->field, "closed_at");
  closed.closed_at = 1.8e9 + 60.0;
  EXPECT_FALSE(Check(closed).has_value());
  wardfleet_msg_FleetAlarm no_id = m;
  no_id.alarm_id[0] = '\0';
  EXPECT_EQ(Check(no_id)->field, "alarm_id");
  wardfleet_msg_FleetAlarm bad_time = m;
  bad_time.raised_at = std::numeric_limits<double>::infinity();
  EXPECT_EQ(Check(bad_time)->field, "raised_at");
}

}  // namespace
}  // namespace wardfleet::server
