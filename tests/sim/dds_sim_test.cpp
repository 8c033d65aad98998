// `wardfleet sim` in this process on a domain of its own (93), seen from another domain instance
// (94, the same external domain) over loopback as the server would see it: RobotInfo, odometry,
// detections and clouds arrive, and a command sent to a robot comes back in its odometry's echo.

#include "wardfleet/sim/dds_sim.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <set>
#include <thread>

#include "wardfleet/proto/dds.hpp"

namespace wardfleet::sim {
namespace {

using namespace std::chrono_literals;

constexpr std::uint32_t kSimDomain = 93;
constexpr std::uint32_t kServerDomain = 94;

TEST(DdsSim, PublishesWhatARealWardWouldAndTakesCommands) {
  WardSimOptions options;
  options.domain = kSimDomain;
  options.dds_config = proto::LoopbackConfig(4, 0, kSimDomain);
  options.facility = map::DefaultFacility();
  options.robots = 2;
  options.people = 3;
  options.duration = 30.0;  // stopped by the flag well before
  std::atomic<bool> stop{false};
  std::thread sim([&] { RunWardSim(options, stop); });

  proto::Participant server(kServerDomain, proto::LoopbackConfig(4, 0, kSimDomain));
  proto::Reader<wardfleet_msg_RobotInfo> info(server, proto::Topic::kRobotInfo);
  proto::Reader<wardfleet_msg_RobotOdometry> odometry(server, proto::Topic::kRobotOdometry);
  proto::Reader<wardfleet_msg_IsnDetections> detections(server, proto::Topic::kIsnDetections);
  proto::Reader<wardfleet_msg_IsnCloud> clouds(server, proto::Topic::kIsnCloud);
  proto::Writer<wardfleet_msg_ControlCommand> commands(server, proto::Topic::kControlCommand);

  std::set<std::string> robots, isns;
  int odometry_count = 0, person_detections = 0, cloud_points = 0;
  std::uint64_t echoed_seq = 0;
  std::uint64_t seq = 0;
  const auto until = std::chrono::steady_clock::now() + 8s;
  while (std::chrono::steady_clock::now() < until &&
         (echoed_seq == 0 || cloud_points == 0 || person_detections == 0 || robots.size() < 2 ||
          odometry_count <= 10 || isns.size() <= 10)) {
    std::this_thread::sleep_for(50ms);
    wardfleet_msg_ControlCommand c{};
    proto::SetId(c.robot_id, "robot_1");
    c.seq = ++seq;
    c.a_f = c.a_r = 0.2;
    c.valid_for_ms = 200;
    commands.Write(c);
    info.Take([&](const wardfleet_msg_RobotInfo& m, const dds_sample_info_t&) {
      robots.emplace(proto::IdView(m.robot_id));
      EXPECT_GT(m.emergency_deceleration, 1.0);
    });
    odometry.Take([&](const wardfleet_msg_RobotOdometry& m, const dds_sample_info_t&) {
      ++odometry_count;
      EXPECT_GE(m.battery, 0.0);
      if (proto::IdView(m.robot_id) == "robot_1" && m.last_command_seq > 0) {
        echoed_seq = m.last_command_seq;
        EXPECT_EQ(m.mode, wardfleet_msg_MODE_DRIVING);
      }
    });
    detections.Take([&](const wardfleet_msg_IsnDetections& m, const dds_sample_info_t&) {
      isns.emplace(proto::IdView(m.isn_id));
      for (std::uint32_t i = 0; i < m.detections._length; ++i) {
        if (m.detections._buffer[i].object_class == wardfleet_msg_OBJECT_PERSON)
          ++person_detections;
      }
    });
    clouds.Take([&](const wardfleet_msg_IsnCloud& m, const dds_sample_info_t&) {
      cloud_points += static_cast<int>(m.points._length);
    });
  }
  stop = true;
  sim.join();
  EXPECT_EQ(robots, (std::set<std::string>{"robot_1", "robot_2"}));
  EXPECT_GT(odometry_count, 10);
  EXPECT_GT(echoed_seq, 0u);
  EXPECT_LE(echoed_seq, seq);
  EXPECT_GT(isns.size(), 10u);
  EXPECT_GT(person_detections, 0);
  EXPECT_GT(cloud_points, 0);
}

}  // namespace
}  // namespace wardfleet::sim
