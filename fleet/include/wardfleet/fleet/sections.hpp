#pragma once
// Narrow sections (issue 5, "Traffic between robots"): the parts of a facility where two robots
// cannot pass each other (a 2.4 m corridor for two 1.0 m beds, a door), derived from the facility,
// and the reservations that let only robots that can share one into it at a time. A robot is
// granted every narrow section its route crosses at once (all or nothing: nobody holds one section
// while waiting for another, so reservations alone never deadlock); until then it waits before
// the first, outside every section. docs/jobs.md, "Narrow sections".
//
// Core module: deterministic, no clock (times are arguments).
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/map/facility.hpp"

namespace wardfleet::fleet {

struct NarrowSection {
  std::string name;                         ///< the zone's or door's name
  std::vector<controller::Vec2> polygon;    ///< the floor area (counter-clockwise)
  controller::Vec2 axis = controller::Vec2::UnitX();  ///< unit, along the way through it
  double width = 0.0;                       ///< m, clear width across the axis
  /// A door's section: a route passes it only when it goes through the opening (points on both
  /// sides of the wall inside the polygon), not when it drives along the corridor past it.
  bool door = false;
  controller::Vec2 center = controller::Vec2::Zero();  ///< a door's position
};

struct SectionSettings {
  /// m; the margin kept between two passing robots and from each to the walls.
  double margin = 0.15;
  /// m; the widest robot pair the fleet has (default: two beds, 1.0 m each): sections narrower
  /// than this pair's width plus three margins are narrow.
  double widest_pair = 2.0;
  /// m; a door's section reaches this far either side of the door.
  double door_depth = 1.5;
};

/// The narrow sections of a facility: every rectangular zone narrower than
/// widest_pair + 3 * margin, and every open door narrower than that.
std::vector<NarrowSection> NarrowSections(const map::Facility& facility,
                                          const SectionSettings& settings = {});

/// A robot's passage through one section along its route: which way it goes (+1 along the axis,
/// -1 against it, 0 when it turns or stands inside).
struct Passage {
  std::string section;
  int direction = 0;
  double entry_s = 0.0;  ///< m along the route where it enters
  double exit_s = 0.0;   ///< m along the route where it leaves for good
};

/// The sections a route (densified to 0.25 m) crosses, in the order it enters them.
std::vector<Passage> Passages(const std::vector<NarrowSection>& sections,
                              const std::vector<controller::Pose2>& route);

class SectionReservations {
 public:
  explicit SectionReservations(std::vector<NarrowSection> sections, SectionSettings settings = {});

  /// Asks for every passage of `robot` (width m, rank: lower goes first among waiting robots,
  /// e.g. -priority weight then request time). Granted when none conflicts with a holder or with
  /// a better-ranked request still waiting: two robots conflict in a section when they go opposite
  /// ways (or either turns inside) and their widths plus three margins exceed its width. A robot's
  /// earlier request is replaced. Returns whether it is granted now.
  bool Request(const std::string& robot, double width, double rank,
               const std::vector<Passage>& passages);
  /// Whether the robot holds all it asked for.
  bool Granted(const std::string& robot) const;
  /// Gives up one section (the robot left it for good) or all (job done, robot offline).
  void Release(const std::string& robot, const std::string& section);
  void ReleaseAll(const std::string& robot);
  /// Grants waiting requests that can go now, best rank first; returns the robots granted.
  std::vector<std::string> GrantWaiting();
  /// The robots holding a section, and the robot a waiting robot waits for (empty when none).
  std::vector<std::string> Holders(const std::string& section) const;
  std::string BlockedBy(const std::string& robot) const;
  const std::vector<NarrowSection>& sections() const { return sections_; }
  const NarrowSection* Find(const std::string& name) const;

 private:
  struct Claim {
    double width = 0.0;
    double rank = 0.0;
    std::vector<Passage> passages;
    bool granted = false;
  };
  bool Conflict(const Claim& a, const Claim& b) const;

  std::vector<NarrowSection> sections_;
  SectionSettings s_;
  std::map<std::string, Claim> claims_;
};

}  // namespace wardfleet::fleet
