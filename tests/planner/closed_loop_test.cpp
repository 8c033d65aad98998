// The planned route as the paper's controller's reference, closed loop: the APF-MPC drives the
// bed's model (RK4 plant) along routes of the default ward, with the facility's walls near the
// robot as its boundary APF terms, from a corridor into a patient room and back out.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "route_check.hpp"
#include "wardfleet/controller/model.hpp"
#include "wardfleet/controller/mpc.hpp"
#include "wardfleet/controller/obstacle.hpp"
#include "wardfleet/controller/settings.hpp"
#include "wardfleet/controller/turn_in_place.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/planner/planner.hpp"
#include "wardfleet/planner/trajectory.hpp"

namespace wardfleet::planner {
namespace {

struct Drive {
  bool arrived = false;
  double least_clearance = std::numeric_limits<double>::infinity();
  double time = 0.0;
  double worst_offset = 0.0;      // m, from the progress point
  int turns = 0;                  // turns in place made (controller::TurnInPlace)
  double turn_translation = 0.0;  // m, the most the C.G. moved during one
  Pose2 end;                      // where it stopped
};

// Diagnosis (QPDUMP=t0): prints, for steps at t >= t0, the active rows of the applied QP by kind.
struct ActiveRowPrinter : controller::QpObserver {
  double t = 0.0, from = 1e9;
  int np = 20, nc = 10;
  void OnQp(const controller::QpRecord& r) override {
    if (t < from || t > from + 1.0) return;
    const Eigen::VectorXd ax = (*r.constraint_matrix) * (*r.solution);
    std::printf("  qp %s obj %.3f it %d active %d:", r.label.c_str(), r.info.objective,
                r.info.iterations, r.info.active_constraints);
    for (int i = 0; i < ax.size(); ++i) {
      const bool lo = std::abs(ax[i] - (*r.constraint_lower)[i]) < 1e-7;
      const bool hi = std::isfinite((*r.constraint_upper)[i]) &&
                      std::abs(ax[i] - (*r.constraint_upper)[i]) < 1e-7;
      if (!lo && !hi) continue;
      const int u_rows = 4 * nc, v_rows = 2 * np, h_rows = np, d_rows = np + nc;
      const char* kind = i < u_rows                              ? "u"
                         : i < u_rows + v_rows                   ? "v"
                         : i < u_rows + v_rows + h_rows          ? "head"
                         : i < u_rows + v_rows + h_rows + d_rows ? "dv"
                                                                 : "sep";
      std::printf(" %s%d%s", kind, i, lo ? "-" : "+");
    }
    for (int j = 0; j < r.solution->size(); ++j) {
      if (std::abs((*r.solution)[j] - (*r.variable_lower)[j]) < 1e-9) std::printf(" z%d-", j);
      if (std::abs((*r.solution)[j] - (*r.variable_upper)[j]) < 1e-9) std::printf(" z%d+", j);
    }
    std::printf("\n");
  }
};

Drive DriveRoute(const map::WorldMap& world, const Route& route,
                 const controller::VehicleGeometry& bed) {
  const controller::MpcSettings settings;
  controller::MpcController mpc(bed, settings);
  controller::TurnInPlace turn(bed, settings);
  ActiveRowPrinter printer;
  if (const char* from = std::getenv("QPDUMP")) {
    printer.from = std::atof(from);
    mpc.set_qp_observer(&printer);
  }
  RouteFollower follower(TimeParameterise(route.poses, bed, SpeedSettings{},
                                          FacilitySpeedLimit(world.facility(), SpeedSettings{})),
                         0.5 * std::hypot(bed.length, bed.width));
  const testing::ExactClearance exact(world.facility());
  if (std::getenv("REFDUMP")) {
    const auto& pts = follower.trajectory().points;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const ReferencePoint& p = pts[i];
      std::printf("ref %zu %.3f %.3f %.1f vf %.2f vr %.2f\n", i, p.x, p.y, p.heading * 57.3, p.v_f,
                  p.v_r);
    }
  }
  controller::State x = controller::State::Zero();
  x << route.poses.front().x, route.poses.front().y, route.poses.front().heading, 0.0, 0.0;
  controller::Input u = controller::Input::Zero();
  Drive drive;
  controller::State turn_start = x;
  const double ts = settings.sample_time;
  const int steps = static_cast<int>(follower.trajectory().duration() / ts) + 300;
  for (int k = 0; k < steps; ++k) {
    const Pose2 pose{x[0], x[1], x[2]};
    const std::vector<ReferencePoint> window =
        follower.Window(pose, settings.horizon_steps + settings.lookahead_steps);
    const ReferencePoint& here = follower.trajectory().points[follower.progress()];
    drive.worst_offset = std::max(drive.worst_offset, std::hypot(here.x - x[0], here.y - x[1]));
    const map::WorldMap::Nearby near = world.NearbyGeometry({x[0], x[1]}, 6.0);
    std::vector<controller::Obstacle> obstacles;  // observed regions, still (none in a fresh map)
    for (const controller::ConvexPolygon& poly : near.obstacles) {
      controller::Obstacle o;
      o.id = static_cast<int>(obstacles.size());
      o.shape = poly;
      obstacles.push_back(o);
    }
    printer.t = k * ts;
    // A turn in place at rest is the manoeuvre's (the MPC cannot see how to make it); it reads
    // the whole route ahead, since a window holds only part of the turn.
    const std::span<const ReferencePoint> ahead =
        std::span(follower.trajectory().points).subspan(follower.progress());
    const bool was_turning = turn.active();
    const controller::TurnStep ts_step = turn.Step(x, u, ahead);
    if (ts_step.active && !was_turning) {
      ++drive.turns;
      turn_start = x;
    }
    const char* status = "turning";
    if (ts_step.active) {
      u = ts_step.command;
      drive.turn_translation =
          std::max(drive.turn_translation, std::hypot(x[0] - turn_start[0], x[1] - turn_start[1]));
    } else {
      if (ts_step.ended) mpc.Reset();  // it starts from the input actually given
      const controller::MpcResult& r = mpc.Step({x, u, window, obstacles, near.walls});
      u = r.command;
      status = controller::ToString(r.status);
    }
    x = controller::IntegrateRk4(bed, x, u, ts, 100);
    drive.least_clearance =
        std::min(drive.least_clearance, exact.At({x[0], x[1], x[2]}, bed.length, bed.width));
    drive.time = (k + 1) * ts;
    if (std::getenv("TRACE") && k % std::atoi(std::getenv("TRACE")) == 0)
      std::printf(
          "t %.1f x %.2f %.2f %.0f v %.2f %.2f d %.0f %.0f | ref %.2f %.2f %.0f vr %.2f prog "
          "%zu/%zu status "
          "%s\n",
          drive.time, x[0], x[1], x[2] * 57.3, x[3], x[4], u[2] * 57.3, u[3] * 57.3, here.x, here.y,
          here.heading * 57.3, here.v_f, follower.progress(), follower.trajectory().points.size(),
          status);
    if (follower.Finished({x[0], x[1], x[2]}, 0.3, 0.2) && std::abs(x[3]) < 0.05) {
      drive.arrived = true;
      break;
    }
  }
  drive.end = {x[0], x[1], x[2]};
  return drive;
}

struct Leg {
  Pose2 from, to;
};

// Plans each leg for `footprint` and drives it with the MPC for `geometry`; prints the figures.
std::vector<Drive> DriveLegs(const map::WorldMap& world, const Footprint& footprint,
                             const controller::VehicleGeometry& geometry,
                             const std::vector<Leg>& legs) {
  std::vector<Drive> drives;
  RoutePlanner planner(world.grid(), footprint, PlannerSettings{},
                       KeyPoses(world.facility(), footprint));
  for (const Leg& leg : legs) {
    const Route route = planner.Plan(leg.from, leg.to);
    EXPECT_TRUE(route.ok()) << route.reason;
    if (!route.ok()) return drives;
    const Drive drive = DriveRoute(world, route, geometry);
    std::printf(
        "route %.1f m: arrived %d in %.1f s, least clearance %.3f m, worst offset %.2f m, "
        "%d turns in place (C.G. moved at most %.3f m), end %.2f %.2f %.0f deg\n",
        route.length, drive.arrived, drive.time, drive.least_clearance, drive.worst_offset,
        drive.turns, drive.turn_translation, drive.end.x, drive.end.y, drive.end.heading * 57.3);
    EXPECT_TRUE(drive.arrived);
    EXPECT_GT(drive.least_clearance, 0.0);  // never touches a wall
    EXPECT_LT(drive.worst_offset, 1.0);
    EXPECT_LT(drive.turn_translation, 0.05);  // a turn in place stays in place
    drives.push_back(drive);
  }
  return drives;
}

const Pose2 kMainCorridor{20.0, 17.45, 0.0};  // the main corridor, heading east

// DISABLED, and kept as the reproduction of what is left for the fleet issue (#4); run with
// TRACE=N to print every N-th step, QPDUMP=T to print the active rows of the QPs from T s on for
// 1 s, REFDUMP=1 to print the reference trajectories.
// Leg 1, into room_05, arrives (TheMpcDrivesTheBedIntoARoomAlongAPlannedRoute below). Leg 2 starts
// with a turn in place of 157 degrees, which the bilinear model linearised at standstill does not
// see how to make (it crabbed or waited): controller::TurnInPlace now makes it (the C.G. moves
// 3 mm), and the bed leaves the room and drives the main corridor to parking_03. The route ends
// with a crab of 1.6 m south into the alcove; the reference now rests at the corner
// (SpeedSettings::steering_stop_angle) and the wheels are steered to -80 degrees at rest there
// (TurnInPlace's alignment), but the MPC has brought the bed to rest 0.47 m north of the corner
// and 13 degrees skewed (it tracks the reference's drift to the corridor's south side poorly, the
// walls' fields holding it near the centre line), so the crab does not fit the alcove and the bed
// rotates in front of it (stops at 54.79, 17.00, -21 degrees). Leg 3, out of parking_03 (a crab
// north, after an alignment at rest) through the side corridor's 1.8 m door to bay_15, arrives
// (TheBedCrabsOutOfAParkingAlcoveAndDrivesIntoARoom below, planned on its own).
TEST(ClosedLoop, DISABLED_TheMpcDrivesTheBedIntoARoomAndOutAlongPlannedRoutes) {
  const map::Facility& f = map::DefaultFacility();
  const map::WorldMap world(f);
  DriveLegs(world, Footprint::Bed(), controller::VehicleGeometry{},
            {{kMainCorridor, f.FindPlace("bay_05")->pose},
             {f.FindPlace("bay_05")->pose, f.FindPlace("parking_03")->pose},
             {f.FindPlace("parking_03")->pose, f.FindPlace("bay_15")->pose}});
}

// The bed from the main corridor through room_05's 1.6 m door to bay_05 (16.6 m): before
// wall_apf_reference_clearance the walls' field held its heading 15 degrees behind the route's
// as the route turned it in the 3 m corridor towards the door, and it stuck skewed in the door.
TEST(ClosedLoop, TheMpcDrivesTheBedIntoARoomAlongAPlannedRoute) {
  const map::Facility& f = map::DefaultFacility();
  const map::WorldMap world(f);
  DriveLegs(world, Footprint::Bed(), controller::VehicleGeometry{},
            {{kMainCorridor, f.FindPlace("bay_05")->pose}});
}

// The material cart (1.2 m x 0.7 m, l_f = l_r = 0.45 m) from the main corridor through room_05's
// 1.6 m door to its bay: before wall_apf_along_path it stopped in front of the door's jambs.
TEST(ClosedLoop, TheMpcDrivesTheCartIntoARoomAlongAPlannedRoute) {
  const map::Facility& f = map::DefaultFacility();
  const map::WorldMap world(f);
  const Footprint cart = Footprint::Cart();
  DriveLegs(world, cart, controller::VehicleGeometry{cart.l_f, cart.l_r, cart.length, cart.width},
            {{kMainCorridor, f.FindPlace("bay_05")->pose}});
}

// Out of bay_05 (heading north into room_05) to the main corridor heading east: the route starts
// with a turn in place of about 157 degrees. Before controller::TurnInPlace the MPC, linearised at
// standstill, rolled forward with the wheels straight and then crabbed (the reproduction above).
TEST(ClosedLoop, TheBedTurnsInPlaceInItsBayAndDrivesOutOfTheRoom) {
  const map::Facility& f = map::DefaultFacility();
  const map::WorldMap world(f);
  const std::vector<Drive> drives =
      DriveLegs(world, Footprint::Bed(), controller::VehicleGeometry{},
                {{f.FindPlace("bay_05")->pose, {45.0, 17.45, 0.0}}});
  ASSERT_EQ(drives.size(), 1u);
  EXPECT_GE(drives[0].turns, 1);
}

// The cart (1.2 m x 0.7 m, l_f = l_r = 0.45 m) out of its bay in room_05 the same way.
TEST(ClosedLoop, TheCartTurnsInPlaceInItsBayAndDrivesOutOfTheRoom) {
  const map::Facility& f = map::DefaultFacility();
  const map::WorldMap world(f);
  const Footprint cart = Footprint::Cart();
  const std::vector<Drive> drives = DriveLegs(
      world, cart, controller::VehicleGeometry{cart.l_f, cart.l_r, cart.length, cart.width},
      {{f.FindPlace("bay_05")->pose, {45.0, 17.45, 0.0}}});
  ASSERT_EQ(drives.size(), 1u);
  EXPECT_GE(drives[0].turns, 1);
}

// Out of parking_03 (an alcove on the main corridor's south side, the bed parked along it): the
// route starts with a crab of 1.6 m north. The wheels are steered to it at rest first
// (TurnInPlace's alignment: at rest the linearised MPC sees nothing of what steering does), then
// the MPC crabs out, drives west and into the side corridor, and through room_15's 1.8 m door
// to bay_15.
TEST(ClosedLoop, TheBedCrabsOutOfAParkingAlcoveAndDrivesIntoARoom) {
  const map::Facility& f = map::DefaultFacility();
  const map::WorldMap world(f);
  const std::vector<Drive> drives =
      DriveLegs(world, Footprint::Bed(), controller::VehicleGeometry{},
                {{f.FindPlace("parking_03")->pose, f.FindPlace("bay_15")->pose}});
  ASSERT_EQ(drives.size(), 1u);
  EXPECT_GE(drives[0].turns, 1);
}

}  // namespace
}  // namespace wardfleet::planner
