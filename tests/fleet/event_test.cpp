// The fleet's events (fleet/event.hpp): each kind's words, as the logs, the FleetAlarm topic and
// `simulate --events` print them, and its name for machines.

#include "wardfleet/fleet/event.hpp"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <utility>
#include <vector>

namespace wardfleet::fleet {
namespace {

using namespace event;

FleetEvent Of(EventWhat what, std::string robot = "bed_1", std::string job = "t-7") {
  return FleetEvent{TimeAt(12.5), std::move(robot), std::move(job), std::move(what)};
}

TEST(FleetEvent, EveryKindInWords) {
  const controller::Pose2 at{18.24, 16.75, 0.0};
  const std::vector<std::pair<EventWhat, std::string>> cases = {
      {Submitted{JobKind::kPatientTransfer, "bay_03", "radiology", Priority::kUrgent, "ward-3"},
       "submitted: patient_transfer bay_03 -> radiology (urgent, ward-3)"},
      {Rejected{"unknown place 'bay_99'"}, "rejected: unknown place 'bay_99'"},
      {JobChanged{JobState::kAtPickup, "arrived at bay_03"}, "job at_pickup: arrived at bay_03"},
      {JobResumed{JobState::kToDropoff}, "resumed after a restart in to_dropoff"},
      {BackWithLoad{"bay_03"},
       "back at bay_03 with cancelled job t-7's load: waiting for staff to take it off"},
      {LoadTakenOff{true, "bay_03", "nurse.kim"},
       "patient back at bay_03, taken off (confirmed by nurse.kim)"},
      {LoadTakenOff{false, "supply_a", "porter.li"},
       "load back at supply_a, taken off (confirmed by porter.li)"},
      {ModeChanged{RobotMode::kIdle, RobotMode::kWorking}, "mode idle -> working"},
      {Sent{Leg::kToPickup, "bay_03", 23.46, false, std::nullopt}, "to_pickup bay_03 (23.5 m)"},
      {Sent{Leg::kHome, "parking_01", 0.0, true, std::nullopt}, "home parking_01 (there already)"},
      {Sent{Leg::kGoTo, "lift_a", 0.0, false, planner::RouteStatus::kTimeout},
       "go_to lift_a: no route yet (timeout), retrying"},
      {HomeTaken{"parking_01", "cart_2", "parking_02"},
       "home parking_01 is taken by cart_2: parks at parking_02"},
      {PlaceTaken{"bay_01", "bed_2"}, "waits: bay_01 is taken by bed_2"},
      {Arrived{"lift_a"}, "arrived at lift_a"},
      {Parked{"parking_02"}, "parked at parking_02"},
      {ChargingAt{"charger_1"}, "charging at charger_1"},
      {Charged{0.9}, "charged (90.0 %)"},
      {BackOnline{}, "back online"},
      {FaultCleared{}, "fault cleared"},
      {Removed{at, "nurse.kim"}, "removed from the floor at (18.2, 16.8) by nurse.kim"},
      {LoadAboardAlarm{"robot bed_1 offline (no report for 2.1 s)", true, at},
       "alarm: robot bed_1 offline (no report for 2.1 s) with the patient aboard at (18.2, 16.8): "
       "staff must take over"},
      {LoadAboardAlarm{"robot cart_1 reports a fault", false, at},
       "alarm: robot cart_1 reports a fault with the load aboard at (18.2, 16.8): staff must take "
       "over"},
      {ReturningLoadAlarm{"robot bed_1 reports a fault"},
       "alarm: robot bed_1 reports a fault returning cancelled job t-7's load: staff must take "
       "over"},
      {InTheWayAlarm{"bed_1 offline", at, {"junction_a", "junction_b"}},
       "alarm: bed_1 offline at (18.2, 16.8) in junction_a, junction_b, in the others' way: staff "
       "to move it off the floor, then confirm with `wardfleet removed bed_1`"},
      {InTheWayAlarm{"bed_1 offline", at, {}},
       "alarm: bed_1 offline at (18.2, 16.8), in the others' way: staff to move it off the floor, "
       "then confirm with `wardfleet removed bed_1`"},
      {EmergencyStop{"", 4}, "emergency stop of the fleet: 4 robots"},
      {EmergencyStop{"ward_east", 1}, "emergency stop in ward_east: 1 robot"},
      {Reserves{{"corridor_main/3", "corridor_main/4", "corridor_main/5", "junction_a"}, 7.96},
       "reserves corridor_main/3-5, junction_a (8.0 m ahead)"},
      {WaitsForSection{"door_radiology", "cart_2", true},
       "waits for door_radiology (held by cart_2) before its entry"},
      {WaitsForSection{"door_radiology", "", false}, "waits for door_radiology where it is"},
      {FollowsNewRoute{}, "replanned by the coordinator: narrow sections follow the new route"},
      {Granted{{"corridor_main/1", "corridor_main/2"}, "bay_03"},
       "granted corridor_main/1-2: on to bay_03"},
      {MakesWay{"cart_2", -1.5, false}, "deadlock with cart_2: makes way, 1.5 m back"},
      {MakesWay{"cart_2", 0.5, true}, "deadlock with cart_2: makes way, 0.5 m to its left"},
      {InTheWay{"bed_2", InTheWay::Then::kGoesHome, ""}, "in the way of bed_2: goes home"},
      {InTheWay{"bed_2", InTheWay::Then::kMakesWayAndComesBack, "lift_a"},
       "in the way of bed_2: makes way, then back to lift_a"},
      {InTheWay{"bed_2", InTheWay::Then::kParks, "parking_03"},
       "in the way of bed_2: parks at parking_03"},
      {GoesFirstInCycle{{"bed_2", "cart_1"}}, "waits in a cycle with bed_2, cart_1: goes first"},
      {BacksOut{20.0, 0.8},
       "stuck for 20.0 s against a wall: backs out 0.8 m straight, then replans"},
      {StuckAlone{20.0}, "stuck for 20.0 s with no robot near: replans"},
      {WaitsElsewhere{"door_lab"}, "does not get to its wait pose: waits for door_lab elsewhere"},
      {StaysOutOfTheWay{"parking_01"}, "stuck: stays at parking_01, out of the way"},
      {LetsGoFirst{"cart_2", {"door_lab"}},
       "stuck behind cart_2, which waits for door_lab: lets it go first"},
      {WaitsOffItsWay{"cart_2", "door_lab"},
       "deadlock with cart_2: waits for door_lab off its way"},
      {NoPlaceToBackOff{"cart_2"}, "deadlock with cart_2: no free place to back off to, replans"},
      {BacksOffTo{"cart_2", "parking_02"}, "deadlock with cart_2: backs off to parking_02"},
      {ResumesWhile{Leg::kToDropoff, "radiology", "cart_2", ResumesWhile::Other::kYields},
       "resumes to_dropoff radiology while cart_2 yields"},
      {ResumesWhile{Leg::kHome, "parking_01", "cart_2", ResumesWhile::Other::kBacksOff},
       "resumes home parking_01 while cart_2 backs off"},
      {BackOffDone{"cart_2", "", Leg::kToPickup, "bay_03"},
       "made way for cart_2: resumes to_pickup bay_03"},
      {BackOffDone{"", "", Leg::kToPickup, "bay_03"}, "backed out: resumes to_pickup bay_03"},
      {BackOffDone{"", "parking_02", Leg::kToPickup, "bay_03"},
       "backed off to parking_02: resumes to_pickup bay_03"},
      {Standstill{60.0, Leg::kToPickup, "bay_10"},
       "deadlock: not moved for 60 s while to_pickup bay_10"},
  };
  std::set<std::size_t> kinds;
  for (const auto& [what, text] : cases) {
    kinds.insert(what.index());
    EXPECT_EQ(Describe(Of(what)), text);
  }
  // Every kind is in the table above.
  EXPECT_EQ(kinds.size(), std::variant_size_v<EventWhat>);
}

TEST(FleetEvent, KindNamesAreDistinctSnakeCase) {
  std::set<std::string> names;
  for (std::size_t i = 0; i < std::variant_size_v<EventWhat>; ++i) {
    // A default of each alternative, by index.
    EventWhat what;
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      ((i == I ? (what = std::variant_alternative_t<I, EventWhat>{}, 0) : 0), ...);
    }
    (std::make_index_sequence<std::variant_size_v<EventWhat>>{});
    const std::string name = KindName(what);
    EXPECT_FALSE(name.empty());
    for (char c : name) EXPECT_TRUE((c >= 'a' && c <= 'z') || c == '_') << name;
    names.insert(name);
  }
  EXPECT_EQ(names.size(), std::variant_size_v<EventWhat>);
}

TEST(FleetEvent, SectionNamesJoinARunOfOneCorridorsSegments) {
  EXPECT_EQ(SectionNames({}), "");
  EXPECT_EQ(SectionNames({"door_lab"}), "door_lab");
  EXPECT_EQ(SectionNames({"c/3", "c/4", "c/5", "d/1", "door"}), "c/3-5, d/1, door");
  EXPECT_EQ(SectionNames({"c/3", "c/x/1"}), "c/3, c/x/1");
}

}  // namespace
}  // namespace wardfleet::fleet
