// Simulated people: they walk the walkways and give way to a robot in their path.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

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

}  // namespace
}  // namespace wardfleet::sim
