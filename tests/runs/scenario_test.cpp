#include "wardfleet/runs/scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#ifndef WARDFLEET_SOURCE_DIR
#define WARDFLEET_SOURCE_DIR "."
#endif

namespace wardfleet::runs {
namespace {

using controller::Variant;
using HeadingMode = ReferenceSpec::HeadingMode;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kRefSpeed = 5.0 / 3.6;  // 5 km/h

std::string ScenarioPath(const std::string& file) {
  return std::string(WARDFLEET_SOURCE_DIR) + "/scenarios/" + file;
}

// The message ParseScenario throws for `text` (or a marker when it does not throw), with
// "bad.yaml" standing in for the file name.
std::string ErrorOf(const std::string& text) {
  try {
    ParseScenario(text, "bad.yaml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no error>";
}

::testing::AssertionResult Contains(const std::string& message, const std::string& part) {
  if (message.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << message << "' does not contain '" << part << "'";
}

// --- The shipped scenarios
// ------------------------------------------------------------------------

TEST(ScenarioFiles, PaperAStraightCorridor) {
  const Scenario s = LoadScenario(ScenarioPath("paper_a_straight_corridor.yaml"));
  EXPECT_EQ(s.name, "paper_a_straight_corridor");
  EXPECT_EQ(s.source_path, ScenarioPath("paper_a_straight_corridor.yaml"));
  ASSERT_EQ(s.walls.size(), 2u);
  EXPECT_EQ(s.walls[0].front(), Vec2(-5.0, -2.5));
  EXPECT_EQ(s.walls[1].back(), Vec2(45.0, 2.5));
  ASSERT_EQ(s.WallSegments().size(), 2u);
  ASSERT_EQ(s.reference.polyline.size(), 2u);
  EXPECT_EQ(s.reference.polyline.back(), Vec2(40.0, 0.0));
  EXPECT_EQ(s.reference.heading_mode, HeadingMode::kFixed);
  EXPECT_DOUBLE_EQ(s.reference.fixed_heading, 0.0);
  EXPECT_NEAR(s.reference.speed, kRefSpeed, 1e-6);
  EXPECT_NEAR(s.start_state[controller::kVf], kRefSpeed, 1e-6);
  EXPECT_NEAR(s.start_state[controller::kVr], kRefSpeed, 1e-6);
  EXPECT_EQ(s.start_state.head<3>(), Eigen::Vector3d::Zero());
  EXPECT_EQ(s.start_input, controller::Input::Zero());
  ASSERT_EQ(s.obstacles.size(), 2u);
  const ObstacleSpec& o1 = s.obstacles[0];
  EXPECT_EQ(o1.name, "O1");
  EXPECT_EQ(o1.obstacle.id, 1);
  EXPECT_DOUBLE_EQ(o1.obstacle.pose.x, 12.0);
  EXPECT_DOUBLE_EQ(o1.obstacle.pose.y, 0.9);
  EXPECT_NEAR(o1.obstacle.pose.heading, std::numbers::pi / 3.0, 1e-12);  // 60 deg
  EXPECT_EQ(o1.obstacle.velocity, Vec2::Zero());
  EXPECT_DOUBLE_EQ(o1.appear_time, 0.0);
  EXPECT_TRUE(std::isinf(o1.disappear_time));
  // A 2.0 x 0.8 box around its own origin: vertices at (+-1, +-0.4).
  ASSERT_EQ(o1.obstacle.shape.size(), 4);
  EXPECT_NEAR(o1.obstacle.shape.vertex(1).x(), 1.0, 1e-12);
  EXPECT_NEAR(o1.obstacle.shape.vertex(1).y(), 0.4, 1e-12);
  EXPECT_DOUBLE_EQ(s.obstacles[1].obstacle.pose.y, -0.9);
  EXPECT_DOUBLE_EQ(s.end.max_time, 40.0);
  EXPECT_TRUE(s.end.reach_reference_end);
  EXPECT_EQ(s.plant.substeps, 100);
  EXPECT_EQ(s.controller.variant, Variant::kProposed);
  EXPECT_DOUBLE_EQ(s.robot.l_f, 1.2);
  EXPECT_DOUBLE_EQ(s.robot.length, 2.6);
  EXPECT_DOUBLE_EQ(s.robot.width, 1.0);
}

TEST(ScenarioFiles, PaperBTurningCorridor) {
  const Scenario s = LoadScenario(ScenarioPath("paper_b_turning_corridor.yaml"));
  ASSERT_EQ(s.walls.size(), 2u);
  ASSERT_EQ(s.walls[0].size(), 3u);
  EXPECT_EQ(s.walls[0][1], Vec2(32.0, -2.0));
  EXPECT_EQ(s.walls[1][1], Vec2(28.0, 2.0));
  EXPECT_EQ(s.WallSegments().size(), 4u);
  ASSERT_EQ(s.reference.polyline.size(), 3u);
  EXPECT_EQ(s.reference.polyline[1], Vec2(30.0, 0.0));
  EXPECT_EQ(s.reference.polyline[2], Vec2(30.0, 25.0));
  EXPECT_DOUBLE_EQ(s.reference.fillet_radius, 2.0);
  EXPECT_EQ(s.reference.heading_mode, HeadingMode::kTangent);
  ASSERT_EQ(s.obstacles.size(), 2u);
  EXPECT_NEAR(s.obstacles[0].obstacle.pose.heading, 90.0 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(s.obstacles[0].obstacle.pose.x, 11.0);
  const ObstacleSpec& walker = s.obstacles[1];
  EXPECT_EQ(walker.obstacle.id, 2);
  EXPECT_DOUBLE_EQ(walker.obstacle.pose.x, 29.0);
  EXPECT_DOUBLE_EQ(walker.obstacle.pose.y, 2.0);
  EXPECT_NEAR(walker.obstacle.pose.heading, 90.0 * kDeg, 1e-12);
  EXPECT_EQ(walker.obstacle.velocity, Vec2(0.0, 0.4));
  EXPECT_DOUBLE_EQ(walker.obstacle.turn_rate, 0.0);
  EXPECT_DOUBLE_EQ(walker.appear_time, 0.0);
  EXPECT_TRUE(std::isinf(walker.disappear_time));
  EXPECT_NEAR(walker.obstacle.shape.BoundingRadius(), 0.3 * std::sqrt(2.0), 1e-12);  // 0.6 square
  EXPECT_DOUBLE_EQ(s.end.max_time, 60.0);
  EXPECT_EQ(s.controller.variant, Variant::kProposed);
}

TEST(ScenarioFiles, PaperCComparison) {
  const Scenario s = LoadScenario(ScenarioPath("paper_c_comparison.yaml"));
  EXPECT_DOUBLE_EQ(s.start_state[controller::kX], 0.0);
  EXPECT_DOUBLE_EQ(s.start_state[controller::kY], -1.5);
  EXPECT_DOUBLE_EQ(s.start_state[controller::kTheta], 0.0);
  EXPECT_EQ(s.reference.heading_mode, HeadingMode::kFixed);
  EXPECT_EQ(s.walls[0].back(), Vec2(35.0, -2.5));
  EXPECT_EQ(s.reference.polyline.back(), Vec2(30.0, 0.0));
  ASSERT_EQ(s.obstacles.size(), 2u);
  EXPECT_DOUBLE_EQ(s.obstacles[0].obstacle.pose.x, 6.0);
  EXPECT_DOUBLE_EQ(s.obstacles[0].obstacle.pose.y, 0.6);
  const ObstacleSpec& crosser = s.obstacles[1];
  EXPECT_DOUBLE_EQ(crosser.appear_time, 5.0);
  EXPECT_DOUBLE_EQ(crosser.disappear_time, 17.5);  // 5 + (2.2 - -2.8) / 0.4
  EXPECT_DOUBLE_EQ(crosser.obstacle.pose.x, 16.0);
  EXPECT_DOUBLE_EQ(crosser.obstacle.pose.y, 2.2);
  EXPECT_DOUBLE_EQ(crosser.obstacle.pose.heading, 0.0);
  EXPECT_EQ(crosser.obstacle.velocity, Vec2(0.0, -0.4));
  // Its state is given at its appear time: 12.5 s later the centre is 5 m lower, at y = -2.8.
  EXPECT_NEAR(controller::PredictPose(crosser.obstacle, 17.5 - 5.0).y, -2.8, 1e-12);
  EXPECT_DOUBLE_EQ(s.end.max_time, 40.0);
  EXPECT_EQ(s.controller.variant, Variant::kProposed);
}

// The shipped files change nothing in Table I (paper-scenarios.md: "Table I unchanged").
TEST(ScenarioFiles, ControllerIsTableI) {
  for (const char* file : {"paper_a_straight_corridor.yaml", "paper_b_turning_corridor.yaml",
                           "paper_c_comparison.yaml"}) {
    SCOPED_TRACE(file);
    const controller::MpcSettings c = LoadScenario(ScenarioPath(file)).controller;
    const controller::MpcSettings table_i;
    EXPECT_EQ(c.horizon_steps, 20);
    EXPECT_EQ(c.control_steps, 10);
    EXPECT_DOUBLE_EQ(c.sample_time, 0.1);
    EXPECT_EQ(c.q_diag, table_i.q_diag);
    EXPECT_EQ(c.r_diag, table_i.r_diag);
    EXPECT_EQ(c.u_max, table_i.u_max);
    EXPECT_EQ(c.u_min, table_i.u_min);
    EXPECT_EQ(c.du_max, table_i.du_max);
    EXPECT_EQ(c.du_min, table_i.du_min);
    EXPECT_DOUBLE_EQ(c.wheel_speed_max, 1.4);
    EXPECT_DOUBLE_EQ(c.wheel_speed_min, -0.1);
    EXPECT_DOUBLE_EQ(c.a_obs, 3.0);
    EXPECT_DOUBLE_EQ(c.b_boundary, 1.1);
  }
}

// The format document's complete example must load: it is what people copy from.
TEST(ScenarioFiles, FormatDocumentExampleLoads) {
  std::ifstream in(std::string(WARDFLEET_SOURCE_DIR) + "/docs/scenario-format.md");
  ASSERT_TRUE(in) << "docs/scenario-format.md not found under " << WARDFLEET_SOURCE_DIR;
  std::stringstream doc;
  doc << in.rdbuf();
  const std::string text = doc.str();
  const std::string fence = "```yaml\n";
  const std::size_t begin = text.find(fence);
  ASSERT_NE(begin, std::string::npos);
  const std::size_t end = text.find("```", begin + fence.size());
  ASSERT_NE(end, std::string::npos);
  const Scenario s =
      ParseScenario(text.substr(begin + fence.size(), end - begin - fence.size()), "example");
  EXPECT_EQ(s.name, "example_turn");
  ASSERT_EQ(s.obstacles.size(), 3u);
  EXPECT_NEAR(s.obstacles[2].obstacle.turn_rate, 5.0 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(s.obstacles[2].appear_time, 3.0);
  EXPECT_EQ(s.controller.u_max, controller::MpcSettings().u_max);
}

// --- Defaults and overrides ---------------------------------------------------------------------

TEST(ParseScenario, MinimalFileTakesDefaults) {
  const Scenario s =
      ParseScenario("reference:\n  polyline: [[0, 0], [3, 4]]\n", "dir/minimal.yaml");
  EXPECT_EQ(s.name, "minimal");  // the file's stem
  EXPECT_EQ(s.source_path, "");
  EXPECT_TRUE(s.walls.empty());
  EXPECT_TRUE(s.obstacles.empty());
  EXPECT_EQ(s.reference.heading_mode, HeadingMode::kTangent);
  EXPECT_DOUBLE_EQ(s.reference.fillet_radius, 0.0);
  EXPECT_DOUBLE_EQ(s.reference.speed, kRefSpeed);
  // Start: at rest on the first point, facing along the first leg.
  EXPECT_DOUBLE_EQ(s.start_state[controller::kTheta], std::atan2(4.0, 3.0));
  EXPECT_DOUBLE_EQ(s.start_state[controller::kVf], 0.0);
  EXPECT_DOUBLE_EQ(s.end.max_time, 60.0);
  EXPECT_EQ(s.plant.substeps, 100);
  EXPECT_EQ(s.controller.horizon_steps, 20);
}

TEST(ParseScenario, ControllerOverridesAreSiAndLowerLimitsFollowUpperOnes) {
  const Scenario s = ParseScenario(R"(reference: {polyline: [[0, 0], [10, 0]]}
controller:
  variant: plain
  horizon_steps: 30
  u_max: [2.0, 2.0, 0.5, 0.5]
  du_max: [0.5, 0.5, 0.1, 0.1]
  du_min: [-0.4, -0.4, -0.1, -0.1]
  q_diag: [1, 1, 1, 1, 1]
  collision_penalty: 1e5
start: {delta_f_deg: 20, delta_r_deg: -28.6}
)",
                                   "ok.yaml");
  EXPECT_EQ(s.controller.variant, Variant::kPlain);
  EXPECT_EQ(s.controller.horizon_steps, 30);
  EXPECT_EQ(s.controller.u_min, -s.controller.u_max);              // symmetric by default
  EXPECT_DOUBLE_EQ(s.controller.u_max[controller::kDeltaF], 0.5);  // radians
  EXPECT_DOUBLE_EQ(s.controller.du_min[0], -0.4);
  EXPECT_DOUBLE_EQ(s.controller.collision_penalty, 1e5);
  EXPECT_NEAR(s.start_input[controller::kDeltaF], 20.0 * kDeg, 1e-12);
}

TEST(ParseScenario, FilletThatExactlyFillsItsLegsIsAccepted) {
  // A 90 deg corner with radius 2 uses 2 m of each leg; the first leg is exactly 2 m.
  const Scenario s = ParseScenario(
      "reference: {polyline: [[0, 0], [2, 0], [2, 10]], fillet_radius: 2}\n", "ok.yaml");
  EXPECT_DOUBLE_EQ(s.reference.fillet_radius, 2.0);
}

TEST(ParseScenario, PolygonObstacleAndCvtrFields) {
  const Scenario s = ParseScenario(R"(reference: {polyline: [[0, 0], [10, 0]]}
obstacles:
  - polygon: [[0, 0], [0, 1], [1, 0]]   # clockwise is fine
    pose: {x: 5, y: 1}
    velocity: [0.5, 0]
    turn_rate_deg: 10
    appear: 1
    disappear: 2
)",
                                   "ok.yaml");
  ASSERT_EQ(s.obstacles.size(), 1u);
  EXPECT_EQ(s.obstacles[0].name, "O1");
  EXPECT_EQ(s.obstacles[0].obstacle.shape.size(), 3);
  EXPECT_NEAR(s.obstacles[0].obstacle.turn_rate, 10.0 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(s.obstacles[0].disappear_time, 2.0);
}

// --- Malformed input: one test per kind, each checking file:line and the message ---------------

TEST(ScenarioErrors, YamlSyntaxError) {
  const std::string message = ErrorOf(
      "reference:\n"
      "  polyline: [[0, 0], [10, 0]\n"  // line 2: the flow list is never closed
      "end: {max_time: 5}\n");
  // yaml-cpp notices the missing ']' where the next line starts a mapping key.
  EXPECT_TRUE(Contains(message, "bad.yaml:3: YAML syntax error: end of sequence flow not found"));
}

TEST(ScenarioErrors, BadIndentationIsASyntaxErrorWithItsLine) {
  const std::string message = ErrorOf(
      "name: x\n"
      "  description: y\n");  // line 2
  EXPECT_TRUE(Contains(message, "bad.yaml:2: YAML syntax error"));
}

TEST(ScenarioErrors, UnknownTopLevelKey) {
  const std::string message = ErrorOf(
      "reference: {polyline: [[0, 0], [10, 0]]}\n"
      "obstacels: []\n");
  EXPECT_TRUE(Contains(message, "bad.yaml:2: unknown key 'obstacels' at top level"));
  EXPECT_TRUE(Contains(message, "did you mean 'obstacles'?"));
}

TEST(ScenarioErrors, UnknownKeyInsideObstacle) {
  const std::string message = ErrorOf(R"(reference: {polyline: [[0, 0], [10, 0]]}
obstacles:
  - name: cart
    box: {length: 1, width: 1}
    pose: {x: 5, y: 0}
    velocty: [0, 1]
)");
  EXPECT_TRUE(Contains(message, "bad.yaml:6: unknown key 'velocty' in obstacle 'cart'"));
  EXPECT_TRUE(Contains(message, "did you mean 'velocity'?"));
}

TEST(ScenarioErrors, DuplicateKey) {
  const std::string message = ErrorOf(
      "reference: {polyline: [[0, 0], [10, 0]]}\n"
      "end: {max_time: 5}\n"
      "end: {max_time: 6}\n");
  EXPECT_TRUE(
      Contains(message, "bad.yaml:3: duplicate key 'end' at top level (first given on line 2)"));
}

TEST(ScenarioErrors, MissingRequiredReference) {
  const std::string message = ErrorOf(
      "name: no_reference\n"
      "walls: [[[0, 0], [1, 0]]]\n");
  EXPECT_TRUE(Contains(message, "bad.yaml:1: missing required key 'reference' at top level"));
}

TEST(ScenarioErrors, MissingRequiredKeyInsideASection) {
  const std::string message = ErrorOf(
      "name: x\n"
      "reference:\n"
      "  speed: 1.0\n");
  EXPECT_TRUE(Contains(message, "bad.yaml:3: missing required key 'polyline' in reference"));
}

TEST(ScenarioErrors, StringWhereANumberGoes) {
  const std::string message = ErrorOf(
      "reference:\n"
      "  polyline: [[0, 0], [10, 0]]\n"
      "  speed: fast\n");
  EXPECT_TRUE(Contains(message, "bad.yaml:3: reference.speed: expected a number, got 'fast'"));
}

TEST(ScenarioErrors, QuotedNumberIsAString) {
  const std::string message = ErrorOf(
      "reference:\n"
      "  polyline: [[0, 0], [10, 0]]\n"
      "  speed: \"1.0\"\n");
  EXPECT_TRUE(Contains(message, "bad.yaml:3: reference.speed: expected a number, got the quoted"));
}

TEST(ScenarioErrors, FractionWhereAnIntegerGoes) {
  const std::string message = ErrorOf(
      "reference: {polyline: [[0, 0], [10, 0]]}\n"
      "controller: {horizon_steps: 2.5}\n");
  EXPECT_TRUE(
      Contains(message, "bad.yaml:2: controller.horizon_steps: expected an integer, got '2.5'"));
}

TEST(ScenarioErrors, NegativeBoxLength) {
  const std::string message = ErrorOf(R"(reference: {polyline: [[0, 0], [10, 0]]}
obstacles:
  - name: O1
    box:
      length: -2
      width: 0.8
    pose: {x: 5, y: 0}
)");
  EXPECT_TRUE(Contains(message, "bad.yaml:5: obstacle 'O1': box.length must be > 0, got -2"));
}

TEST(ScenarioErrors, NonConvexPolygon) {
  // A square with a notch: the vertex (1, 0.5) dents the right side inwards.
  const std::string message = ErrorOf(R"(reference: {polyline: [[0, 0], [10, 0]]}
obstacles:
  - name: notched
    pose: {x: 5, y: 0}
    polygon: [[0, 0], [2, 0], [1, 0.5], [2, 1], [0, 1]]
)");
  EXPECT_TRUE(Contains(message, "bad.yaml:5: obstacle 'notched': polygon: "));
  EXPECT_TRUE(Contains(message, "not strictly convex at vertex 2 (1, 0.5)"));
}

TEST(ScenarioErrors, ReferenceWithFewerThanTwoDistinctPoints) {
  const std::string message = ErrorOf(
      "reference:\n"
      "  polyline: [[1, 1], [1, 1], [1, 1]]\n");
  EXPECT_TRUE(
      Contains(message, "bad.yaml:2: reference.polyline needs at least 2 distinct points, got 1"));
  EXPECT_TRUE(Contains(ErrorOf("reference:\n  polyline: [[1, 1]]\n"),
                       "bad.yaml:2: reference.polyline needs at least 2 distinct points, got 1"));
}

TEST(ScenarioErrors, RepeatedConsecutiveReferencePoint) {
  const std::string message = ErrorOf(
      "reference:\n"
      "  polyline:\n"
      "    - [0, 0]\n"
      "    - [5, 0]\n"
      "    - [5, 0]\n"  // line 5
      "    - [5, 5]\n");
  EXPECT_TRUE(Contains(message, "bad.yaml:5: reference.polyline: point 2 (5, 0) repeats point 1"));
}

TEST(ScenarioErrors, FilletThatDoesNotFit) {
  // The 90 deg corner at (1, 0) needs r tan(45 deg) = 2 m of the 1 m first leg.
  const std::string message = ErrorOf(
      "reference:\n"
      "  polyline: [[0, 0], [1, 0], [1, 10]]\n"
      "  fillet_radius: 2\n");
  EXPECT_TRUE(Contains(message, "bad.yaml:3: reference.fillet_radius = 2 does not fit: "));
  EXPECT_TRUE(Contains(message, "the fillet at point 1 (1, 0) (turn 90 deg) needs 2 m"));
  EXPECT_TRUE(Contains(message, "which is only 1 m long"));
}

TEST(ScenarioErrors, TwoFilletsThatOverlapOnAMiddleLeg) {
  // Two 90 deg corners 3 m apart each need 2 m of the middle leg.
  const std::string message = ErrorOf(
      "reference:\n"
      "  polyline: [[0, 0], [10, 0], [10, 3], [20, 3]]\n"
      "  fillet_radius: 2\n");
  EXPECT_TRUE(Contains(message, "bad.yaml:3: reference.fillet_radius = 2 does not fit"));
  EXPECT_TRUE(Contains(message, "of the leg between them, which is only 3 m long"));
}

TEST(ScenarioErrors, NanAndInfinity) {
  EXPECT_TRUE(Contains(ErrorOf("reference:\n"
                               "  polyline: [[0, 0], [10, .nan]]\n"),
                       "bad.yaml:2: reference.polyline[1][1] must be a finite number, got .nan"));
  EXPECT_TRUE(Contains(ErrorOf("reference: {polyline: [[0, 0], [10, 0]]}\n"
                               "end:\n"
                               "  max_time: .inf\n"),
                       "bad.yaml:3: end.max_time must be a finite number, got .inf"));
  EXPECT_TRUE(Contains(ErrorOf("reference: {polyline: [[0, 0], [10, 0]]}\n"
                               "obstacles:\n"
                               "  - {box: {length: 1, width: 1}, pose: {x: 1, y: 1},\n"
                               "     disappear: -.inf}\n"),
                       "bad.yaml:4: obstacle 'O1': disappear must be a finite number, got -.inf"));
}

TEST(ScenarioErrors, UnknownVariant) {
  const std::string message = ErrorOf(
      "reference: {polyline: [[0, 0], [10, 0]]}\n"
      "controller:\n"
      "  variant: fast\n");
  EXPECT_TRUE(
      Contains(message, "bad.yaml:3: controller.variant: unknown controller variant 'fast'"));
}

TEST(ScenarioErrors, ControllerValueOutOfRange) {
  const std::string message = ErrorOf(
      "reference: {polyline: [[0, 0], [10, 0]]}\n"
      "controller:\n"
      "  sample_time: 0.1\n"
      "  horizon_steps: 0\n");
  // The field is named as MpcSettings::Validate names it, at the key's line.
  EXPECT_TRUE(Contains(message, "bad.yaml:4: controller: MpcSettings.horizon_steps = 0"));
  EXPECT_TRUE(Contains(message, "out of range"));
}

TEST(ScenarioErrors, ControllerValueMadeInvalidByAnotherOverride) {
  // control_steps keeps its default 10, which no longer fits N_p = 5: the message points at the
  // controller section, since control_steps is not in the file.
  const std::string message = ErrorOf(
      "reference: {polyline: [[0, 0], [10, 0]]}\n"
      "controller:\n"
      "  horizon_steps: 5\n");
  EXPECT_TRUE(Contains(message, "bad.yaml:3: controller: MpcSettings.control_steps = 10"));
}

TEST(ScenarioErrors, RobotValueOutOfRange) {
  const std::string message = ErrorOf(
      "reference: {polyline: [[0, 0], [10, 0]]}\n"
      "robot:\n"
      "  l_f: 1.2\n"
      "  width: 0\n");
  EXPECT_TRUE(Contains(message, "bad.yaml:4: robot: VehicleGeometry.width = 0 is out of range"));
}

TEST(ScenarioErrors, UnknownHeadingMode) {
  EXPECT_TRUE(Contains(ErrorOf("reference:\n"
                               "  polyline: [[0, 0], [10, 0]]\n"
                               "  heading: along\n"),
                       "bad.yaml:3: reference.heading: unknown heading mode 'along'"));
  // Radians are not a heading key: fixed headings are given in degrees.
  EXPECT_TRUE(Contains(ErrorOf("reference:\n"
                               "  polyline: [[0, 0], [10, 0]]\n"
                               "  heading: {fixed: 0}\n"),
                       "bad.yaml:3: unknown key 'fixed' in reference.heading"));
}

TEST(ScenarioErrors, AppearAfterDisappear) {
  const std::string message = ErrorOf(R"(reference: {polyline: [[0, 0], [10, 0]]}
obstacles:
  - name: ghost
    box: {length: 1, width: 1}
    pose: {x: 5, y: 0}
    appear: 8
    disappear: 3
)");
  EXPECT_TRUE(Contains(message,
                       "bad.yaml:7: obstacle 'ghost': disappear (3 s) must be after appear (8 s)"));
}

TEST(ScenarioErrors, StartSteeringOutsideTheControllerLimits) {
  const std::string message = ErrorOf(
      "reference: {polyline: [[0, 0], [10, 0]]}\n"
      "start:\n"
      "  delta_r_deg: 95\n");
  EXPECT_TRUE(Contains(message,
                       "bad.yaml:3: start.delta_r_deg = 95 is outside the controller's "
                       "steering limits [-90, 90] deg"));
}

TEST(ScenarioErrors, WrongShapeOfSection) {
  EXPECT_TRUE(Contains(ErrorOf("reference: [[0, 0], [10, 0]]\n"),
                       "bad.yaml:1: reference: expected a mapping of keys, got a list of 2 items"));
  EXPECT_TRUE(
      Contains(ErrorOf("reference: {polyline: [[0, 0], [10, 0, 3]]}\n"),
               "bad.yaml:1: reference.polyline[1]: expected a point [x, y], got a list of 3"));
  EXPECT_TRUE(Contains(ErrorOf("- 1\n- 2\n"), "bad.yaml:1: the scenario: expected a mapping"));
  EXPECT_TRUE(Contains(ErrorOf(""), "bad.yaml:1: the file is empty"));
}

TEST(ScenarioErrors, MissingFileNamesThePath) {
  const std::string path = "/nonexistent/dir/no_such_scenario.yaml";
  try {
    LoadScenario(path);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(Contains(e.what(), path + ": cannot open scenario file"));
  }
}

TEST(ScenarioErrors, LoadScenarioReportsThePathItWasGiven) {
  // Errors from a real file carry its path (here a shipped file read as the wrong thing: a
  // directory).
  const std::string dir = std::string(WARDFLEET_SOURCE_DIR) + "/scenarios";
  try {
    LoadScenario(dir);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_TRUE(Contains(e.what(), dir + ": "));
  }
}

// --- Fleet scenarios (docs/scenario-format.md, "Fleet scenarios") ----------------------------

TEST(ParseFleetScenario, PlacesAndPosesAndDefaults) {
  const Scenario s = ParseScenario(
      "robots:\n"
      "  - {id: a, start: parking_01, goal: {x: 30, y: 17.45, heading_deg: 180}}\n"
      "  - {id: b, kind: cart, start: {x: 40, y: 17.45}, goal: bay_05, depart: 2.5}\n",
      "fleet.yaml");
  ASSERT_TRUE(s.is_fleet());
  ASSERT_EQ(s.robots.size(), 2u);
  EXPECT_EQ(s.robots[0].kind, "bed");
  EXPECT_EQ(s.robots[0].start_place, "parking_01");
  EXPECT_NEAR(s.robots[0].goal.heading, M_PI, 1e-12);
  EXPECT_EQ(s.robots[1].kind, "cart");
  EXPECT_EQ(s.robots[1].goal_place, "bay_05");
  EXPECT_DOUBLE_EQ(s.robots[1].depart_time, 2.5);
  EXPECT_TRUE(s.facility_path.empty());  // the built-in ward
}

TEST(ParseFleetScenario, BadFilesAreNamedWithTheirLine) {
  EXPECT_TRUE(Contains(ErrorOf("robots:\n  - {id: a, start: parking_1, goal: bay_05}\n"),
                       "bad.yaml:2: robots[0].start: unknown place 'parking_1'"));
  EXPECT_TRUE(Contains(ErrorOf("robots:\n  - {id: a, start: parking_1, goal: bay_05}\n"),
                       "closest: parking_01"));
  EXPECT_TRUE(Contains(ErrorOf("robots:\n  - {id: a, kind: trolley, start: parking_01, "
                               "goal: bay_05}\n"),
                       "kind must be bed or cart, got 'trolley'"));
  EXPECT_TRUE(Contains(ErrorOf("robots:\n  - {id: a, start: parking_01, goal: bay_05}\n"
                               "  - {id: a, start: parking_02, goal: bay_06}\n"),
                       "robot id 'a' is used twice"));
  EXPECT_TRUE(Contains(ErrorOf("reference: {polyline: [[0, 0], [1, 0]]}\n"
                               "robots:\n  - {id: a, start: parking_01, goal: bay_05}\n"),
                       "bad.yaml:1: 'reference' belongs to a single-robot scenario"));
  EXPECT_TRUE(Contains(ErrorOf("robots: []\n"), "needs at least one robot"));
  EXPECT_TRUE(Contains(ErrorOf("facility: nowhere.yaml\nrobots:\n  - {id: a, start: parking_01, "
                               "goal: bay_05}\n"),
                       "bad.yaml:1: facility:"));
}

}  // namespace
}  // namespace wardfleet::runs
