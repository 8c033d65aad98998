#pragma once
// The traffic rules the lifecycle drives robots by (issue 16: one interface, so that the
// floor-plan issue can replace what is behind it): which parts of the floor a robot must be
// granted before it drives into them, who holds and who waits, where a refused robot waits, and
// the few moves that break a wait (go first, give up, let another go first).
//
// Today's rules are SectionTraffic: the narrow sections' reservations (sections.hpp) with the
// robot as their client, asking for the chain of sections ahead along its route
// (docs/lifecycle.md, "Narrow sections").
//
// The fleet step calls it in this order each cycle (JobManager::Update; docs/fleet-core.md has
// the diagram): Observe; then, per robot in id order, the lifecycle's own route bookkeeping and
// Advance; Grant; the deadlock resolution's ResolveWaits; SendGranted; the deadlock resolution's
// WatchProgress.
//
// Core module: deterministic, no clock (times are arguments).
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "wardfleet/controller/geometry.hpp"
#include "wardfleet/fleet/fleet_ops.hpp"
#include "wardfleet/fleet/managed_robot.hpp"
#include "wardfleet/fleet/sections.hpp"
#include "wardfleet/fleet/time.hpp"

namespace wardfleet::fleet {

class Traffic {
 public:
  virtual ~Traffic() = default;

  /// The areas it reserves and who holds, waits for and stands in each (what views, the
  /// standstill watch, straight moves and tests read).
  virtual const SectionReservations& reservations() const = 0;

  // The lifecycle's calls.
  /// A robot joins the fleet.
  virtual void Add(const ManagedRobot& r) = 0;
  /// r has a new route for its leg (r.route, not empty; its progress from the start).
  virtual void Follow(const ManagedRobot& r, Time now) = 0;
  /// r has no route any more; `keep_inside`: it holds still, and keeps a granted area it stands
  /// in.
  virtual void Drop(const ManagedRobot& r, bool keep_inside) = 0;
  /// r is sent on a new leg (not a back-off) or to a new place: what it handed over is forgotten.
  virtual void NewLeg(const std::string& id) = 0;
  /// Once per cycle, first: where every robot stands.
  virtual void Observe(Time now) = 0;
  /// Once per cycle and robot in service, after its progress along its route: gives up what it
  /// has left, and (`on_leg`: it drives a leg) asks for what is due.
  virtual void Advance(const ManagedRobot& r, bool on_leg, Time now) = 0;
  /// Once per cycle, after every Advance: grants the waiting requests that can go now.
  virtual void Grant(Time now) = 0;
  /// Once per cycle, after the deadlock resolution's ResolveWaits: sends on every waiting robot
  /// granted since it asked.
  virtual void SendGranted(Time now) = 0;

  // What the lifecycle and the deadlock resolution ask.
  /// It waits for an area it asked for (it stands before it, or on its way to its wait pose).
  virtual bool Waiting(const std::string& id) const = 0;
  /// The robot that keeps a waiting robot out (empty when none).
  virtual std::string KeptOutBy(const std::string& id) const = 0;
  /// The area where KeptOutBy's robot keeps it out (empty when none): what it queues at.
  virtual std::string KeptOutAt(const std::string& id) const = 0;
  /// Whether `waiter` waits for an area that `holder` holds or is in the way of.
  virtual bool WaitsFor(const std::string& waiter, const std::string& holder) const = 0;
  /// The rank it asked with (lower goes first).
  virtual double WaitRank(const std::string& id) const = 0;
  /// The first area of what it asks for next (for events); empty when none.
  virtual std::string NextArea(const std::string& id) const = 0;
  /// It may leave its route by a straight move: it is inside no area it holds, and holds nothing
  /// granted while it waited that it has not been sent on to.
  virtual bool MayLeaveRoute(const std::string& id) const = 0;
  /// It may be sent a new way from where it stands: it is inside no area it holds that another
  /// robot holds too (one following it, or passing it). Sent back from there, it turns against
  /// that robot.
  virtual bool MayTurnBack(const std::string& id) const = 0;
  /// A wait pose for what it waits for that keeps clearly farther from the others' way than where
  /// it stands and is worth the move (farther than `min_move` m); std::nullopt: it waits where it
  /// is.
  virtual std::optional<controller::Pose2> BetterWaitPose(const ManagedRobot& r,
                                                          double min_move) const = 0;

