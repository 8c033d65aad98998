#include "wardfleet/fleet/task.hpp"

namespace wardfleet::fleet {

const char* ToString(RobotMode mode) {
  switch (mode) {
    case RobotMode::kIdle:
      return "idle";
    case RobotMode::kWorking:
      return "working";
    case RobotMode::kCharging:
      return "charging";
    case RobotMode::kPaused:
      return "paused";
    case RobotMode::kError:
      return "error";
    case RobotMode::kOffline:
      return "offline";
  }
  return "?";
}

const char* ToString(Leg leg) {
  switch (leg) {
    case Leg::kNone:
      return "none";
    case Leg::kHome:
      return "home";
    case Leg::kToPickup:
      return "to_pickup";
    case Leg::kAtPickup:
      return "at_pickup";
    case Leg::kToDropoff:
      return "to_dropoff";
    case Leg::kAtDropoff:
      return "at_dropoff";
    case Leg::kReturnLoad:
      return "return_load";
    case Leg::kAtReturn:
      return "at_return";
    case Leg::kToCharger:
      return "to_charger";
    case Leg::kCharge:
      return "charge";
    case Leg::kBackOff:
      return "back_off";
    case Leg::kGoTo:
      return "go_to";
  }
  return "?";
}

bool Driving(Leg leg) {
  return leg == Leg::kHome || leg == Leg::kToPickup || leg == Leg::kToDropoff ||
         leg == Leg::kReturnLoad || leg == Leg::kToCharger || leg == Leg::kBackOff ||
         leg == Leg::kGoTo;
}

Mode ModeOf(RobotMode m) {
  switch (m) {
    case RobotMode::kIdle:
      return mode::Idle{};
    case RobotMode::kWorking:
      return mode::Working{};
    case RobotMode::kCharging:
      return mode::Charging{};
    case RobotMode::kPaused:
      return mode::Paused{};
    case RobotMode::kError:
      return mode::Error{};
    case RobotMode::kOffline:
      return mode::Offline{};
  }
  return mode::Idle{};
}

Leg LegOf(const Task& t) {
  if (const auto* g = std::get_if<task::Going>(&t)) return g->leg;
  if (const auto* s = std::get_if<task::Staying>(&t)) return s->leg;
  if (std::holds_alternative<task::BackingOff>(t)) return Leg::kBackOff;
  return Leg::kNone;
}

const std::string& PlaceOf(const Task& t) {
  if (const auto* s = std::get_if<task::Standing>(&t)) return s->at;
  if (const auto* g = std::get_if<task::Going>(&t)) return g->place;
  if (const auto* s = std::get_if<task::Staying>(&t)) return s->place;
  return std::get<task::BackingOff>(t).refuge;
}

Task TaskOn(Leg leg, std::string place) {
  if (leg == Leg::kNone) return task::Standing{std::move(place)};
  if (!Driving(leg)) return task::Staying{leg, std::move(place)};
  return task::Going{leg, std::move(place)};
}

bool WaitingFor(const Task& t) {
  if (const auto* g = std::get_if<task::Going>(&t)) return g->waiting;
  if (const auto* b = std::get_if<task::BackingOff>(&t)) return b->waiting;
  return false;
}

}  // namespace wardfleet::fleet
