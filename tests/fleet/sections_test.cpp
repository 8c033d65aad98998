// Narrow sections and their reservations (fleet/sections.hpp): which parts of the default ward two
// beds cannot pass each other in, which way a route goes through them, and who may enter when.

#include "wardfleet/fleet/sections.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "wardfleet/map/facility.hpp"

namespace wardfleet::fleet {
namespace {

using controller::Pose2;

bool Has(const std::vector<NarrowSection>& v, const std::string& name) {
  return std::any_of(v.begin(), v.end(), [&](const NarrowSection& s) { return s.name == name; });
}

// Corridors whole, not cut into segments: the reservation rules on the sections as they are.
SectionSettings Whole() {
  SectionSettings s;
  s.segment_length = 0.0;
  return s;
}

std::vector<NarrowSection> WholeSections() {
  return NarrowSections(map::DefaultFacility(), Whole());
}

// Sections as before session 21: corridors are lanes only where no pair passes at all (the margins
// to anything, not the passing margins).
SectionSettings NarrowOnly(SectionSettings s = {}) {
  s.lane_margin = s.margin;
  return s;
}

// A corridor zone (no rule of its own) on `f`.
void AddCorridor(map::Facility& f, const std::string& name, std::vector<controller::Vec2> polygon) {
  map::Area a;
  a.name = name;
  a.polygon = std::move(polygon);
  f.zones.push_back(std::move(a));
}

// With the junctions derived from the geometry (off by default).
SectionSettings Derived() {
  SectionSettings s;
  s.derive_junctions = true;
  return s;
}

const NarrowSection* Named(const std::vector<NarrowSection>& v, const std::string& name) {
  for (const NarrowSection& n : v) {
    if (n.name == name) return &n;
  }
  return nullptr;
}

// The default ward without its one-lane main corridor (corridor_main_east): the 3 m corridor as
// free floor, for the rules on chains between sections.
map::Facility WardWithAFreeMainCorridor() {
  map::Facility f = map::DefaultFacility();
  std::erase_if(f.zones, [](const map::Area& z) { return z.one_lane; });
  return f;
}

TEST(NarrowSections, TheDefaultWardsNarrowCorridorsAndDoors) {
  const std::vector<NarrowSection> s = WholeSections();
  // 2.4 m: a bed pair needs 2 x 1.0 + 3 x 0.15 = 2.45 m.
  EXPECT_TRUE(Has(s, "corridor_side"));
  EXPECT_TRUE(Has(s, "corridor_cross_middle"));
  EXPECT_TRUE(Has(s, "corridor_cross_east"));
  EXPECT_TRUE(Has(s, "corridor_radiology_link"));
  EXPECT_TRUE(Has(s, "room_05_door"));
  EXPECT_FALSE(Has(s, "corridor_main"));  // 3 m: two beds pass
  EXPECT_FALSE(Has(s, "lift_a_door"));    // closed
  for (const NarrowSection& n : s) {
    if (n.name == "corridor_side") {
      EXPECT_NEAR(n.width, 2.4, 1e-9);
      EXPECT_NEAR(std::abs(n.axis.x()), 1.0, 1e-9);  // along x
    }
  }
  // A fleet of carts only: 1.4 + 3 x 0.15 = 1.85 m and 1.4 + 3 x 0.25 = 2.15 m (lane_margin): the
  // 2.4 m corridors are free floor.
  SectionSettings carts = Whole();
  carts.widest_pair = 1.4;
  EXPECT_FALSE(Has(NarrowSections(map::DefaultFacility(), carts), "corridor_side"));
}

// Corridors from 2.45 m to 2.75 m wide are lanes too (SectionSettings::lane_margin): two beds
// meeting head-on there jam on the MPCs alone, so whoever meets whom is the passing rule's to say.
// Before session 21 they were free floor.
TEST(NarrowSections, CorridorsWhereBedsJamHeadOnAreLanes) {
  map::Facility f;
  auto zone = [&](const std::string& name, double width, std::optional<double> speed_limit) {
    const double y = 10.0 * static_cast<double>(f.zones.size());
    map::Area a;
    a.name = name;
    a.polygon = {{0, y}, {20, y}, {20, y + width}, {0, y + width}};
    a.speed_limit = speed_limit;
    f.zones.push_back(a);
  };
  zone("w2_4", 2.4, std::nullopt);
  zone("w2_6", 2.6, std::nullopt);
  zone("w2_8", 2.8, std::nullopt);
  zone("slow2_4", 2.4, 0.5);
  zone("slow2_6", 2.6, 0.5);
  const std::vector<NarrowSection> s = NarrowSections(f, Whole());
  EXPECT_TRUE(Has(s, "w2_4"));
  EXPECT_TRUE(Has(s, "w2_6"));
  EXPECT_FALSE(Has(s, "w2_8"));  // the MPCs pass there
  // A speed zone is no corridor: a section only when nothing passes in it at all.
  EXPECT_TRUE(Has(s, "slow2_4"));
  EXPECT_FALSE(Has(s, "slow2_6"));
  const std::vector<NarrowSection> before = NarrowSections(f, NarrowOnly(Whole()));
  EXPECT_TRUE(Has(before, "w2_4"));
  EXPECT_FALSE(Has(before, "w2_6"));
  // Where junction or one-lane zones cover a corridor, it is left to them: the default ward's
  // 3 m main corridor with its junctions and one-lane east part.
  map::Facility covered = map::DefaultFacility();
  for (map::Area& z : covered.zones) {
    if (z.name == "corridor_main") {  // made 2.6 m wide, still under its flagged zones
      z.polygon = {{9.15, 15.95}, {59.7, 15.95}, {59.7, 18.55}, {9.15, 18.55}};
    }
  }
  EXPECT_FALSE(Has(NarrowSections(covered, Whole()), "corridor_main"));
  std::erase_if(covered.zones, [](const map::Area& z) { return z.one_lane || z.junction; });
  EXPECT_TRUE(Has(NarrowSections(covered, Whole()), "corridor_main"));
}

// Junctions from the geometry (SectionSettings::derive_junctions, off by default): the square
// where two corridor zones meet, whether they cross (a generated floor's corridors overlap there)
// or one ends in the other's side, unless the hand's zones or a lane cover it (a lane's segment
// already reserves the square for every route that enters it).
TEST(NarrowSections, JunctionsWhereCorridorsMeetUnlessALaneCoversTheSquare) {
  map::Facility f;
  auto zone = [&](const std::string& name, std::vector<controller::Vec2> polygon) {
    AddCorridor(f, name, std::move(polygon));
  };
  zone("ew", {{0, 10}, {30, 10}, {30, 13}, {0, 13}});      // 3 m: two beds pass, no lane
  zone("ns", {{14, 0}, {17, 0}, {17, 25}, {14, 25}});      // 3 m, crossing it
  zone("stub", {{24, 13}, {27, 13}, {27, 20}, {24, 20}});  // 3 m, ending in ew's side
  zone("lane", {{5, 0}, {7.5, 0}, {7.5, 25}, {5, 25}});    // 2.5 m, crossing ew
  zone("parallel", {{0, 20}, {10, 20}, {10, 22.5}, {0, 22.5}});
  const std::vector<NarrowSection> c = NarrowSections(f, Derived());
  const NarrowSection* x = Named(c, "ew x ns");
  ASSERT_NE(x, nullptr);
  EXPECT_TRUE(x->junction);
  for (const controller::Vec2& p : x->polygon) {
    EXPECT_TRUE(std::abs(p.x() - 14) < 1e-9 || std::abs(p.x() - 17) < 1e-9) << p.x();
    EXPECT_TRUE(std::abs(p.y() - 10) < 1e-9 || std::abs(p.y() - 13) < 1e-9) << p.y();
  }
  EXPECT_NEAR(std::abs(x->axis.x()), 1.0, 1e-9);  // along the longer corridor
  const NarrowSection* t = Named(c, "ew x stub");
  ASSERT_NE(t, nullptr);  // a T: ew's width by stub's
  for (const controller::Vec2& p : t->polygon) {
    EXPECT_TRUE(std::abs(p.x() - 24) < 1e-9 || std::abs(p.x() - 27) < 1e-9) << p.x();
    EXPECT_TRUE(std::abs(p.y() - 10) < 1e-9 || std::abs(p.y() - 13) < 1e-9) << p.y();
  }
  EXPECT_FALSE(Has(c, "ew x lane"));  // the lane's segment there is the reservation
  EXPECT_TRUE(Has(c, "lane/4"));      // y 9.375 m to 12.5 m, cut in 3.125 m segments
  EXPECT_FALSE(Has(c, "ew x parallel"));
  EXPECT_FALSE(Has(c, "lane x parallel"));
  EXPECT_FALSE(Has(NarrowSections(f), "ew x ns"));  // by default
  // The built-in ward: every corridor meeting is a lane's (its 2.4 m side and cross corridors) or
  // the hand's (the main corridor's junction and one-lane zones), so none is derived.
  for (const NarrowSection& n : NarrowSections(map::DefaultFacility(), Derived())) {
    EXPECT_EQ(n.name.find(" x "), std::string::npos) << n.name;
  }
}

TEST(NarrowSections, PassagesSayWhichWayARouteGoesThrough) {
  const std::vector<NarrowSection> s = WholeSections();
  // Along the side corridor westwards, past ten room doors but through none.
  const std::vector<Pose2> west{{50.0, 7.25, 3.14}, {20.0, 7.25, 3.14}};
  const std::vector<Passage> p = Passages(s, west);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].section, "corridor_side");
  // It ends in the corridor: it will stand there, so nobody may follow it in (direction 0).
  EXPECT_EQ(p[0].direction, 0);
  EXPECT_NEAR(p[0].entry_s, 0.0, 1e-9);
  EXPECT_NEAR(p[0].exit_s, 30.0, 0.3);
  // On through the lobby's side door into the lobby: it goes west through the corridor.
  const std::vector<Passage> on = Passages(s, {{50.0, 7.25, 3.14}, {6.0, 7.25, 3.14}});
  ASSERT_FALSE(on.empty());
  EXPECT_EQ(on[0].section, "corridor_side");
  EXPECT_EQ(on[0].direction, -1);
  // From the one-lane main corridor down the middle cross corridor into the side corridor and
  // east: out of the main corridor where it turns (direction 0), into the cross corridor.
  const std::vector<Pose2> down{{33.0, 17.45, -1.57}, {33.0, 7.25, -1.57}, {45.0, 7.25, 0.0}};
  const std::vector<Passage> q = Passages(s, down);
  ASSERT_EQ(q.size(), 3u);
  EXPECT_EQ(q[0].section, "corridor_main_east");
  EXPECT_NEAR(q[0].entry_s, 0.0, 1e-9);
  EXPECT_EQ(q[1].section, "corridor_cross_middle");
  EXPECT_EQ(q[2].section, "corridor_side");
  EXPECT_GT(q[1].entry_s, 1.0);
  EXPECT_LT(q[1].entry_s, q[2].entry_s);
  // Out of room_15 through its door into the side corridor.
  const std::vector<Pose2> out{{31.89, 2.3, 1.57}, {31.89, 7.25, 1.57}, {25.0, 7.25, 3.14}};
  const std::vector<Passage> o = Passages(s, out);
  ASSERT_EQ(o.size(), 2u);
  EXPECT_EQ(o[0].section, "room_15_door");
  EXPECT_EQ(o[0].direction, +1);  // the door's axis points out of the room here
  EXPECT_EQ(o[1].section, "corridor_side");
}

