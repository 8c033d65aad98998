#pragma once
// Which ceiling sensors (ISNs) are heard, and where the floor is blind (docs/server.md, "ISN
// silence"). An ISN whose detection frames stop for longer than `silence_timeout` is silent (an
// ISN that sees nothing still sends empty frames, so silence is a fault, not an empty room). Its
// blind area is its field of view on the floor (facility IsnMount::FloorCoverage) less what a
// live ISN sees: a point is blind when a silent ISN covers it and no live one does. Robots whose
// position, or whose route over the next seconds, is blind are limited to a slow speed: there,
// nothing tells the server about people or objects the robot may meet. Deterministic: times are
// arguments.

#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "wardfleet/map/facility.hpp"

namespace wardfleet::map {

using controller::Vec2;

struct IsnChange {
  std::string isn_id;
  bool silent = false;  ///< true: went silent; false: heard again
  double last_heard = 0.0;  ///< s; when last heard (the start time if never)
};

class IsnHealth {
 public:
  /// The facility's ISNs, none heard yet, at `start` (s; kept for the ISNs' last_heard until the
  /// first is heard). Throws std::invalid_argument for a
  /// timeout that is not positive.
  IsnHealth(const map::Facility& facility, double start, double silence_timeout = 1.0);

  /// A frame from `isn_id` arrived at `t`. False (and nothing noted) for an ISN the facility does
  /// not have.
  bool Heard(const std::string& isn_id, double t);
  /// The ISNs that went silent, or were heard again, since the last call. Before any ISN has been
  /// heard none is silent (the sensors may start after the server); after that, an ISN never
  /// heard is silent once `silence_timeout` has passed since the first ISN was heard.
  std::vector<IsnChange> Update(double now);

  bool IsSilent(const std::string& isn_id) const;
  std::vector<std::string> Silent() const;
  /// Whether p is blind as of the last Update: inside a silent ISN's floor coverage and no live
  /// ISN's.
  bool IsBlind(const Vec2& p) const;
  /// The floor coverage polygon of an ISN of the facility (empty for an unknown id).
  std::span<const Vec2> Coverage(const std::string& isn_id) const;

  /// m/s; the speed limit for a robot at `position` whose route passes `route_window` (the route's
  /// points over the next seconds): `blind_speed` when any of them is blind, else +infinity.
  double SpeedLimit(const Vec2& position, std::span<const Vec2> route_window,
                    double blind_speed) const;

 private:
  struct Isn {
    std::vector<Vec2> coverage;
    double last_heard = 0.0;
    bool heard = false;
    bool silent = false;
  };
  double silence_timeout_;
  std::optional<double> first_heard_;  // when the first frame of any ISN came
  std::map<std::string, Isn> isns_;
};

}  // namespace wardfleet::map
