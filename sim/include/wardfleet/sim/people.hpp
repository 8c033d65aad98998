#pragma once
// Simulated people for `wardfleet sim` (docs/sim.md): they walk between corridor waypoints at
// 1.0 to 1.4 m/s, seeded, on straight legs that stay in the corridors.
//
// The waypoints come from the facility: the places that are in no room (parking, chargers, ...),
// and for each open door the two points 1 m either side of it along its normal. Only those in no
// room, inside the floor and at least `clearance` from anything solid (map::DistanceGrid of the
// facility's solid pieces) are kept. Two waypoints are joined by a leg when the straight segment
// between them keeps that clearance and enters no room, sampled every 5 cm.

#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/map/facility.hpp"

namespace wardfleet::sim {

class Walkways {
 public:
  /// Throws std::invalid_argument when clearance is not in (0, 2].
  explicit Walkways(const map::Facility& facility, double clearance = 0.45);

  std::span<const controller::Vec2> waypoints() const { return points_; }
  /// The waypoints a leg joins waypoint i to.
  std::span<const int> neighbours(int i) const { return links_[static_cast<std::size_t>(i)]; }
  /// Waypoints with at least one leg.
  std::span<const int> connected() const { return connected_; }

 private:
  std::vector<controller::Vec2> points_;
  std::vector<std::vector<int>> links_;
  std::vector<int> connected_;
};

/// One person walking the walkways: from a random connected waypoint, leg after leg to a random
/// neighbour (not straight back unless it is the only one), each leg at a speed drawn from
/// [min_speed, max_speed]. A 0.5 x 0.5 m box to the sensors.
class Person {
 public:
  static constexpr double kSize = 0.5;  ///< m, the side of the square a person occupies

  /// Throws std::invalid_argument when the walkways have no leg, or the speeds are not
  /// 0 < min_speed <= max_speed.
  Person(const Walkways& walkways, std::uint64_t seed, double min_speed = 1.0,
         double max_speed = 1.4);

  /// Walks on for dt seconds.
  void Advance(double dt);
  /// Whether walking on would take this person into one of `outlines` (robots' footprints): the
  /// person's square moved `look_ahead` metres along its heading comes within `clearance` of one.
  /// People give way to a robot in their path (they wait until it has gone), as people in a
  /// hospital corridor do for a bed; they do not step aside (docs/sim.md).
  bool WouldWalkInto(std::span<const controller::ConvexPolygon> outlines, double look_ahead = 0.5,
                     double clearance = 0.2) const;
  /// Walks on for dt seconds, giving way: while walking on would take it into one of `robots`
  /// (WouldWalkInto) it waits instead, for at most `max_wait` seconds in a row; then it turns back
  /// the way it came (towards the waypoint it last left), as a person does whose way a standing bed
  /// blocks. Returns whether it waited (or turned) this step rather than walked.
  bool WalkOn(double dt, std::span<const controller::ConvexPolygon> robots, double max_wait = 5.0);
  double waited() const { return waited_; }  ///< s, waiting in a row so far
  int turned_back() const { return turned_back_; }
  controller::Vec2 position() const { return position_; }
  double heading() const { return heading_; }
  double speed() const { return speed_; }

 private:
  void NextLeg();

  const Walkways* walkways_;
  std::mt19937_64 rng_;
  double min_speed_, max_speed_;
  int from_ = -1, to_ = -1;
  controller::Vec2 position_ = controller::Vec2::Zero();
  double heading_ = 0.0, speed_ = 0.0;
  double waited_ = 0.0;
  int turned_back_ = 0;
};

}  // namespace wardfleet::sim