TEST(NarrowSections, LongNarrowCorridorsAreCutIntoSegments) {
  const std::vector<NarrowSection> s = NarrowSections(map::DefaultFacility());
  EXPECT_FALSE(Has(s, "corridor_side"));
  // 50.55 m in 17 segments of 2.97 m; the 7.5 m cross corridors in 3 of 2.5 m, numbered from
  // their first vertex's end (the middle cross corridor's south end).
  double area = 0.0;
  int side = 0;
  for (const NarrowSection& n : s) {
    if (n.corridor != "corridor_side") continue;
    ++side;
    EXPECT_EQ(n.name, "corridor_side/" + std::to_string(n.segment));
    EXPECT_NEAR(n.width, 2.4, 1e-9);
    EXPECT_NEAR(std::abs(n.axis.x()), 1.0, 1e-9);
    double a = 0.0;  // shoelace: positive when counter-clockwise
    for (std::size_t i = 0; i < n.polygon.size(); ++i) {
      const controller::Vec2& p = n.polygon[i];
      const controller::Vec2& q = n.polygon[(i + 1) % n.polygon.size()];
      a += 0.5 * (p.x() * q.y() - q.x() * p.y());
    }
    EXPECT_GT(a, 0.0) << n.name;
    area += a;
  }
  EXPECT_EQ(side, 17);
  EXPECT_NEAR(area, 50.55 * 2.4, 1e-6);
  for (const char* name : {"corridor_cross_middle/1", "corridor_cross_middle/3",
                           "corridor_cross_east/2", "corridor_radiology_link/4"}) {
    EXPECT_TRUE(Has(s, name)) << name;
  }
  const std::vector<Passage> up = Passages(s, {{33.0, 9.0, 1.57}, {33.0, 15.0, 1.57}});
  ASSERT_EQ(up.size(), 3u);
  EXPECT_EQ(up[0].section, "corridor_cross_middle/1");
  EXPECT_EQ(up[2].section, "corridor_cross_middle/3");
  EXPECT_EQ(up[0].direction, +1);
  EXPECT_EQ(up[1].direction, +1);
  EXPECT_EQ(up[2].direction, 0);           // it ends there
  EXPECT_FALSE(Has(s, "room_05_door/1"));  // doors are never cut
}

