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

}  // namespace
}  // namespace wardfleet::server
