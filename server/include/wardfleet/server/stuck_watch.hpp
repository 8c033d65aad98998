#pragma once
// The stuck watch for the robots the server drives itself (`serve --goal`, `--tour`; the job
// manager watches its own): docs/server.md, "Stuck robots". A robot on its way that has neither
// moved stuck_distance nor turned stuck_turn for stuck_time is stuck. With no other robot within
// range it is routed again from where it stands; with one, one of the two makes way by a straight
// move along its own axis away from the other (no turn, which the other may stand in the way of),
// waits until the other has moved on, and is then routed again.
//
// Deterministic, no clock of its own: the caller passes the time, the robots, and what it knows of
// the walls (a callback); the watch says what to do.

#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/fleet/robot.hpp"

namespace wardfleet::server {

using controller::Pose2;

struct StuckWatchSettings {
  double stuck_time = 20.0;        ///< s without progress; > 0
  double stuck_distance = 0.3;     ///< m the C.G. must move to count as progress; > 0
  double stuck_turn = 0.3;         ///< rad the heading must turn to count as progress; > 0
  double range = 5.0;              ///< m: another robot this near (centres) is what it waits for
  double make_way_distance = 2.0;  ///< m, the longest move (then 3/4 and 1/2 of it); > 0
  double robot_clearance = 0.3;    ///< m the swept footprint keeps from every other robot
  double other_moved = 1.0;        ///< m the other must move before the one that made way goes on
  double make_way_wait = 20.0;     ///< s from the start of the move, at most, before it goes on
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// One robot as the watch sees it, this update.
struct WatchedRobot {
  std::string id;
  fleet::RobotKind kind = fleet::RobotKind::kBed;
  double length = 0.0, width = 0.0;  ///< m, the footprint, centred on `pose`
  Pose2 pose;
  bool on_its_way = false;  ///< driving, turning or docking towards its goal (or making way)
  bool arrived = false;     ///< its current move has ended (at its goal, or at the end of making way)
  bool movable = false;     ///< the server may send it somewhere (it has a goal of the server's)
};

struct StuckAction {
  enum class Kind {
    kReplan,   ///< route `robot` to its goal again, from where it stands
    kMakeWay,  ///< send `robot` straight to `to` (its own heading), out of `other`'s way
    kResume,   ///< `robot` made way for `other`: route it to its goal again
  };
  Kind kind = Kind::kReplan;
  std::string robot;
  std::string stuck;  ///< the robot found stuck (kReplan, kMakeWay)
  std::string other;  ///< what it waits for (kMakeWay, kResume; kReplan when no move was found)
  Pose2 to;           ///< kMakeWay
};
const char* ToString(StuckAction::Kind kind);

class StuckWatch {
 public:
  /// Whether a rectangle (length x width on `centre`) keeps clear of the walls and whatever else
  /// the map holds (the watch itself checks the other robots).
  using AreaClear = std::function<bool(const Pose2& centre, double length, double width)>;

  /// Throws std::invalid_argument for invalid settings.
  explicit StuckWatch(StuckWatchSettings settings = {});

  /// One look at the robots at time t (s): what to do now. A robot the watch has sent to make way
  /// (kMakeWay) stays its own until kResume; in between it is not watched.
  std::vector<StuckAction> Update(double t, std::span<const WatchedRobot> robots,
                                  const AreaClear& clear);

  bool making_way(const std::string& id) const { return way_.count(id) > 0; }
  int times_stuck(const std::string& id) const;
  /// Forgets a robot (lost, or given a new goal by the caller).
  void Forget(const std::string& id);
  const StuckWatchSettings& settings() const { return s_; }

 private:
  struct Progress {
    Pose2 pose;
    double since = 0.0;
    int stuck = 0;
  };
  struct MakingWay {
    std::string other;
    Pose2 other_pose;
    double until = 0.0;
  };
  // A straight move of `r` away from `other` that is clear, or nullopt.
  std::optional<Pose2> MakeWayMove(const WatchedRobot& r, const WatchedRobot& other,
                                   std::span<const WatchedRobot> robots,
                                   const AreaClear& clear) const;

  StuckWatchSettings s_;
  std::map<std::string, Progress> progress_;
  std::map<std::string, MakingWay> way_;
};

}  // namespace wardfleet::server