// Out of room_15 through its door and west along the side corridor: in the segment where it turns
// out of the door nobody can follow it (direction 0); the segments after go west (-1), but for the
// one it ends in (0: it stops there).
TEST(NarrowSections, ARouteThatTurnsInsideACorridorSegmentGoesNeitherWayThere) {
  const std::vector<NarrowSection> s = NarrowSections(map::DefaultFacility());
  const std::vector<Pose2> out{{31.89, 2.3, 1.57}, {31.89, 7.25, 1.57}, {25.0, 7.25, 3.14}};
  const std::vector<Passage> p = Passages(s, out);
  ASSERT_EQ(p.size(), 4u);
  EXPECT_EQ(p[0].section, "room_15_door");
  EXPECT_EQ(p[1].section, "corridor_side/8");  // 29.96 m to 32.93 m
  EXPECT_EQ(p[1].direction, 0);
  EXPECT_EQ(p[2].section, "corridor_side/7");
  EXPECT_EQ(p[2].direction, -1);
  EXPECT_EQ(p[3].section, "corridor_side/6");
  EXPECT_EQ(p[3].direction, 0);
  // Straight along it: no turn, the way it goes, but where it ends.
  const std::vector<Passage> along = Passages(s, {{50.0, 7.25, 3.14}, {19.5, 7.25, 3.14}});
  ASSERT_GT(along.size(), 2u);
  for (std::size_t k = 0; k + 1 < along.size(); ++k) {
    EXPECT_EQ(along[k].direction, -1) << along[k].section;
  }
  EXPECT_EQ(along.back().direction, 0);
  // A route that turns into the corridor is one chain with the door, and a follower along the
  // corridor behind it is refused the segment it turns in.
  EXPECT_EQ(Chains(s, out, p, 2.6).size(), 1u);
  SectionReservations r(s);
  EXPECT_TRUE(r.Request("bed_1", 1.0, 1.0, p));
  EXPECT_FALSE(r.Request("bed_2", 1.0, 2.0, Passages(s, {{40.0, 7.25, 3.14}, {20.0, 7.25, 3.14}})));
  EXPECT_EQ(r.BlockedBy("bed_2"), "bed_1");
}

