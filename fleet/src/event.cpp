#include "wardfleet/fleet/event.hpp"

#include <cmath>
#include <cstdio>
#include <string>
#include <type_traits>

#include "overloaded.hpp"
#include "wardfleet/controller/checks.hpp"

namespace wardfleet::fleet {

namespace {

using controller::FormatFixed;

std::string At(const controller::Pose2& p) {
  return "(" + FormatFixed(p.x, 1) + ", " + FormatFixed(p.y, 1) + ")";
}

std::string Joined(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string Seconds(double t) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", t);
  return text;
}

}  // namespace

std::string SectionNames(const std::vector<std::string>& sections) {
  std::string out;
  for (std::size_t i = 0; i < sections.size();) {
    const std::string& name = sections[i];
    const std::size_t slash = name.rfind('/');
    std::size_t j = i + 1;
    if (slash != std::string::npos) {
      const std::string stem = name.substr(0, slash + 1);
      while (j < sections.size() && sections[j].rfind(stem, 0) == 0 &&
             sections[j].find('/', stem.size()) == std::string::npos) {
        ++j;
      }
    }
    out += (out.empty() ? "" : ", ") + name;
    if (j > i + 1) out += "-" + sections[j - 1].substr(slash + 1);
    i = j;
  }
  return out;
}

std::string Describe(const FleetEvent& e) {
  using namespace event;
  return std::visit(
      Overloaded{
          [](const Submitted& w) {
            return std::string("submitted: ") + ToString(w.kind) + " " + w.pickup + " -> " +
                   w.dropoff + " (" + ToString(w.priority) + ", " + w.requester + ")";
          },
          [](const Rejected& w) { return "rejected: " + w.error; },
          [](const JobChanged& w) { return std::string("job ") + ToString(w.to) + ": " + w.cause; },
          [](const JobResumed& w) {
            return std::string("resumed after a restart in ") + ToString(w.state);
          },
          [&e](const BackWithLoad& w) {
            return "back at " + w.place + " with cancelled job " + e.job_id +
                   "'s load: waiting for staff to take it off";
          },
          [](const LoadTakenOff& w) {
            return std::string(w.patient ? "patient" : "load") + " back at " + w.place +
                   ", taken off (confirmed by " + w.by + ")";
          },
          [](const ModeChanged& w) {
            return std::string("mode ") + ToString(w.from) + " -> " + ToString(w.to);
          },
          [](const Sent& w) {
            std::string text = std::string(ToString(w.leg)) + " " + w.place;
            if (w.there_already) return text + " (there already)";
            if (w.no_route) {
              return text + ": no route yet (" + planner::ToString(*w.no_route) + "), retrying";
            }
            return text + " (" + FormatFixed(w.route_length, 1) + " m)";
          },
          [](const HomeTaken& w) {
            return "home " + w.home + " is taken by " + w.other + ": parks at " + w.parks_at;
          },
          [](const PlaceTaken& w) { return "waits: " + w.place + " is taken by " + w.other; },
          [](const Arrived& w) { return "arrived at " + w.place; },
          [](const Parked& w) { return "parked at " + w.place; },
          [](const ChargingAt& w) { return "charging at " + w.place; },
          [](const Charged& w) {
            return "charged (" + FormatFixed(100.0 * w.state_of_charge, 1) + " %)";
          },
          [](const BackOnline&) { return std::string("back online"); },
          [](const FaultCleared&) { return std::string("fault cleared"); },
          [](const Removed& w) { return "removed from the floor at " + At(w.at) + " by " + w.by; },
          [](const LoadAboardAlarm& w) {
            return "alarm: " + w.why +
                   (w.patient ? " with the patient aboard" : " with the load aboard") + " at " +
                   At(w.at) + ": staff must take over";
          },
          [&e](const ReturningLoadAlarm& w) {
            return "alarm: " + w.why + " returning cancelled job " + e.job_id +
                   "'s load: staff must take over";
          },
          [&e](const InTheWayAlarm& w) {
            return "alarm: " + w.why + " at " + At(w.at) +
                   (w.in.empty() ? "" : " in " + Joined(w.in)) +
                   ", in the others' way: staff to move it off the floor, then confirm with "
                   "`wardfleet removed " +
                   e.robot_id + "`";
          },
          [](const EmergencyStop& w) {
            return "emergency stop" +
                   (w.zone.empty() ? std::string(" of the fleet") : " in " + w.zone) + ": " +
                   std::to_string(w.robots) + (w.robots == 1 ? " robot" : " robots");
          },
          [](const Reserves& w) {
            return "reserves " + SectionNames(w.sections) + " (" + FormatFixed(w.ahead, 1) +
                   " m ahead)";
          },
          [](const WaitsForSection& w) {
            return "waits for " + w.section +
                   (w.held_by.empty() ? "" : " (held by " + w.held_by + ")") +
                   (w.before_entry ? " before its entry" : " where it is");
          },
          [](const FollowsNewRoute&) {
            return std::string(
                "replanned by the coordinator: narrow sections follow the new route");
          },
          [](const Granted& w) {
            return "granted " + SectionNames(w.sections) + ": on to " + w.place;
          },
          [](const MakesWay& w) {
            return "deadlock with " + w.other + ": makes way, " + FormatFixed(std::abs(w.by), 1) +
                   " m " +
                   (w.sideways ? (w.by >= 0.0 ? "to its left" : "to its right")
                               : (w.by >= 0.0 ? "ahead" : "back"));
          },
          [](const InTheWay& w) {
            std::string text = "in the way of " + w.other + ": ";
            switch (w.then) {
              case InTheWay::Then::kGoesHome:
                return text + "goes home";
              case InTheWay::Then::kMakesWayAndComesBack:
                return text + "makes way, then back to " + w.place;
              case InTheWay::Then::kParks:
                return text + "parks at " + w.place;
            }
            return text;
          },
          [](const GoesFirstInCycle& w) {
            return "waits in a cycle with " + Joined(w.others) + ": goes first";
          },
          [](const BacksOut& w) {
            return "stuck for " + FormatFixed(w.stuck_for, 1) + " s against a wall: backs out " +
                   FormatFixed(w.by, 1) + " m straight, then replans";
          },
          [](const StuckAlone& w) {
            return "stuck for " + FormatFixed(w.stuck_for, 1) + " s with no robot near: replans";
          },
          [](const WaitsElsewhere& w) {
            return "does not get to its wait pose: waits for " + w.section + " elsewhere";
          },
          [](const StaysOutOfTheWay& w) {
            return "stuck: stays at " + w.place + ", out of the way";
          },
          [](const LetsGoFirst& w) {
            return "stuck behind " + w.blocker + ", which waits for " + SectionNames(w.sections) +
                   ": lets it go first";
          },
          [](const WaitsOffItsWay& w) {
            return "deadlock with " + w.other + ": waits for " + w.section + " off its way";
          },
          [](const NoPlaceToBackOff& w) {
            return "deadlock with " + w.other + ": no free place to back off to, replans";
          },
          [](const BacksOffTo& w) {
            return "deadlock with " + w.other + ": backs off to " + w.place;
          },
          [](const ResumesWhile& w) {
            const char* does = w.does == ResumesWhile::Other::kYields     ? " yields"
                               : w.does == ResumesWhile::Other::kMakesWay ? " makes way"
                                                                          : " backs off";
            return "resumes " + std::string(ToString(w.leg)) + " " + w.place + " while " + w.other +
                   does;
          },
          [](const BackOffDone& w) {
            std::string text;
            if (!w.backed_off_to.empty()) {
              text = "backed off to " + w.backed_off_to;
            } else {
              text = w.made_way_for.empty() ? std::string("backed out")
                                            : "made way for " + w.made_way_for;
            }
            return text + ": resumes " + ToString(w.leg) + " " + w.place;
          },
          [](const Standstill& w) {
            return "deadlock: not moved for " + Seconds(w.still_for) + " while " + ToString(w.leg) +
                   " " + w.place;
          },
      },
      e.what);
}

const char* KindName(const EventWhat& what) {
  using namespace event;
  return std::visit(Overloaded{
                        [](const Submitted&) { return "submitted"; },
                        [](const Rejected&) { return "rejected"; },
                        [](const JobChanged&) { return "job_changed"; },
                        [](const JobResumed&) { return "job_resumed"; },
                        [](const BackWithLoad&) { return "back_with_load"; },
                        [](const LoadTakenOff&) { return "load_taken_off"; },
                        [](const ModeChanged&) { return "mode_changed"; },
                        [](const Sent&) { return "sent"; },
                        [](const HomeTaken&) { return "home_taken"; },
                        [](const PlaceTaken&) { return "place_taken"; },
                        [](const Arrived&) { return "arrived"; },
                        [](const Parked&) { return "parked"; },
                        [](const ChargingAt&) { return "charging_at"; },
                        [](const Charged&) { return "charged"; },
                        [](const BackOnline&) { return "back_online"; },
                        [](const FaultCleared&) { return "fault_cleared"; },
                        [](const Removed&) { return "removed"; },
                        [](const LoadAboardAlarm&) { return "load_aboard_alarm"; },
                        [](const ReturningLoadAlarm&) { return "returning_load_alarm"; },
                        [](const InTheWayAlarm&) { return "in_the_way_alarm"; },
                        [](const EmergencyStop&) { return "emergency_stop"; },
                        [](const Reserves&) { return "reserves"; },
                        [](const WaitsForSection&) { return "waits_for_section"; },
                        [](const FollowsNewRoute&) { return "follows_new_route"; },
                        [](const Granted&) { return "granted"; },
                        [](const MakesWay&) { return "makes_way"; },
                        [](const InTheWay&) { return "in_the_way"; },
                        [](const GoesFirstInCycle&) { return "goes_first_in_cycle"; },
                        [](const BacksOut&) { return "backs_out"; },
                        [](const StuckAlone&) { return "stuck_alone"; },
                        [](const WaitsElsewhere&) { return "waits_elsewhere"; },
                        [](const StaysOutOfTheWay&) { return "stays_out_of_the_way"; },
                        [](const LetsGoFirst&) { return "lets_go_first"; },
                        [](const WaitsOffItsWay&) { return "waits_off_its_way"; },
                        [](const NoPlaceToBackOff&) { return "no_place_to_back_off"; },
                        [](const BacksOffTo&) { return "backs_off_to"; },
                        [](const ResumesWhile&) { return "resumes_while"; },
                        [](const BackOffDone&) { return "back_off_done"; },
                        [](const Standstill&) { return "standstill"; },
                    },
                    what);
}

}  // namespace wardfleet::fleet