  // The deadlock resolution's calls.
  /// Grants a waiting robot's request whoever stands in its way or waits ahead of it, when no
  /// holder conflicts with it (a cycle of waits broken); returns whether it holds it now.
  virtual bool GoFirst(const std::string& id) = 0;
  /// Gives up everything it holds or asked for (a robot waiting for a place in a cycle).
  virtual void GiveUp(const std::string& id) = 0;
  /// `holder` holds what `waiter` waits for, has not entered it, and `waiter` stands between it
  /// and its entry: the holder gives it up and asks again, and the waiter is granted it. Not back
  /// to a robot that let the holder go first. Returns the areas handed over (std::nullopt: not
  /// so, or the waiter could not be granted them).
  virtual std::optional<std::vector<std::string>> LetGoFirst(const ManagedRobot& holder,
                                                             const ManagedRobot& waiter) = 0;
};

/// How a robot uses the narrow sections' reservations (sections.hpp has the reservations
/// themselves; docs/lifecycle.md, "Narrow sections"): when it asks for the next chain and where it
/// waits when it is refused. Lengths in m.
struct SectionUseSettings {
  /// Along its route: a robot asks for the next chain of narrow sections (SectionChain) when it is
  /// this close to the chain's entry (at once when it is inside one of them). It must leave room
  /// to stop at the wait pose, half the robot's length plus 0.6 m before the entry: AddRobot
  /// refuses a robot longer than 2 * (lookahead - 0.6 m - 1 m). > 0.
  double lookahead = 8.0;
  /// A robot waiting for a chain keeps its footprint this far from the chain's sections, and a
  /// corridor section counts mouth_depth longer at each end: a robot leaving it turns there. A cart
  /// waiting at the corner of the cross corridor's mouth (its centre 0.4 m outside) stood in the
  /// way of the cart it waited for, which had to turn out past it (30 jobs, seed 1). > 0 each.
  double wait_clearance = 0.1;
  double mouth_depth = 1.5;
  /// A wait pose keeps wait_sweep_clearance from the swept path of the routes of the robots it
  /// waits for and of those within wait_sweep_range that pass by (of either, the part within that
  /// range) and from the robots standing there, on its route or beside it by one of wait_offsets
  /// (to its left; each in [-10, 10] m, not empty). The two lengths > 0.
  double wait_sweep_clearance = 0.3;
  double wait_sweep_range = 15.0;
  std::vector<double> wait_offsets{0.0, -0.3, 0.3, -0.6, 0.6, -0.9, 0.9, -1.05, 1.05};
  /// A waiting robot in the way picks another wait pose only when it keeps this much farther from
  /// the others' way. > 0.
  double wait_repick_gain = 0.1;
  /// A robot stands in a door (SectionReservations::SetOccupied) when its footprint reaches this
  /// close to the door's wall line within the opening. > 0.
  double opening_depth = 0.3;
  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

/// The narrow sections' reservations with each robot as their client: its route's sections
/// grouped into chains (Chains), asking for the next chain when it comes within
/// SectionUseSettings::lookahead of it, waiting at a wait pose outside every section when refused,
/// and giving up each section once it has left it for good.
class SectionTraffic final : public Traffic {
 public:
  /// A robot's use of the sections.
  struct Use {
    /// It asked for the next chain of narrow sections on its route and has not been granted it:
    /// it waits before the chain's entry (or where it stands), holding no section.
    bool waiting = false;
    /// The narrow sections it holds and has entered (released when it leaves them).
    std::set<std::string> entered;
    /// The narrow sections its route passes, grouped into chains.
    std::vector<SectionChain> chains;
    /// The chain it holds or waits for when asked, else the next one it will ask for;
    /// chains.size() when none is left.
    std::size_t chain = 0;
    bool asked = false;
    double rank = 0.0;  ///< the rank chain `chain` was asked with
    /// The robot it last let go first through a chain it held (stuck behind that robot, which
    /// waited for the chain); cleared with a new leg. That robot does not hand the chain back.
    std::string let_first;
  };