// A bed driving west along the segmented side corridor gives up each segment behind it; a bed
// coming east into the part already passed is granted it then, not when the first reaches the end.
TEST(SectionReservations, ASegmentGivenUpBehindARobotCanBeGrantedAgainstItsWay) {
  const std::vector<NarrowSection> s = NarrowSections(map::DefaultFacility());
  SectionReservations r(s);
  const std::vector<Passage> west = Passages(s, {{56.0, 7.25, 3.14}, {10.0, 7.25, 3.14}});
  const std::vector<Passage> east = Passages(s, {{48.0, 7.25, 0.0}, {56.0, 7.25, 0.0}});
  ASSERT_GE(west.size(), 16u);
  EXPECT_TRUE(r.Request("bed_1", 1.0, 1.0, west));
  EXPECT_FALSE(r.Request("bed_2", 1.0, 2.0, east));
  // bed_2 needs corridor_side/14 to /16 (47.8 m to 56.7 m). bed_1 has passed those east of 50.8 m:
  // bed_2 still waits for /14; once bed_1 is past it too, bed_2 goes.
  auto release_from = [&](int segment) {
    for (const Passage& p : west) {
      const NarrowSection* n = r.Find(p.section);
      ASSERT_NE(n, nullptr);
      if (n->segment >= segment) r.Release("bed_1", p.section);
    }
  };
  release_from(15);
  EXPECT_TRUE(r.GrantWaiting().empty());
  EXPECT_EQ(r.BlockedBy("bed_2"), "bed_1");
  release_from(14);
  EXPECT_EQ(r.GrantWaiting(), std::vector<std::string>{"bed_2"});
  EXPECT_FALSE(r.Holders("corridor_side/13").empty());  // bed_1 holds the rest of its way
}

// A robot that stands in a section without holding it (it waits there, or was sent back from
// inside it) keeps everyone it could not pass out of it: the grant would drive them into it.
TEST(SectionReservations, NobodyIsGrantedASectionAnotherStandsInWithoutHoldingIt) {
  SectionReservations r(WholeSections());
  const Passage side_west{"corridor_side", -1, 2.0, 30.0, {}};
  r.SetOccupied("bed_2", 1.0, {"corridor_side"});
  EXPECT_FALSE(r.Request("bed_1", 1.0, 1.0, {side_west}));
  EXPECT_EQ(r.BlockedBy("bed_1"), "bed_2");
  EXPECT_EQ(r.BlockedAt("bed_1"), "corridor_side");
  // A cart would pass it with thin margins.
  SectionSettings thin = Whole();
  thin.passing_margin = 0.15;
  SectionReservations q(WholeSections(), thin);
  q.SetOccupied("cart_2", 0.7, {"corridor_side"});
  EXPECT_TRUE(q.Request("bed_1", 1.0, 1.0, {side_west}));
  // Once it is out, the waiting bed goes.
  r.SetOccupied("bed_2", 1.0, {});
  EXPECT_EQ(r.GrantWaiting(), std::vector<std::string>{"bed_1"});
  // An occupant that holds the section is a holder like any other: a follower goes.
  r.SetOccupied("bed_1", 1.0, {"corridor_side"});
  EXPECT_TRUE(r.Request("bed_3", 1.0, 3.0, {side_west}));
}

TEST(SectionReservations, OppositeBedsWaitFollowersAndPassingCartsGo) {
  // With passing margins of 0.15 m a bed and a cart (1.0 + 0.7 + 0.45 m) pass in the 2.4 m side
  // corridor; the default 0.4 m lets nothing pass there (next test).
  SectionSettings thin = Whole();
  thin.passing_margin = 0.15;
  SectionReservations r(NarrowSections(map::DefaultFacility(), thin), thin);
  const Passage west{"corridor_side", -1, 2.0, 30.0, {}};
  const Passage east{"corridor_side", +1, 2.0, 30.0, {}};
  EXPECT_TRUE(r.Request("bed_1", 1.0, 1.0, {west}));
  EXPECT_TRUE(r.Request("bed_2", 1.0, 2.0, {west}));   // following
  EXPECT_FALSE(r.Request("bed_3", 1.0, 3.0, {east}));  // head-on
  EXPECT_EQ(r.BlockedBy("bed_3"), "bed_1");
  EXPECT_TRUE(r.Request("cart_1", 0.7, 4.0, {east}));  // 1.0 + 0.7 + 0.45 <= 2.4: passes
  r.Release("bed_1", "corridor_side");
  EXPECT_TRUE(r.GrantWaiting().empty());  // bed_2 still inside
  r.ReleaseAll("bed_2");
  EXPECT_EQ(r.GrantWaiting(), std::vector<std::string>{"bed_3"});
  EXPECT_TRUE(r.Granted("bed_3"));
  EXPECT_EQ(r.Holders("corridor_side").size(), 2u);  // bed_3 and cart_1
}

