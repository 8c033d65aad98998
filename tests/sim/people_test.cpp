// Simulated people: they walk the walkways and give way to a robot in their path.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "wardfleet/controller/types.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/sim/people.hpp"

namespace wardfleet::sim {
namespace {

TEST(Person, GivesWayToARobotInItsPathAndOnlyThen) {
  const Walkways walkways(map::DefaultFacility());
  Person p(walkways, 3);
  p.Advance(0.5);  // on a leg, with a heading
  const controller::Vec2 at = p.position();
  const controller::Vec2 ahead(std::cos(p.heading()), std::sin(p.heading()));
  // A cart 1.2 m ahead (its near edge 0.6 m away): in the path.
  const controller::Vec2 c = at + 1.2 * ahead;
  const std::vector<controller::ConvexPolygon> in_path = {controller::ConvexPolygon::Rectangle(
      {c.x(), c.y(), p.heading() + M_PI / 2}, 1.2, 0.7)};
  EXPECT_TRUE(p.WouldWalkInto(in_path));
  // The same cart behind the person, or 3 m ahead: not in the way.
  const controller::Vec2 b = at - 1.2 * ahead, f = at + 3.0 * ahead;
  const std::vector<controller::ConvexPolygon> clear = {
      controller::ConvexPolygon::Rectangle({b.x(), b.y(), p.heading()}, 1.2, 0.7),
      controller::ConvexPolygon::Rectangle({f.x(), f.y(), p.heading()}, 1.2, 0.7)};
  EXPECT_FALSE(p.WouldWalkInto(clear));
  EXPECT_FALSE(p.WouldWalkInto({}));
}

// WalkOn: a person with a cart standing across its path waits (for up to 5 s), then turns back the
// way it came; with the path clear it walks as Advance does.
TEST(Person, WaitsForARobotInItsPathForAtMostMaxWaitThenTurnsBack) {
  const Walkways walkways(map::DefaultFacility());
  Person p(walkways, 3), twin(walkways, 3);
  p.Advance(0.5);
  twin.Advance(0.5);
  const controller::Vec2 at = p.position();
  const double heading = p.heading();
  const controller::Vec2 ahead(std::cos(heading), std::sin(heading));
  const controller::Vec2 c = at + 1.2 * ahead;
  const std::vector<controller::ConvexPolygon> cart = {
      controller::ConvexPolygon::Rectangle({c.x(), c.y(), heading + M_PI / 2}, 1.2, 0.7)};
  int waited = 0;
  for (int i = 0; i < 50; ++i) waited += p.WalkOn(0.1, cart) ? 1 : 0;
  EXPECT_EQ(waited, 50);
  EXPECT_EQ(p.position(), at);
  EXPECT_NEAR(p.waited(), 5.0, 1e-9);
  EXPECT_EQ(p.turned_back(), 0);
  EXPECT_TRUE(p.WalkOn(0.1, cart));  // 5 s: it turns back
  EXPECT_EQ(p.turned_back(), 1);
  EXPECT_NEAR(std::abs(controller::WrapAngle(p.heading() - heading)), M_PI, 1e-6);
  // Away from the cart (it walked 0.5 s from the waypoint it turns back to).
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(p.WalkOn(0.1, cart)) << i;
  EXPECT_NEAR((p.position() - at).norm(), 0.3 * p.speed(), 1e-6);
  EXPECT_LT((p.position() - at).dot(ahead), 0.0);
  // Nothing in the way: it walks exactly as Advance does.
  for (int i = 0; i < 30; ++i) {
    EXPECT_FALSE(twin.WalkOn(0.1, {}));
    twin.Advance(0.0);
  }
  Person reference(walkways, 3);
  reference.Advance(0.5);
  for (int i = 0; i < 30; ++i) reference.Advance(0.1);
  EXPECT_NEAR((twin.position() - reference.position()).norm(), 0.0, 1e-9);
}

}  // namespace
}  // namespace wardfleet::sim
