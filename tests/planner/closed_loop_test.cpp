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
  double worst_offset = 0.0;  // m, from the progress point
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
  ActiveRowPrinter printer;
  if (const char* from = std::getenv("QPDUMP")) {
    printer.from = std::atof(from);
    mpc.set_qp_observer(&printer);
  }
  RouteFollower follower(TimeParameterise(route.poses, bed, SpeedSettings{},
                                          FacilitySpeedLimit(world.facility(), SpeedSettings{})),
                         0.5 * std::hypot(bed.length, bed.width));
  const testing::ExactClearance exact(world.facility());
  controller::State x = controller::State::Zero();
  x << route.poses.front().x, route.poses.front().y, route.poses.front().heading, 0.0, 0.0;
  controller::Input u = controller::Input::Zero();
  Drive drive;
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
    const controller::MpcResult& r = mpc.Step({x, u, window, obstacles, near.walls});
    u = r.command;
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
          controller::ToString(r.status));
    if (follower.Finished({x[0], x[1], x[2]}, 0.3, 0.2) && std::abs(x[3]) < 0.05) {
      drive.arrived = true;
      break;
    }
  }
  return drive;
}

struct Leg {
  Pose2 from, to;
};

// Plans each leg for `footprint` and drives it with the MPC for `geometry`; prints the figures.
void DriveLegs(const map::WorldMap& world, const Footprint& footprint,
               const controller::VehicleGeometry& geometry, const std::vector<Leg>& legs) {
  RoutePlanner planner(world.grid(), footprint, PlannerSettings{},
                       KeyPoses(world.facility(), footprint));
  for (const Leg& leg : legs) {
    const Route route = planner.Plan(leg.from, leg.to);
    ASSERT_TRUE(route.ok()) << route.reason;
    const Drive drive = DriveRoute(world, route, geometry);
    std::printf("route %.1f m: arrived %d in %.1f s, least clearance %.3f m, worst offset %.2f m\n",
                route.length, drive.arrived, drive.time, drive.least_clearance, drive.worst_offset);
    EXPECT_TRUE(drive.arrived);
    EXPECT_GT(drive.least_clearance, 0.0);  // never touches a wall
    EXPECT_LT(drive.worst_offset, 1.0);
  }
}

const Pose2 kMainCorridor{20.0, 17.45, 0.0};  // the main corridor, heading east

// DISABLED, and kept as the reproduction of a finding for the fleet issue (#4); run with TRACE=N
// to print every N-th step and QPDUMP=T to print the active rows of the QPs from T s on for 1 s.
// Along the main corridor the MPC tracks the planned reference to within 0.5 m. At room_05's door
// the walls' APF used to stop it: both jambs lie ahead of the bed's nose, and their push back
// along the reference outweighed the tracking pull (no constraint active at the stall, only the
// cost); wall_apf_along_path (docs/controller.md) removes that push, and the cart now enters.
// The bed still does not: the route turns it from 45 to 67.5 degrees within 0.4 m of travel just
// before the door, the bed lags 15 degrees behind the reference heading, arrives at the door
// skewed (29 degrees) with its nose in the opening and its front corner under the wall face, and
// the separation rows and the heading bound then hold it there. Out of the room, the route starts
// with a turn in place of 157 degrees, which the bilinear model linearised at standstill does not
// see how to make (it crabs or waits). Both are what is left.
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

}  // namespace
}  // namespace wardfleet::planner