TEST(SectionReservations, ByDefaultABedAndACartDoNotMeetInATwoFourMetreCorridor) {
  SectionReservations r(WholeSections());
  const Passage down{"corridor_cross_middle", -1, 2.0, 9.0, {}};
  const Passage up{"corridor_cross_middle", +1, 2.0, 9.0, {}};
  EXPECT_TRUE(r.Request("cart_1", 0.7, 1.0, {up}));
  EXPECT_FALSE(r.Request("bed_2", 1.0, 2.0, {down}));  // 1.0 + 0.7 + 3 x 0.4 > 2.4
  EXPECT_EQ(r.BlockedBy("bed_2"), "cart_1");
  EXPECT_FALSE(r.Request("cart_2", 0.7, 3.0, {down}));  // nor two carts: 0.7 + 0.7 + 1.2 > 2.4
  // Following cart_1 would go, but not past the better-ranked robots waiting against it.
  EXPECT_FALSE(r.Request("cart_3", 0.7, 4.0, {up}));
  r.ReleaseAll("cart_1");
  // bed_2 and cart_2 go the same way: both in; cart_3 waits for them.
  EXPECT_EQ(r.GrantWaiting(), (std::vector<std::string>{"bed_2", "cart_2"}));
  EXPECT_FALSE(r.Granted("cart_3"));
}

TEST(SectionReservations, AllOrNothingAndTheBetterRankedWaiterIsNotOvertaken) {
  SectionReservations r(WholeSections());
  const Passage side_west{"corridor_side", -1, 2.0, 30.0, {}};
  const Passage side_east{"corridor_side", +1, 2.0, 30.0, {}};
  const Passage cross_down{"corridor_cross_middle", -1, 1.0, 8.0, {}};
  const Passage cross_up{"corridor_cross_middle", +1, 20.0, 28.0, {}};
  EXPECT_TRUE(r.Request("bed_1", 1.0, 1.0, {side_west}));
  // bed_2 needs the cross corridor and the side corridor the other way: granted neither, so it
  // holds nothing while it waits (no hold-and-wait, no deadlock).
  EXPECT_FALSE(r.Request("bed_2", 1.0, 2.0, {cross_down, side_east}));
  EXPECT_TRUE(r.Holders("corridor_cross_middle").empty());
  // Kept out by bed_1 in the side corridor, not at the first section it asks for (what the queue
  // figures and the event name).
  EXPECT_EQ(r.BlockedBy("bed_2"), "bed_1");
  EXPECT_EQ(r.BlockedAt("bed_2"), "corridor_side");
  // bed_3, ranked after bed_2, may not slip into the cross corridor against it.
  EXPECT_FALSE(r.Request("bed_3", 1.0, 3.0, {cross_up}));
  EXPECT_EQ(r.BlockedBy("bed_3"), "bed_2");
  EXPECT_EQ(r.BlockedAt("bed_3"), "corridor_cross_middle");
  r.ReleaseAll("bed_1");
  const std::vector<std::string> granted = r.GrantWaiting();
  EXPECT_EQ(granted, std::vector<std::string>{"bed_2"});
}

TEST(SectionChains, SectionsTooCloseToWaitBetweenAreOneChainAndFreeSpaceSplitsThem) {
  const std::vector<NarrowSection> s = NarrowSections(WardWithAFreeMainCorridor(), Whole());
  // From bay_06 out through room_06_door, along the 3 m main corridor (here not one lane) and in
  // through room_10_door: two chains, 20 m of free corridor between them.
  const std::vector<Pose2> across{
      {36.96, 22.7, -1.57}, {36.96, 17.45, -1.57}, {57.24, 17.45, 0.0}, {57.24, 22.7, 1.57}};
  const std::vector<SectionChain> c = Chains(s, across, Passages(s, across), 2.6);
  ASSERT_EQ(c.size(), 2u);
  ASSERT_EQ(c[0].passages.size(), 1u);
  EXPECT_EQ(c[0].passages[0].section, "room_06_door");
  ASSERT_EQ(c[1].passages.size(), 1u);
  EXPECT_EQ(c[1].passages[0].section, "room_10_door");
  EXPECT_GT(c[1].entry_s - c[0].exit_s, 15.0);
  // Out of room_05 into the main corridor and at once down the middle cross corridor: the gap
  // (about 2.7 m) is shorter than a bed plus 2 x 0.6 m, so a bed must hold both together; a
  // 1.2 m cart fits between them (1.2 + 1.2 = 2.4 m) and asks for them one after the other.
  const std::vector<Pose2> down{
      {31.89, 22.7, -1.57}, {31.89, 17.45, -1.57}, {33.0, 17.45, 0.0}, {33.0, 10.0, -1.57}};
  const std::vector<Passage> p = Passages(s, down);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].section, "room_05_door");
  EXPECT_EQ(p[1].section, "corridor_cross_middle");
  const std::vector<SectionChain> bed = Chains(s, down, p, 2.6);
  ASSERT_EQ(bed.size(), 1u);
  EXPECT_EQ(bed[0].passages.size(), 2u);
  EXPECT_NEAR(bed[0].entry_s, p[0].entry_s, 1e-9);
  EXPECT_NEAR(bed[0].exit_s, p[1].exit_s, 1e-9);
  EXPECT_EQ(Chains(s, down, p, 1.2).size(), 2u);
  // A door opening onto a narrow corridor overlaps it: always one chain.
  const std::vector<Pose2> out{{31.89, 2.3, 1.57}, {31.89, 7.25, 1.57}, {25.0, 7.25, 3.14}};
  EXPECT_EQ(Chains(s, out, Passages(s, out), 1.2).size(), 1u);
  EXPECT_TRUE(Chains(s, out, {}, 1.2).empty());
}

