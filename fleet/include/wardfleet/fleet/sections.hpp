#pragma once
// Narrow sections (issue 5, "Traffic between robots"): the parts of a facility where two robots
// cannot pass each other (a 2.4 m corridor for two 1.0 m beds, a door), derived from the facility,
// and the reservations that let only robots that can share one into it at a time. The sections a
// route crosses are grouped into chains (Chains: sections so close together that a robot cannot
// stop between them outside every section). A robot asks for one chain at a time, all of it at
// once, when it comes near it; while it waits for a chain it holds nothing and stands outside
// every section, so reservations alone never deadlock (no hold-and-wait). docs/lifecycle.md,
// "Narrow sections".
//
// Core module: deterministic, no clock (times are arguments).
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/map/facility.hpp"

namespace wardfleet::fleet {

struct NarrowSection {
  std::string name;                                   ///< the zone's or door's name
  std::vector<controller::Vec2> polygon;              ///< the floor area (counter-clockwise)
  controller::Vec2 axis = controller::Vec2::UnitX();  ///< unit, along the way through it
  double width = 0.0;                                 ///< m, clear width across the axis
  /// A door's section: a route passes it only when it goes through the opening (points on both
  /// sides of the wall inside the polygon), not when it drives along the corridor past it.
  bool door = false;
  controller::Vec2 center = controller::Vec2::Zero();  ///< a door's position
  /// A junction zone (map::Area::junction): robots turn inside and cannot keep out of each
  /// other's way, so it is granted to one robot at a time, whatever its width.
  bool junction = false;
  /// A corridor marked one lane (map::Area::one_lane): robots may follow each other through it,
  /// never pass, whatever its width.
  bool one_lane = false;
  /// A segment of a long narrow corridor (SectionSettings::segment_length): the corridor's name,
  /// and the segment's 1-based index from the corridor's first vertex; empty and 0 otherwise.
  std::string corridor;
  int segment = 0;
};

struct SectionSettings {
  /// m; the margin kept between two passing robots and from each to the walls.
  double margin = 0.15;
  /// m; the widest robot pair the fleet has (default: two beds, 1.0 m each): sections narrower
  /// than this pair's width plus three margins are narrow.
  double widest_pair = 2.0;
  /// m; two robots going opposite ways share a section only when their widths plus three of
  /// these fit its width. Larger than `margin`: with 0.15 m a bed and a cart (2.15 m) were let
  /// into the 2.4 m cross corridor from both ends, met head-on and stood (the MPCs hold each
  /// robot near the centre line); with 0.4 m nothing passes in a 2.4 m corridor.
  double passing_margin = 0.4;
  /// m; a door's section reaches this far either side of the door.
  double door_depth = 1.5;
  /// m; a narrow corridor longer than this is cut across its axis into segments about this long
  /// (NAME/1, NAME/2, ... from its first vertex), each a section of its own. A route through the
  /// corridor still asks for all its segments at once (they touch: one chain), but gives each up
  /// as soon as its footprint has left it, so a robot coming the other way into a part of the
  /// corridor already passed need not wait for the far end. 0: whole corridors (before: a bed
  /// driving the 50 m side corridor held all of it for minutes, and the ward queued behind it).
  double segment_length = 3.0;
  /// m; a corridor zone (a rectangle with no speed limit) narrower than widest_pair plus three of
  /// these is a lane: a section, where the passing rule decides who may meet whom. Any
  /// rectangular zone narrower than widest_pair plus three `margin`s is one too. 0.25 (2.75 m for
  /// two beds): two beds meeting head-on on the MPCs alone jam in corridors of 2.6 m and less and
  /// pass from 2.7 m on (docs/floor-plans.md, "Lanes by width"). `margin` (0.15): only corridors
  /// that no pair can pass at all, as before session 21.
  double lane_margin = 0.25;
  /// Junctions from the geometry: where two corridor zones meet (a crossing, a T, a corner), the
  /// square they share is a junction section, unless junction or one-lane zones or a lane cover
  /// it (a lane's segment reserves the square already: a route that enters it asks for it). Off:
  /// with it, four robots at a crossing of 3 m corridors gridlock in none of 24 orders of arrival
  /// (2 without), and the built-in ward has none; but on the 12 generated-floor runs it cost 55 of
  /// 345 jobs (290, 16 deadlocks: beds turning into doors opposite each other met in front of
  /// them, where no section reserves a corridor's turning room; docs/floor-plans.md, "Four robots
  /// at a crossing"). Before session 24 lanes did not keep it out, and it cost the ward 10 of 600
  /// jobs.
  bool derive_junctions = false;
};

/// The narrow sections of a facility: every rectangular zone narrower than
/// widest_pair + 3 * margin and every corridor zone (no speed limit) narrower than
/// widest_pair + 3 * lane_margin, unless junction or one-lane zones cover 90 % of it (each cut
/// into segments, SectionSettings::segment_length); every open door narrower than
/// widest_pair + 3 * margin; every junction zone, and with derive_junctions the squares where
/// corridor zones meet.
std::vector<NarrowSection> NarrowSections(const map::Facility& facility,
                                          const SectionSettings& settings = {});

/// A robot's passage through one section along its route: which way it goes (+1 along the axis,
/// -1 against it, 0 when it turns or stands inside).
struct Passage {
  std::string section;
  int direction = 0;
  double entry_s = 0.0;  ///< m along the route where it enters
  double exit_s = 0.0;   ///< m along the route where it leaves for good
  /// The way in: unit chords from the route's points 1, 2, 3 and 4 m before the entry to the
  /// entry (fewer where the route starts nearer; none where it starts inside). Two robots follow
  /// each other through a section only when they come in the same way (`SameWayIn`).
  std::vector<controller::Vec2> way_in;
  /// The unit chord from its entry to its exit when the route goes straight through (no turn of
  /// more than about 35 degrees inside, and it does not end there); zero otherwise. In a junction
  /// two robots going straight through it opposite ways pass each other as in a corridor of its
  /// width (SectionReservations).
  controller::Vec2 through = controller::Vec2::Zero();
};

/// Whether two passages of one section come into it the same way: each chord of the one's way in
/// within 60 degrees of the other's chord from as far back (a route starting inside has no way in
/// and agrees with any). Two robots that turn into a cross corridor from opposite ends of the
/// corridor it leaves go the same way through the cross corridor, but meet at its mouth.
bool SameWayIn(const Passage& a, const Passage& b);

/// Whether `p` lies inside one of the sections (their polygons): a place there is in the way of
/// whoever passes it (the tour, a robot parking out of another's way).
bool InAnySection(const std::vector<NarrowSection>& sections, const controller::Vec2& p);

/// The sections a route (densified to 0.25 m) crosses, in the order it enters them.
std::vector<Passage> Passages(const std::vector<NarrowSection>& sections,
                              const std::vector<controller::Pose2>& route);

/// m; how far a waiting robot stays from the section ahead (its front) and from the section behind
/// it (its rear): the wait pose lies its half length plus this before a chain's entry.
inline constexpr double kSectionClearance = 0.6;

/// Consecutive passages of one route that a robot must be granted together: between one and the
/// next there is no room to wait outside every section.
struct SectionChain {
  std::vector<Passage> passages;  ///< in the order the route enters them
  double entry_s = 0.0;           ///< m along the route: the first passage's entry
  double exit_s = 0.0;            ///< m along the route: the last exit of any of its passages
};

/// Groups a route's passages (Passages(sections, route)) into chains for a robot `length` m long.
/// A passage starts a new chain when the route between the chain so far (its last exit) and the
/// passage's entry is at least length + 2 * kSectionClearance long and holds a point (densified to
/// 0.25 m) outside every section where the robot could wait: its centre at least half its length
/// plus kSectionClearance from both ends of the gap, so its rear is clear of the section behind
/// and its front of the one ahead. Otherwise the passage joins the chain (overlapping sections,
/// such as a door opening onto a narrow corridor, are always one chain).
std::vector<SectionChain> Chains(const std::vector<NarrowSection>& sections,
                                 const std::vector<controller::Pose2>& route,
                                 const std::vector<Passage>& passages, double length);

class SectionReservations {
 public:
  explicit SectionReservations(std::vector<NarrowSection> sections, SectionSettings settings = {});

