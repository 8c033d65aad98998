// ISN silence and the blind area (map/src/isn_health.cpp).

#include "wardfleet/map/isn_health.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "wardfleet/map/facility.hpp"

namespace wardfleet::map {
namespace {

const map::Facility& Ward() { return map::DefaultFacility(); }

Vec2 Under(const map::IsnMount& m) { return Vec2(m.position.x(), m.position.y()); }

TEST(IsnHealth, SilenceIsNoticedAfterTheTimeoutAndEndsWhenHeard) {
  ASSERT_GE(Ward().isns.size(), 2u);
  IsnHealth health(Ward(), 0.0, 1.0);
  const std::string a = Ward().isns[0].id;
  for (const auto& m : Ward().isns) EXPECT_TRUE(health.Heard(m.id, 0.5));
  EXPECT_FALSE(health.Heard("no_such_isn", 0.5));
  EXPECT_TRUE(health.Update(1.4).empty());  // 0.9 s since heard: not yet
  for (const auto& m : Ward().isns) {
    if (m.id != a) health.Heard(m.id, 1.4);
  }
  const auto changes = health.Update(1.6);  // a: 1.1 s
  ASSERT_EQ(changes.size(), 1u);
  EXPECT_EQ(changes[0].isn_id, a);
  EXPECT_TRUE(changes[0].silent);
  EXPECT_DOUBLE_EQ(changes[0].last_heard, 0.5);
  EXPECT_TRUE(health.IsSilent(a));
  EXPECT_TRUE(health.Update(1.7).empty());  // reported once
  health.Heard(a, 1.8);
  const auto back = health.Update(1.9);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_FALSE(back[0].silent);
  EXPECT_FALSE(health.IsSilent(a));
}

TEST(IsnHealth, NeverHeardIsSilentOnceTheSensorsAreUp) {
  IsnHealth health(Ward(), 10.0, 1.0);
  EXPECT_TRUE(health.Update(30.0).empty());  // no ISN heard at all yet: the sensors are not up
  health.Heard(Ward().isns[0].id, 30.0);
  EXPECT_TRUE(health.Update(30.9).empty());
  health.Heard(Ward().isns[0].id, 31.0);
  // 1.1 s after the first ISN was heard, every other one that has not been heard is silent.
  EXPECT_EQ(health.Update(31.1).size(), Ward().isns.size() - 1);
  EXPECT_FALSE(health.IsSilent(Ward().isns[0].id));
}

TEST(IsnHealth, BlindWhereOnlySilentIsnsSeeAndSlowThere) {
  // Silence every ISN that covers the point under the first ISN; keep the others alive.
  const map::IsnMount& first = Ward().isns[0];
  const Vec2 p = Under(first);
  IsnHealth health(Ward(), 0.0, 1.0);
  std::vector<std::string> covering;
  for (const auto& m : Ward().isns) {
    if (map::PolygonContains(health.Coverage(m.id), p)) {
      covering.push_back(m.id);
    } else {
      health.Heard(m.id, 0.5);
      health.Heard(m.id, 2.9);
    }
  }
  ASSERT_FALSE(covering.empty());
  EXPECT_FALSE(health.IsBlind(p));  // nobody silent yet
  health.Update(3.0);  // the covering ones: unheard since the sensors came up at 0.5 s
  EXPECT_EQ(health.Silent(), covering);  // ids sorted; the ward's file lists them in that order
  EXPECT_TRUE(health.IsBlind(p));
  // A point that a live ISN sees is not blind.
  const map::IsnMount* live = nullptr;
  for (const auto& m : Ward().isns) {
    if (!health.IsSilent(m.id)) live = &m;
  }
  ASSERT_NE(live, nullptr);
  EXPECT_FALSE(health.IsBlind(Under(*live)));
  // Speed limit: in the blind area, or with the route window passing it; else none.
  const std::vector<Vec2> window{Under(*live), p};
  EXPECT_DOUBLE_EQ(health.SpeedLimit(p, {}, 0.3), 0.3);
  EXPECT_DOUBLE_EQ(health.SpeedLimit(Under(*live), window, 0.3), 0.3);
  EXPECT_TRUE(std::isinf(health.SpeedLimit(Under(*live), {}, 0.3)));
  EXPECT_THROW(IsnHealth(Ward(), 0.0, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace wardfleet::map
