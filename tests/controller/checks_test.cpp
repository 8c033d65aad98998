// The one settings check and number formatter (controller/checks.hpp) and the robot catalogue
// (controller/robot_catalogue.hpp).
#include "wardfleet/controller/checks.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "wardfleet/controller/robot_catalogue.hpp"

namespace wardfleet::controller {
namespace {

template <typename F>
std::string Message(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

TEST(Checks, EachNamesTheOwnerTheFieldTheValueAndTheRule) {
  EXPECT_EQ(Message([] { Require(false, "S", "f", 0.25, "expected > 1"); }),
            "S.f = 0.25 is out of range: expected > 1");
  EXPECT_EQ(Message([] { Require(true, "S", "f", 0.25, "expected > 1"); }), "no error");
  EXPECT_EQ(Message([] { RequireIn("S", "f", 3.0, 0.0, 2.0); }),
            "S.f = 3 is out of range: expected [0, 2]");
  EXPECT_EQ(Message([] { RequireIn("S", "f", 0.0, 0.0, 2.0, true, true); }),
            "S.f = 0 is out of range: expected (0, 2)");
  EXPECT_EQ(Message([] { RequireIn("S", "f", 2.0, 0.0, 2.0); }), "no error");
  EXPECT_EQ(Message([] { RequireIn("S", "f", std::nan(""), 0.0, 2.0); }),
            "S.f = nan is out of range: expected [0, 2]");
  EXPECT_EQ(Message([] { RequirePositive("S", "f", std::numeric_limits<double>::infinity()); }),
            "S.f = inf is out of range: expected a positive, finite value");
  const std::vector<double> values{0.5, 7.0};
  EXPECT_EQ(Message([&] { RequireEachIn("S", "v", values, 0.0, 5.0); }),
            "S.v[1] = 7 is out of range: expected [0, 5]");
  const std::vector<double> descending{1.0, 2.0, 1.5};
  EXPECT_EQ(Message([&] { RequireAscendingLengths("S", "l", descending); }),
            "S.l[2] = 1.5 is out of range: expected more than l[1] = 2");
  EXPECT_EQ(Message([] { RequireAscendingLengths("S", "l", std::vector<double>{}); }),
            "S.l is empty: expected one length or more");
}

TEST(Checks, NumbersAreWrittenAsTheMessagesWriteThem) {
  EXPECT_EQ(FormatNumber(0.3), "0.3");
  EXPECT_EQ(FormatNumber(1e-5), "1e-05");
  EXPECT_EQ(FormatNumber(1.0 / 3.0), "0.333333");
  EXPECT_EQ(FormatNumber(1.0 / 3.0, 10), "0.3333333333");
  EXPECT_EQ(FormatFixed(12.0, 1), "12.0");
  EXPECT_EQ(FormatFixed(0.345, 2), "0.34");        // 0.345 is 0.34499... in binary
  EXPECT_EQ(FormatFixed(-1e300, 0).size(), 302u);  // the largest magnitudes fit
  EXPECT_EQ(FormatFixedOrDash(0.345, 2, " m"), "0.34 m");
  EXPECT_EQ(FormatFixedOrDash(std::numeric_limits<double>::infinity(), 2, " m"), "-");
  EXPECT_EQ(FormatFixedOrDash(std::nan(""), 3), "-");
}

TEST(RobotCatalogue, BedsAndCartsAreWrittenOnce) {
  const RobotSpec& bed = Spec(RobotKind::kBed);
  EXPECT_EQ(bed.kind, RobotKind::kBed);
  EXPECT_DOUBLE_EQ(bed.geometry.length, 2.6);
  EXPECT_DOUBLE_EQ(bed.geometry.width, 1.0);
  EXPECT_DOUBLE_EQ(bed.geometry.l_f, 1.2);
  EXPECT_DOUBLE_EQ(bed.geometry.l_r, 1.2);
  EXPECT_DOUBLE_EQ(bed.emergency_deceleration, 1.5);
  EXPECT_TRUE(bed.head_first);
  const RobotSpec& cart = Spec(RobotKind::kCart);
  EXPECT_EQ(cart.kind, RobotKind::kCart);
  EXPECT_DOUBLE_EQ(cart.geometry.length, 1.2);
  EXPECT_DOUBLE_EQ(cart.geometry.width, 0.7);
  EXPECT_DOUBLE_EQ(cart.geometry.l_f, 0.45);
  EXPECT_DOUBLE_EQ(cart.geometry.l_r, 0.45);
  EXPECT_DOUBLE_EQ(cart.emergency_deceleration, 2.0);
  EXPECT_TRUE(cart.head_first);  // planned head first too (docs/fleet.md)
  for (const RobotKind kind : {RobotKind::kBed, RobotKind::kCart}) {
    EXPECT_NO_THROW(Spec(kind).geometry.Validate());
    EXPECT_EQ(ParseRobotKind(ToString(kind)), kind);
  }
  EXPECT_EQ(Message([] { ParseRobotKind("trolley"); }),
            "unknown robot kind 'trolley' (expected bed or cart)");
}

}  // namespace
}  // namespace wardfleet::controller
