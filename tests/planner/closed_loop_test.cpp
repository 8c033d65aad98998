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

Drive DriveRoute(const map::WorldMap& world, const Route& route) {
  const controller::VehicleGeometry bed;  // the paper's bed
  const controller::MpcSettings settings;
  controller::MpcController mpc(bed, settings);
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
      obstacles.push_back({static_cast<int>(obstacles.size()), poly, Pose2{}, Vec2::Zero(), 0.0});
    }
    const controller::MpcResult& r = mpc.Step({x, u, window, obstacles, near.walls});
    u = r.command;
    x = controller::IntegrateRk4(bed, x, u, ts, 100);
    drive.least_clearance =
        std::min(drive.least_clearance, exact.At({x[0], x[1], x[2]}, bed.length, bed.width));
    drive.time = (k + 1) * ts;
    if (std::getenv("TRACE") && k % 20 == 0)
      std::printf(
          "t %.1f x %.2f %.2f %.0f v %.2f %.2f | ref %.2f %.2f %.0f vr %.2f prog %zu/%zu status "
          "%s\n",
          drive.time, x[0], x[1], x[2] * 57.3, x[3], x[4], here.x, here.y, here.heading * 57.3,
          here.v_f, follower.progress(), follower.trajectory().points.size(),
          controller::ToString(r.status));
    if (follower.Finished({x[0], x[1], x[2]}, 0.3, 0.2) && std::abs(x[3]) < 0.05) {
      drive.arrived = true;
      break;
    }
  }
  return drive;
}

// DISABLED, and kept as the reproduction of a finding for the fleet issue (#4): along the main
// corridor the MPC tracks the planned reference to within 0.5 m, but at the door of room_05 it
// stops, 0.3 m ahead of the reference and 5 degrees behind its heading, and never starts again
// (run with TRACE=1 to see the steps). Without the controller's wall constraints it gets further
// and then touches the door jamb on the way out. The controller was tuned on the paper's corridors,
// which have no doors; turning a 2.6 m bed through a 1.6 m door by APF and linearised separating
// lines is the next thing to make work, not something the route can fix.
TEST(ClosedLoop, DISABLED_TheMpcDrivesTheBedIntoARoomAndOutAlongPlannedRoutes) {
  const map::Facility& f = map::DefaultFacility();
  const map::WorldMap world(f);
  RoutePlanner planner(world.grid(), Footprint::Bed(), PlannerSettings{},
                       KeyPoses(f, Footprint::Bed()));
  const Pose2 corridor{20.0, 17.45, 0.0};  // the main corridor, heading east
  for (const auto& [from, to] :
       {std::pair{corridor, f.FindPlace("bay_05")->pose},
        std::pair{f.FindPlace("bay_05")->pose, f.FindPlace("parking_03")->pose}}) {
    const Route route = planner.Plan(from, to);
    ASSERT_TRUE(route.ok()) << route.reason;
    const Drive drive = DriveRoute(world, route);
    std::printf("route %.1f m: arrived %d in %.1f s, least clearance %.3f m, worst offset %.2f m\n",
                route.length, drive.arrived, drive.time, drive.least_clearance, drive.worst_offset);
    EXPECT_TRUE(drive.arrived);
    EXPECT_GT(drive.least_clearance, 0.0);  // never touches a wall
    EXPECT_LT(drive.worst_offset, 1.0);
  }
}

}  // namespace
}  // namespace wardfleet::planner
