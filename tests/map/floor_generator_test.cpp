// Generated floor plans (map/floor_generator.hpp): every layout and seed gives a facility file
// that loads, holds what the fleet's jobs need, has robots' places a bed fits in, sees every place
// from an ISN, and is the same file for the same seed.

#include "wardfleet/map/floor_generator.hpp"

#include <gtest/gtest.h>

#include <map>
#include <set>
#include <stdexcept>
#include <string>

#include "wardfleet/map/clearance.hpp"
#include "wardfleet/map/facility.hpp"

namespace wardfleet::map {
namespace {

constexpr FloorLayout kLayouts[] = {FloorLayout::kRing, FloorLayout::kCrossing, FloorLayout::kSpine,
                                    FloorLayout::kGrid};

FloorPlan Generate(FloorLayout layout, std::uint32_t seed) {
  FloorPlanSettings s;
  s.layout = layout;
  s.seed = seed;
  return GenerateFloorPlan(s);
}

TEST(FloorGenerator, EveryLayoutAndSeedLoadsWithWhatTheFleetNeeds) {
  for (const FloorLayout layout : kLayouts) {
    for (std::uint32_t seed = 1; seed <= 12; ++seed) {
      SCOPED_TRACE(std::string(ToString(layout)) + " seed " + std::to_string(seed));
      const FloorPlan plan = Generate(layout, seed);
      const Facility f = ParseFacility(plan.yaml, plan.name + ".yaml");
      EXPECT_EQ(f.name, plan.name);
      std::map<PlaceKind, int> kinds;
      for (const Place& p : f.places) ++kinds[p.kind];
      EXPECT_EQ(kinds[PlaceKind::kParking] + kinds[PlaceKind::kCharger], 8);
      EXPECT_GE(kinds[PlaceKind::kCharger], 1);
      EXPECT_GE(kinds[PlaceKind::kBedBay], 2);
      EXPECT_EQ(kinds[PlaceKind::kPickup], 2);
      EXPECT_EQ(kinds[PlaceKind::kDropoff], 3) << "two in soiled utility, radiology";
      EXPECT_EQ(kinds[PlaceKind::kElevatorLobby], 1);
      ASSERT_NE(f.FindPlace("radiology"), nullptr);
      EXPECT_EQ(f.FindPlace("soiled_dropoff_01")->room, "soiled_utility");
      ASSERT_FALSE(plan.corridors.empty());
      for (const auto& [name, width] : plan.corridors) {
        EXPECT_GE(width, 2.2 - 1e-9) << name;
        EXPECT_LE(width, 3.5 + 1e-9) << name;
      }
    }
  }
}

TEST(FloorGenerator, EveryPlaceFitsABedAndIsSeenByAnIsn) {
  for (const FloorLayout layout : kLayouts) {
    for (std::uint32_t seed = 1; seed <= 6; ++seed) {
      SCOPED_TRACE(std::string(ToString(layout)) + " seed " + std::to_string(seed));
      const Facility f = ParseFacility(Generate(layout, seed).yaml, "generated.yaml");
      const ExactClearance solid(f);
      for (const Place& p : f.places) {
        // A 2.6 m x 1.0 m bed at the place (and at its approach, in the corridor) touches nothing.
        EXPECT_GT(solid.At(p.pose, 2.6, 1.0), 0.1) << p.name;
        if (p.approach) {
          EXPECT_GT(solid.At({p.approach->x(), p.approach->y(), p.pose.heading}, 2.6, 1.0), 0.5)
              << p.name << "'s approach";
        }
        EXPECT_TRUE(f.SeenByIsn({p.pose.x, p.pose.y})) << p.name;
        if (p.kind == PlaceKind::kBedBay) {
          EXPECT_FALSE(p.room.empty()) << p.name;
        }
      }
    }
  }
}

TEST(FloorGenerator, TheSameSeedGivesTheSameFileAndAnotherSeedAnother) {
  for (const FloorLayout layout : kLayouts) {
    EXPECT_EQ(Generate(layout, 7).yaml, Generate(layout, 7).yaml);
    EXPECT_NE(Generate(layout, 7).yaml, Generate(layout, 8).yaml);
  }
  FloorPlanSettings drawn;
  drawn.seed = 3;
  std::set<FloorLayout> seen;
  for (std::uint32_t seed = 1; seed <= 40; ++seed) {
    drawn.seed = seed;
    seen.insert(GenerateFloorPlan(drawn).layout);
  }
  EXPECT_EQ(seen.size(), 4u) << "without a layout, the seed draws each of them";
}

TEST(FloorGenerator, TheLayoutsHaveTheirDeadEndsAndCrossings) {
  for (std::uint32_t seed = 1; seed <= 6; ++seed) {
    EXPECT_EQ(Generate(FloorLayout::kRing, seed).dead_ends.size(), 1u) << "the link";
    const std::size_t crossing = Generate(FloorLayout::kCrossing, seed).dead_ends.size();
    EXPECT_TRUE(crossing == 4u || crossing == 6u) << crossing << ": every arm ends at a wall";
    EXPECT_EQ(Generate(FloorLayout::kGrid, seed).dead_ends.size(), 2u);
    EXPECT_GE(Generate(FloorLayout::kSpine, seed).dead_ends.size(), 3u) << "the branches";
  }
}

TEST(FloorGenerator, BadSettingsAreRefusedNamingTheField) {
  auto message = [](const FloorPlanSettings& s) {
    try {
      GenerateFloorPlan(s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  FloorPlanSettings s;
  s.min_corridor_width = 1.0;
  EXPECT_NE(message(s).find("FloorPlanSettings.min_corridor_width = 1"), std::string::npos)
      << message(s);
  s = {};
  s.max_corridor_width = 2.0;  // below the minimum
  EXPECT_NE(message(s).find("FloorPlanSettings.max_corridor_width = 2"), std::string::npos)
      << message(s);
  s = {};
  s.homes = 0;
  EXPECT_NE(message(s).find("FloorPlanSettings.homes = 0"), std::string::npos) << message(s);
  s = {};
  s.homes = 40;
  s.layout = FloorLayout::kCrossing;
  EXPECT_NE(message(s).find("ask for fewer homes"), std::string::npos) << message(s);
  EXPECT_EQ(ParseFloorLayout("loop"), std::nullopt);
  EXPECT_EQ(ParseFloorLayout("ring"), FloorLayout::kRing);
}

}  // namespace
}  // namespace wardfleet::map