  /// `ops` is referenced and must outlive this. `sections` empty: nothing is reserved.
  SectionTraffic(FleetOps& ops, std::vector<NarrowSection> sections,
                 const SectionSettings& section_settings, const SectionUseSettings& settings);

  const SectionReservations& reservations() const override { return reservations_; }
  /// A robot's use (a default one for a robot not added).
  const Use& use(const std::string& id) const;

  void Add(const ManagedRobot& r) override;
  void Follow(const ManagedRobot& r, Time now) override;
  void Drop(const ManagedRobot& r, bool keep_inside) override;
  void NewLeg(const std::string& id) override;
  void Observe(Time now) override;
  void Advance(const ManagedRobot& r, bool on_leg, Time now) override;
  void Grant(Time now) override;
  void SendGranted(Time now) override;
  bool Waiting(const std::string& id) const override;
  std::string KeptOutBy(const std::string& id) const override;
  std::string KeptOutAt(const std::string& id) const override;
  bool WaitsFor(const std::string& waiter, const std::string& holder) const override;
  double WaitRank(const std::string& id) const override;
  std::string NextArea(const std::string& id) const override;
  bool MayLeaveRoute(const std::string& id) const override;
  bool MayTurnBack(const std::string& id) const override;
  std::optional<controller::Pose2> BetterWaitPose(const ManagedRobot& r,
                                                  double min_move) const override;
  bool GoFirst(const std::string& id) override;
  void GiveUp(const std::string& id) override;
  std::optional<std::vector<std::string>> LetGoFirst(const ManagedRobot& holder,
                                                     const ManagedRobot& waiter) override;

 private:
  Use& UseOf(const std::string& id);
  bool InsideChain(const ManagedRobot& r, std::size_t chain) const;
  bool ChainDue(const ManagedRobot& r, std::size_t chain) const;
  /// Asks for the next chain when the robot is within lookahead of its entry (or inside one of
  /// its sections) and holds nothing; not granted, it is sent to its wait pose.
  void AskForChain(const ManagedRobot& r, Time now, std::optional<double> rank = std::nullopt);
  /// Releases the sections of its chain it has left for good; once all are, the chain is done.
  void ReleaseLeft(const ManagedRobot& r);
  /// WaitPose for the chain the robot asks for next (its keep-out areas and stop point).
  std::optional<controller::Pose2> ChainWaitPose(const ManagedRobot& r,
                                                 double* sweep_clearance = nullptr) const;
  /// What a robot waiting for `chain` keeps off (WaitPose): the others' next metres and the
  /// robots standing near it, as footprints.
  std::vector<controller::ConvexPolygon> WaitSweep(const ManagedRobot& r,
                                                   const SectionChain& chain) const;
  /// Where a robot refused `chain` waits: on or beside its route before stop_s (m along it),
  /// outside every section and `keep_out`, and off the way of the robots it waits for;
  /// std::nullopt when there is no such place ahead of it (it waits where it stands).
  /// `sweep_clearance` (when given) is set to how far the place keeps from the others' way (m, at
  /// most wait_sweep_clearance: clear).
  std::optional<controller::Pose2> WaitPose(const ManagedRobot& r, const SectionChain& chain,
                                            const std::vector<controller::ConvexPolygon>& keep_out,
                                            double stop_s, double* sweep_clearance = nullptr) const;

  FleetOps& ops_;
  SectionReservations reservations_;
  SectionUseSettings s_;
  std::map<std::string, Use> uses_;
  std::vector<controller::ConvexPolygon> shapes_;  ///< reservations_.sections(), as shapes
};

}  // namespace wardfleet::fleet