  /// Asks for every passage of `robot` (width m, rank: lower goes first among waiting robots,
  /// e.g. -priority weight then request time). Granted when none conflicts with a holder or with
  /// a better-ranked request still waiting: two robots conflict in a section when they go opposite
  /// ways (or either turns inside) and their widths plus three passing margins exceed its width.
  /// In a junction they conflict unless they follow each other straight through it, or go
  /// straight through it opposite ways and their widths plus three passing margins fit its width
  /// across their way (as they would in a corridor that wide). A robot's earlier request is
  /// replaced. Returns whether it is granted now.
  bool Request(const std::string& robot, double width, double rank,
               const std::vector<Passage>& passages);
  /// Whether the robot holds all it asked for (true when it asked for nothing).
  bool Granted(const std::string& robot) const;
  /// The passages the robot holds or waits for (empty when it has no request).
  std::vector<Passage> Claimed(const std::string& robot) const;
  /// A robot that holds a grant and has a new route: when `passages` name no section it does not
  /// hold already and conflict with no other holder, they replace its claim (it keeps its grant,
  /// and gives up the sections it no longer crosses) and this returns true. Otherwise nothing
  /// changes and it returns false (the caller releases and asks again). A robot granted a chain
  /// keeps it across a replan instead of queueing behind robots that asked after it.
  bool Retain(const std::string& robot, const std::vector<Passage>& passages);
  /// Gives up one section (the robot left it for good) or all (job done, robot offline).
  void Release(const std::string& robot, const std::string& section);
  void ReleaseAll(const std::string& robot);
  /// The sections the robot (width m) has its footprint in now, whether it holds them or
  /// not. A section that a robot stands in without holding it (it waits there, or was sent back
  /// from inside it) is granted to nobody else whom it could not pass: the grant would send them
  /// into it. A robot out of the fleet's hands (`obstacle`: offline, or in error) is a standing
  /// obstacle like a trolley left there: passed wherever the widths let, in a junction or a
  /// one-lane corridor too (it neither turns nor meets anyone head-on); else a bed that went
  /// offline in a junction kept every route through it waiting for as long as it stood there.
  void SetOccupied(const std::string& robot, double width, std::vector<std::string> sections,
                   bool obstacle = false);
  /// Grants the robot's waiting request when no holder conflicts with it, whoever stands in its
  /// way or waits ahead of it (a cycle of waits broken by the caller); returns whether it holds it.
  bool GrantFirst(const std::string& robot);
  /// The sections SetOccupied last gave for the robot.
  std::vector<std::string> Occupied(const std::string& robot) const;
  /// Grants waiting requests that can go now, best rank first; returns the robots granted.
  std::vector<std::string> GrantWaiting();
  /// The robots holding a section, and the robot a waiting robot waits for (empty when none).
  std::vector<std::string> Holders(const std::string& section) const;
  std::string BlockedBy(const std::string& robot) const;
  /// The section of its waiting request where BlockedBy's robot keeps it out (empty when none).
  std::string BlockedAt(const std::string& robot) const;
  /// Both at once: BlockedBy's robot and BlockedAt's section.
  std::pair<std::string, std::string> Blocking(const std::string& robot) const;
  const std::vector<NarrowSection>& sections() const { return sections_; }
  const NarrowSection* Find(const std::string& name) const;

 private:
  struct Claim {
    double width = 0.0;
    double rank = 0.0;
    std::vector<Passage> passages;
    bool granted = false;
  };
  bool Conflict(const Claim& a, const Claim& b) const { return ConflictAt(a, b) != nullptr; }
  /// The first passage of `a` where it conflicts with `b`; nullptr when none.
  const Passage* ConflictAt(const Claim& a, const Claim& b) const;
  /// The first other robot standing in a section of `claim` without holding it, whom the claimant
  /// could not pass there (and that section, when `at`); empty when none.
  std::string Occupant(const std::string& robot, const Claim& claim,
                       std::string* at = nullptr) const;

  std::vector<NarrowSection> sections_;
  SectionSettings s_;
  std::map<std::string, Claim> claims_;
  /// Whether robots a and b m wide pass each other in `section` (nullptr: never); `standing`: b
  /// stands there as an obstacle (SetOccupied).
  bool CanPass(const NarrowSection* section, double a, double b, bool standing) const;
  struct Occupancy {
    double width = 0.0;
    std::vector<std::string> sections;
    bool obstacle = false;
  };
  std::map<std::string, Occupancy> occupied_;  ///< robot -> the sections it stands in
};

}  // namespace wardfleet::fleet