TEST(SectionReservations, AGrantIsRetainedAcrossAReplanThatNeedsNothingMore) {
  SectionReservations r(WholeSections());
  const Passage cross_down{"corridor_cross_middle", -1, 1.0, 8.0, {}};
  const Passage side_east{"corridor_side", +1, 8.0, 20.0, {}};
  const Passage side_west{"corridor_side", -1, 3.0, 30.0, {}};
  EXPECT_TRUE(r.Request("bed_1", 1.0, 1.0, {cross_down, side_east}));
  EXPECT_FALSE(r.Request("bed_2", 1.0, 2.0, {side_west}));  // head-on in the side corridor
  // bed_1's new route crosses only the side corridor: it keeps it and gives up the cross corridor.
  EXPECT_TRUE(r.Retain("bed_1", {{"corridor_side", +1, 0.5, 12.0, {}}}));
  EXPECT_TRUE(r.Granted("bed_1"));
  EXPECT_TRUE(r.Holders("corridor_cross_middle").empty());
  EXPECT_EQ(r.Holders("corridor_side"), std::vector<std::string>{"bed_1"});
  // Something it does not hold: refused, nothing changed.
  EXPECT_FALSE(
      r.Retain("bed_1", {{"corridor_side", +1, 0.5, 12.0, {}}, {"room_15_door", -1, 12.0, 15.0, {}}}));
  EXPECT_EQ(r.Claimed("bed_1").size(), 1u);
  // A waiting request is not a grant to keep.
  EXPECT_FALSE(r.Retain("bed_2", {side_west}));
  EXPECT_FALSE(r.Granted("bed_2"));
  EXPECT_FALSE(r.Retain("nobody", {side_west}));
  EXPECT_TRUE(r.Claimed("nobody").empty());
}

TEST(SectionReservations, AJunctionIsOneRobotsAtATimeHoweverWideItIs) {
  const std::vector<NarrowSection> s = NarrowSections(map::DefaultFacility());
  ASSERT_TRUE(Has(s, "junction_lift_lobby"));  // 5.95 m wide: two beds would fit side by side
  // From the main corridor's lobby door down to lift_b: through the junction and its door.
  const std::vector<Pose2> to_lift{
      {12.0, 17.45, 3.14}, {6.0, 17.45, 3.14}, {6.0, 8.6, -1.57}, {4.85, 8.6, 3.14}};
  const std::vector<Passage> p = Passages(s, to_lift);
  const auto junction = std::find_if(
      p.begin(), p.end(), [](const Passage& x) { return x.section == "junction_lift_lobby"; });
  ASSERT_NE(junction, p.end());
  // The door overlaps the junction: one chain.
  EXPECT_EQ(Chains(s, to_lift, p, 2.6).size(), 1u);
  SectionReservations r(s);
  EXPECT_TRUE(r.Request("bed_1", 1.0, 1.0, {*junction}));
  // The same way, or a cart: still not while bed_1 turns in it.
  EXPECT_FALSE(r.Request("bed_2", 1.0, 2.0, {*junction}));
  EXPECT_FALSE(r.Request("cart_1", 0.7, 3.0, {{"junction_lift_lobby", +1, 0.0, 5.0, {}}}));
  EXPECT_EQ(r.BlockedBy("bed_2"), "bed_1");
  r.Release("bed_1", "junction_lift_lobby");
  EXPECT_EQ(r.GrantWaiting(), std::vector<std::string>{"bed_2"});  // the better rank first
  EXPECT_FALSE(r.Granted("cart_1"));
}

// Through a junction straight along its longer extent, robots going the same way follow each
// other in, as in a one-lane corridor (issue 17: a cart waiting in the soiled utility room for a
// chain through three junctions waited 25 minutes on the ward's seed 1); a robot that turns in it,
// or comes the other way, still has it to itself.
TEST(SectionReservations, RobotsStraightThroughAJunctionTheSameWayFollowEachOther) {
  const std::vector<NarrowSection> s = NarrowSections(map::DefaultFacility());
  const std::vector<Pose2> east{{10.0, 17.45, 0.0}, {23.0, 17.45, 0.0}};
  const std::vector<Pose2> west{{23.0, 17.45, 3.14}, {10.0, 17.45, 3.14}};
  // Along the corridor, then down into parking_01's alcove (x 18.225) inside the junction.
  const std::vector<Pose2> park{{10.0, 17.45, 0.0}, {18.225, 17.45, 0.0}, {18.225, 15.15, -1.57}};
  auto in = [](const std::vector<Passage>& p, const std::string& section) {
    const auto it =
        std::find_if(p.begin(), p.end(), [&](const Passage& x) { return x.section == section; });
    return it == p.end() ? std::optional<Passage>() : std::optional<Passage>(*it);
  };
  const std::optional<Passage> straight = in(Passages(s, east), "junction_main_parking_01");
  const std::optional<Passage> back = in(Passages(s, west), "junction_main_parking_01");
  const std::optional<Passage> turning = in(Passages(s, park), "junction_main_parking_01");
  ASSERT_TRUE(straight && back && turning);
  EXPECT_EQ(straight->direction, +1);
  EXPECT_EQ(back->direction, -1);
  EXPECT_EQ(turning->direction, 0);  // it turns inside: nobody follows it through
  SectionReservations r(s);
  EXPECT_TRUE(r.Request("bed_1", 1.0, 1.0, {*straight}));
  EXPECT_TRUE(r.Request("cart_1", 0.7, 2.0, {*straight}));  // behind bed_1, the same way
  // Head-on, straight through: two beds do not pass in its 3 m (1.0 + 1.0 + 3 x 0.4 = 3.2 m), a
  // cart and a bed do (2.9 m), as in a corridor that wide.
  EXPECT_FALSE(r.Request("bed_3", 1.0, 3.0, {*back}));
  EXPECT_EQ(r.BlockedBy("bed_3"), "bed_1");
  EXPECT_TRUE(r.Request("cart_2", 0.7, 3.5, {*back}));
  EXPECT_FALSE(r.Request("bed_2", 1.0, 4.0, {*turning}));  // turns where they drive through
  SectionReservations q(s);
  EXPECT_TRUE(q.Request("bed_2", 1.0, 1.0, {*turning}));
  EXPECT_FALSE(q.Request("bed_1", 1.0, 2.0, {*straight}));  // not behind a robot turning in it
}

