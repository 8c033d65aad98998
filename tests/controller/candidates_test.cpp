#include "wardfleet/controller/candidates.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace wardfleet::controller {
namespace {

constexpr double kV = 5.0 / 3.6;

// 40 reference points along +x at y = 0 from x0, heading 0, one step apart at 5 km/h.
std::vector<ReferencePoint> Straight(double x0 = 0.0) {
  std::vector<ReferencePoint> r(40);
  for (int j = 0; j < 40; ++j) r[j] = {x0 + (j + 1) * kV * 0.1, 0.0, 0.0, kV, kV};
  return r;
}

State At(double x, double y) {
  State s;
  s << x, y, 0.0, kV, kV;
  return s;
}

const std::vector<Segment> kCorridor{{Vec2(-5, -2.5), Vec2(60, -2.5)},
                                     {Vec2(-5, 2.5), Vec2(60, 2.5)}};

TEST(CandidateScorer, NothingInTheWayMeansTheReferenceAlone) {
  CandidateScorer scorer({}, {});
  const auto ref = Straight();
  const std::vector<Obstacle> beside{Obstacle::Box(1, Pose2{3.0, 2.0, 0.0}, 1.0, 0.4)};
  scorer.Prepare(At(0, 0), ref, beside, kCorridor, true, true);
  EXPECT_EQ(scorer.num_candidates(), 1);
  EXPECT_EQ(scorer.shift(0), 0.0);
}

TEST(CandidateScorer, ABlockingBoxGivesTheGapThatFitsAtThePassClearance) {
  // Box across y in [-1.9, 0.1] (2 m long at 90 degrees, centre y = -0.9): the left gap is
  // [0.1, 2.5], 2.4 m for a 1.0 m wide bed. Nearest the reference with 0.5 m from the box:
  // 0.1 + 0.5 + 0.5 = 1.1. The right gap, [-2.5, -1.9], cannot take the bed.
  MpcSettings s;
  CandidateScorer scorer({}, s);
  const auto ref = Straight();
  const std::vector<Obstacle> box{Obstacle::Box(1, Pose2{4.0, -0.9, M_PI / 2}, 2.0, 0.8)};
  scorer.Prepare(At(0, 0), ref, box, kCorridor, true, true);
  ASSERT_EQ(scorer.num_candidates(), 2);
  EXPECT_NEAR(scorer.shift(1), 0.1 + s.pass_clearance + 0.5, 1e-9);
  EXPECT_EQ(scorer.side(1), 1);
  // The shifted reference holds the shift beside the box and returns to the reference after it.
  const auto shifted = scorer.reference(1);
  for (std::size_t j = 0; j < shifted.size(); ++j) {
    if (std::abs(shifted[j].x - 4.0) < 0.3) {
      EXPECT_NEAR(shifted[j].y, scorer.shift(1), 1e-9);
    }
    EXPECT_GE(shifted[j].y, 0.0);
    EXPECT_LE(shifted[j].y, scorer.shift(1) + 1e-9);
    EXPECT_EQ(shifted[j].heading, ref[j].heading);
  }
}

TEST(CandidateScorer, ANarrowGapIsTakenThroughItsMiddle) {
  // Box across y in [-1.9, 0.7]: left gap [0.7, 2.5] = 1.8 m, too narrow for 0.5 m either side of
  // the 1.0 m bed but wide enough for min_gap_clearance: the middle, y = 1.6.
  CandidateScorer scorer({}, {});
  const std::vector<Obstacle> box{Obstacle::Box(1, Pose2{4.0, -0.6, M_PI / 2}, 2.6, 0.8)};
  scorer.Prepare(At(0, 0), Straight(), box, kCorridor, true, true);
  ASSERT_EQ(scorer.num_candidates(), 2);
  EXPECT_NEAR(scorer.shift(1), 1.6, 1e-9);
}

TEST(CandidateScorer, NoGapMeansNoWayRound) {
  // A box filling the corridor but for 0.5 m: the bed does not fit either side.
  CandidateScorer scorer({}, {});
  const std::vector<Obstacle> wall_of_beds{Obstacle::Box(1, Pose2{4.0, 0.0, M_PI / 2}, 4.0, 0.8)};
  scorer.Prepare(At(0, 0), Straight(), wall_of_beds, kCorridor, true, true);
  EXPECT_EQ(scorer.num_candidates(), 1);
}

TEST(CandidateScorer, AMovingObstacleIsJudgedWhereItWillBe) {
  // A person at (4, 3) walking -y at 1 m/s crosses the reference about when the robot gets there
  // (x = 4 at t ~ 2.9 s, the person at y ~ 0.1): blocking with prediction, not without.
  const std::vector<Obstacle> person{
      Obstacle::Box(1, Pose2{4.0, 3.0, 0.0}, 0.5, 0.5, Vec2(0.0, -1.0))};
  const std::vector<Segment> open;
  CandidateScorer predicted({}, {});
  predicted.Prepare(At(0, 0), Straight(), person, open, true, true);
  EXPECT_GE(predicted.num_candidates(), 2);
  CandidateScorer held({}, {});
  held.Prepare(At(0, 0), Straight(), person, open, false, true);
  EXPECT_EQ(held.num_candidates(), 1);
}

TEST(CandidateScorer, ACollisionAlongTheWayCostsMoreThanTheDetour) {
  // Scored on the reference itself (footprints through the box) against the shifted path.
  CandidateScorer scorer({}, {});
  const auto ref = Straight();
  const std::vector<Obstacle> box{Obstacle::Box(1, Pose2{4.0, -0.9, M_PI / 2}, 2.0, 0.8)};
  scorer.Prepare(At(0, 0), ref, box, kCorridor, true, true);
  ASSERT_EQ(scorer.num_candidates(), 2);
  std::vector<State> on_ref(20);
  std::vector<State> on_shift(20);
  for (int i = 0; i < 20; ++i) {
    on_ref[i] << ref[i].x, ref[i].y, 0.0, kV, kV;
    const ReferencePoint& p = scorer.reference(1)[i];
    on_shift[i] << p.x, p.y, 0.0, kV, kV;
  }
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(40);
  EXPECT_GT(scorer.Score(0, on_ref, z), scorer.Score(1, on_shift, z));
}

}  // namespace
}  // namespace wardfleet::controller