// A crossing of two 3 m corridors, its square a junction derived from the geometry: robots going
// straight through it follow each other along either corridor, and two carts straight through it
// opposite ways pass (0.7 + 0.7 + 3 x 0.4 = 2.6 m of its 3 m); robots across each other's way, or
// turning in it, have it one at a time (issue 17: four robots at a crossing in 24 orders).
TEST(SectionReservations, StraightThroughACrossingFollowOrPassByWidth) {
  map::Facility f;
  auto zone = [&](const std::string& name, std::vector<controller::Vec2> polygon) {
    AddCorridor(f, name, std::move(polygon));
  };
  zone("ew", {{0, 10}, {40, 10}, {40, 13}, {0, 13}});
  zone("ns", {{20, 0}, {23, 0}, {23, 25}, {20, 25}});
  const std::vector<NarrowSection> s = NarrowSections(f, Derived());
  ASSERT_TRUE(Has(s, "ew x ns"));
  auto in_crossing = [&](const std::vector<Pose2>& route) {
    for (const Passage& p : Passages(s, route)) {
      if (p.section == "ew x ns") return p;
    }
    ADD_FAILURE() << "the route does not cross";
    return Passage{};
  };
  const Passage south = in_crossing({{21.5, 20, -1.57}, {21.5, 3, -1.57}});
  const Passage south_behind = in_crossing({{21.5, 23, -1.57}, {21.5, 3, -1.57}});
  const Passage north = in_crossing({{21.5, 3, 1.57}, {21.5, 20, 1.57}});
  const Passage east = in_crossing({{10, 11.5, 0}, {35, 11.5, 0}});
  const Passage west = in_crossing({{35, 11.5, 3.14}, {10, 11.5, 3.14}});
  const Passage turn = in_crossing({{10, 11.5, 0}, {21.5, 11.5, 0}, {21.5, 3, -1.57}});
  EXPECT_FALSE(south.through.isZero());
  EXPECT_TRUE(turn.through.isZero());  // it turns inside
  SectionReservations r(s);
  EXPECT_TRUE(r.Request("cart_1", 0.7, 1.0, {south}));
  EXPECT_TRUE(r.Request("cart_2", 0.7, 2.0, {south_behind}));  // follows, across the axis
  EXPECT_TRUE(r.Request("cart_3", 0.7, 3.0, {north}));         // carts pass head-on
  EXPECT_FALSE(r.Request("bed_1", 1.0, 4.0, {east}));          // across their way
  EXPECT_FALSE(r.Request("bed_2", 1.0, 5.0, {turn}));
  SectionReservations beds(s);
  EXPECT_TRUE(beds.Request("bed_1", 1.0, 1.0, {east}));
  EXPECT_FALSE(beds.Request("bed_2", 1.0, 2.0, {west}));  // 3.2 m: two beds do not pass in 3 m
  EXPECT_TRUE(beds.Request("cart_1", 0.7, 3.0, {east}));  // behind bed_1
  EXPECT_FALSE(beds.Request("cart_2", 0.7, 4.0, {north}));
}

// Two robots going down the middle cross corridor the same way follow each other only when they
// come into it the same way: turning in from opposite ends of the main corridor they meet at its
// mouth (ward, seed 14, either end leading: a bed and a cart, each granted the cross corridor,
// stood nose to nose there for the rest of the run).
TEST(SectionReservations, FollowersComeInTheSameWay) {
  const std::vector<NarrowSection> s = NarrowSections(WardWithAFreeMainCorridor());
  // The cross corridor: x 31.8 m to 34.2 m, from the main corridor (y 17.45 m) down to the side
  // corridor (y 7.25 m).
  const std::vector<Pose2> from_west{
      {24.0, 17.45, 0.0}, {33.0, 17.45, 0.0}, {33.0, 7.25, -1.57}, {40.0, 7.25, 0.0}};
  const std::vector<Pose2> from_east{
      {42.0, 17.45, 3.14}, {33.0, 17.45, 3.14}, {33.0, 7.25, -1.57}, {40.0, 7.25, 0.0}};
  const std::vector<Pose2> behind{
      {20.0, 17.45, 0.0}, {33.0, 17.45, 0.0}, {33.0, 7.25, -1.57}, {40.0, 7.25, 0.0}};
  auto cross = [&](const std::vector<Pose2>& route) {
    std::vector<Passage> out;
    for (const Passage& p : Passages(s, route)) {
      if (p.section.rfind("corridor_cross_middle", 0) == 0) out.push_back(p);
    }
    return out;
  };
  const std::vector<Passage> a = cross(from_west), b = cross(from_east), c = cross(behind);
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].direction, b[k].direction) << a[k].section;  // the same way through
    EXPECT_NE(a[k].direction, 0) << a[k].section;
  }
  EXPECT_FALSE(SameWayIn(a.front(), b.front()));
  EXPECT_TRUE(SameWayIn(a.front(), c.front()));
  SectionReservations r(s);
  EXPECT_TRUE(r.Request("bed_1", 1.0, 1.0, a));
  EXPECT_TRUE(r.Request("bed_2", 1.0, 2.0, c));   // behind bed_1: follows it in
  EXPECT_FALSE(r.Request("cart_1", 0.7, 3.0, b));  // the other way in: waits
  EXPECT_EQ(r.BlockedBy("cart_1"), "bed_1");
  // A route that starts inside has no way in: it agrees with any.
  const std::vector<Passage> inside = cross({{33.0, 14.0, -1.57}, {33.0, 7.25, -1.57}});
  ASSERT_FALSE(inside.empty());
  EXPECT_TRUE(inside.front().way_in.empty());
  EXPECT_TRUE(SameWayIn(inside.front(), b.front()));
}

// The 3 m main corridor east of its junctions is one lane (map::Area::one_lane): cut into
// segments like a narrow corridor, and a bed and a cart, which would pass each other by width
// (1.0 + 0.7 + 3 x 0.4 = 2.9 m), do not meet in it going opposite ways; followers still go.
TEST(SectionReservations, NobodyPassesInAOneLaneCorridorHoweverWideItIs) {
  const std::vector<NarrowSection> s = NarrowSections(map::DefaultFacility());
  int segments = 0;
  for (const NarrowSection& n : s) {
    if (n.corridor != "corridor_main_east") continue;
    ++segments;
    EXPECT_TRUE(n.one_lane) << n.name;
    EXPECT_NEAR(n.width, 3.0, 1e-9);
  }
  EXPECT_EQ(segments, 12);                // 35.2 m in segments of about 3 m
  EXPECT_FALSE(Has(s, "corridor_main"));  // the corridor's own zone stays free floor
  const std::vector<Pose2> east{{28.0, 17.45, 0.0}, {41.5, 17.45, 0.0}};
  const std::vector<Pose2> west{{41.5, 17.45, 3.14}, {28.0, 17.45, 3.14}};
  const std::vector<Passage> pe = Passages(s, east);
  const std::vector<Passage> pw = Passages(s, west);
  ASSERT_FALSE(pe.empty());
  ASSERT_FALSE(pw.empty());
  for (std::size_t k = 0; k + 1 < pe.size(); ++k) EXPECT_EQ(pe[k].direction, +1) << pe[k].section;
  // The route ends in its last segment: it stops there, so nobody may follow it in there.
  EXPECT_EQ(pe.back().direction, 0);
  std::vector<Passage> through = pe;  // a route on along the corridor, the same way
  through.back().direction = +1;
  SectionReservations r(s);
  EXPECT_TRUE(r.Request("bed_1", 1.0, 1.0, through));
  EXPECT_TRUE(r.Request("cart_2", 0.7, 2.0, through));  // behind bed_1, the same way
  EXPECT_FALSE(r.Request("cart_1", 0.7, 3.0, pw));      // head-on: waits
  EXPECT_EQ(r.BlockedBy("cart_1"), "bed_1");
  SectionReservations ends(s);
  EXPECT_TRUE(ends.Request("bed_1", 1.0, 1.0, pe));
  EXPECT_FALSE(ends.Request("cart_2", 0.7, 2.0, through));  // bed_1 will stand in its way
  // A robot standing in it (waiting there) keeps a bed out; an offline one is an obstacle the bed
  // drives by (1.0 + 1.0 + 3 x 0.15 m fit 3 m), as it would by a trolley left there.
  SectionReservations q(s);
  q.SetOccupied("bed_9", 1.0, {pe[1].section});
  EXPECT_FALSE(q.Request("bed_1", 1.0, 1.0, pe));
  EXPECT_EQ(q.BlockedBy("bed_1"), "bed_9");
  q.SetOccupied("bed_9", 1.0, {pe[1].section}, /*obstacle=*/true);
  EXPECT_EQ(q.GrantWaiting(), std::vector<std::string>{"bed_1"});
  // In a wide corridor not marked one lane the same two would pass.
  const std::vector<NarrowSection> free = NarrowSections(WardWithAFreeMainCorridor());
  EXPECT_TRUE(Passages(free, east).empty());
}

}  // namespace
}  // namespace wardfleet::fleet
