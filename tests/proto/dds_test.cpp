// The RAII layer over Cyclone DDS (proto/dds.hpp): round trips through Writer, Reader and WaitSet,
// Wake, the id and sequence helpers, and LoopbackConfig checked against Cyclone on this machine
// (two domain instances of this process that talk over lo as two processes would, and a lossy
// one). Domains 88 to 92 are this test's own (topics_test uses 87).

#include "wardfleet/proto/dds.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

namespace wardfleet::proto {
namespace {

using namespace std::chrono_literals;

constexpr uint32_t kInProcessDomain = 88;
constexpr uint32_t kLoopbackDomainA = 89;  // the external id of both loopback instances
constexpr uint32_t kLoopbackDomainB = 90;
constexpr uint32_t kLossyDomainA = 91;  // the external id of both lossy instances
constexpr uint32_t kLossyDomainB = 92;

// Waits up to `timeout` for the writer to match a reader.
template <class Msg>
bool WaitForMatch(const Writer<Msg>& writer, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (writer.MatchedReaders() == 0) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

// The reader's side of the match: it has seen the writer (over a lossy link this can come well
// after the writer has seen the reader).
template <class Msg>
bool WaitForReaderMatch(const Reader<Msg>& reader, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (reader.MatchedWriters() == 0) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

// Takes from `reader` through a WaitSet until `count` samples came or `timeout` passed.
template <class Msg, class F>
int TakeUntil(Participant& participant, Reader<Msg>& reader, int count,
              std::chrono::milliseconds timeout, F&& f) {
  WaitSet waitset(participant);
  waitset.Attach(reader.ReadCondition(), 7);
  const auto until = std::chrono::steady_clock::now() + timeout;
  int got = 0;
  while (got < count && std::chrono::steady_clock::now() < until) {
    const std::vector<intptr_t> tokens = waitset.Wait(100ms);
    for (intptr_t token : tokens) EXPECT_EQ(token, 7);
    got += reader.Take(f);
  }
  return got;
}

// The shipped loopback configuration (docs/sim.md: CYCLONEDDS_URI=file://.../cyclonedds-loopback.xml)
// is LoopbackConfig(10): the same file the tests use, written down for people.
TEST(Dds, TheShippedLoopbackXmlIsLoopbackConfigTen) {
  std::ifstream in(std::string(WARDFLEET_SOURCE_DIR) + "/packaging/cyclonedds-loopback.xml");
  ASSERT_TRUE(in) << "packaging/cyclonedds-loopback.xml is missing";
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  EXPECT_EQ(text, LoopbackConfig(10));
}

TEST(Dds, DetectionsRoundTripWithTheirSequence) {
  Participant participant(kInProcessDomain);
  Reader<wardfleet_msg_IsnDetections> reader(participant, Topic::kIsnDetections);
  Writer<wardfleet_msg_IsnDetections> writer(participant, Topic::kIsnDetections);
  ASSERT_TRUE(WaitForMatch(writer, 2000ms));

  Sample<wardfleet_msg_IsnDetections> sample(Topic::kIsnDetections);
  SetId(sample->isn_id, "isn_corridor_03");
  sample->stamp_ns = 123456789;
  wardfleet_msg_Detection detections[3]{};
  for (int i = 0; i < 3; ++i) {
    detections[i].object_class = wardfleet_msg_OBJECT_PERSON;
    detections[i].x = 1.0 + i;
    detections[i].y = -2.0 * i;
  }
  SetId(detections[1].robot_id, "robot_2");
  detections[1].object_class = wardfleet_msg_OBJECT_BED;
  AssignSequence(sample->detections, std::span<const wardfleet_msg_Detection>(detections));
  // Assigning again frees the first buffer (ASan would see a leak otherwise) and keeps the copy.
  AssignSequence(sample->detections, std::span<const wardfleet_msg_Detection>(detections));
  ASSERT_EQ(sample->detections._length, 3u);
  ASSERT_TRUE(writer.Write(*sample));

  std::vector<std::string> robot_ids;
  std::vector<double> xs;
  const int got = TakeUntil(participant, reader, 1, 2000ms,
                            [&](const wardfleet_msg_IsnDetections& m, const dds_sample_info_t&) {
                              EXPECT_EQ(IdView(m.isn_id), "isn_corridor_03");
                              EXPECT_EQ(m.stamp_ns, 123456789);
                              for (uint32_t i = 0; i < m.detections._length; ++i) {
                                robot_ids.emplace_back(IdView(m.detections._buffer[i].robot_id));
                                xs.push_back(m.detections._buffer[i].x);
                              }
                            });
  EXPECT_EQ(got, 1);
  EXPECT_EQ(robot_ids, (std::vector<std::string>{"", "robot_2", ""}));
  EXPECT_EQ(xs, (std::vector<double>{1.0, 2.0, 3.0}));
  EXPECT_EQ(reader.Take([](const auto&, const auto&) {}), 0);  // it took everything
}

TEST(Dds, TakeSkipsKeyOnlySamplesAndTakesMoreThanOneBatch) {
  Participant participant(kInProcessDomain);
  Reader<wardfleet_msg_RobotInfo> reader(participant, Topic::kRobotInfo);
  Writer<wardfleet_msg_RobotInfo> writer(participant, Topic::kRobotInfo);
  ASSERT_TRUE(WaitForMatch(writer, 2000ms));
  // 40 instances (more than two batches of 16), then one disposed: a key-only sample.
  const int kRobots = 40;
  for (int i = 0; i < kRobots; ++i) {
    wardfleet_msg_RobotInfo info{};
    SetId(info.robot_id, "robot_" + std::to_string(i));
    info.length = 2.6;
    ASSERT_TRUE(writer.Write(info));
  }
  int valid = TakeUntil(participant, reader, kRobots, 2000ms,
                        [](const wardfleet_msg_RobotInfo& m, const dds_sample_info_t& info) {
                          EXPECT_TRUE(info.valid_data);
                          EXPECT_DOUBLE_EQ(m.length, 2.6);
                        });
  EXPECT_EQ(valid, kRobots);
  wardfleet_msg_RobotInfo key{};
  SetId(key.robot_id, "robot_3");
  ASSERT_TRUE(writer.Dispose(key));
  std::this_thread::sleep_for(100ms);
  valid = reader.Take([](const auto&, const auto&) { ADD_FAILURE() << "a key-only sample"; });
  EXPECT_EQ(valid, 0);
}

TEST(Dds, WakeMakesWaitReturnFromAnotherThread) {
  Participant participant(kInProcessDomain);
  WaitSet waitset(participant);
  // Nothing attached triggers: without Wake this would block for the whole 30 s.
  std::thread waker([&waitset] {
    std::this_thread::sleep_for(50ms);
    waitset.Wake();
  });
  const auto start = std::chrono::steady_clock::now();
  const std::vector<intptr_t> tokens = waitset.Wait(30s);
  waker.join();
  EXPECT_EQ(tokens, (std::vector<intptr_t>{WaitSet::kWakeToken}));
  EXPECT_LT(std::chrono::steady_clock::now() - start, 10s);
  // The wake-up was consumed: the next Wait times out with nothing.
  EXPECT_TRUE(waitset.Wait(20ms).empty());
  EXPECT_THROW(waitset.Attach(participant.entity(), WaitSet::kWakeToken), std::invalid_argument);
}

TEST(Dds, SetIdRejectsAnIdLongerThan64AndNamesIt) {
  char id[kMaxIdLength + 1];
  const std::string ok(64, 'a');
  SetId(id, ok);
  EXPECT_EQ(IdView(id), ok);
  const std::string too_long = "robot_" + std::string(59, 'x');  // 65 characters
  ASSERT_EQ(too_long.size(), 65u);
  try {
    SetId(id, too_long);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(too_long), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("65"), std::string::npos) << e.what();
  }
  EXPECT_EQ(IdView(id), ok);  // unchanged by the refused one
  SetId(id, "bed");           // shorter: the rest is zeroed
  EXPECT_EQ(IdView(id), "bed");
}

TEST(Dds, AWriterOfTheWrongTypeIsRefusedWithTheTopicNamed) {
  Participant participant(kInProcessDomain);
  try {
    Writer<wardfleet_msg_RobotInfo> writer(participant, Topic::kRobotOdometry);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("wardfleet/robot/odometry"), std::string::npos)
        << e.what();
  }
}

TEST(Dds, LoopbackConfigRejectsBadArguments) {
  EXPECT_THROW(LoopbackConfig(0), std::invalid_argument);
  EXPECT_THROW(LoopbackConfig(121), std::invalid_argument);
  EXPECT_THROW(LoopbackConfig(4, -1), std::invalid_argument);
  EXPECT_THROW(LoopbackConfig(4, 1001), std::invalid_argument);
  EXPECT_EQ(LoopbackConfig(4).find("XmitLossiness"), std::string::npos);
  EXPECT_NE(LoopbackConfig(4, 10).find("<XmitLossiness>10</XmitLossiness>"), std::string::npos);
}

// Two domain instances with the same external id: their traffic goes over lo through the
// network stack, as between two processes, so this checks that discovery works under the config.
TEST(Dds, LoopbackConfigDiscoversOverLoopbackAndDeliversReliably) {
  Participant a(kLoopbackDomainA, LoopbackConfig(4, 0, kLoopbackDomainA));
  Participant b(kLoopbackDomainB, LoopbackConfig(4, 0, kLoopbackDomainA));
  Writer<wardfleet_msg_ControlCommand> writer(a, Topic::kControlCommand);
  Reader<wardfleet_msg_ControlCommand> reader(b, Topic::kControlCommand);
  ASSERT_TRUE(WaitForMatch(writer, 10000ms)) << "no discovery over lo";
  const int kRobots = 20;
  for (int i = 0; i < kRobots; ++i) {
    wardfleet_msg_ControlCommand command{};
    SetId(command.robot_id, "robot_" + std::to_string(i));
    command.seq = static_cast<uint64_t>(100 + i);
    command.valid_for_ms = 300;
    ASSERT_TRUE(writer.Write(command));
  }
  uint64_t seq_sum = 0;
  const int got = TakeUntil(b, reader, kRobots, 5000ms,
                            [&](const wardfleet_msg_ControlCommand& m, const dds_sample_info_t&) {
                              seq_sum += m.seq;
                              EXPECT_EQ(m.valid_for_ms, 300u);
                            });
  EXPECT_EQ(got, kRobots);
  EXPECT_EQ(seq_sum, 20u * 100u + 190u);  // 100 + 101 + ... + 119
}

// The sender drops 40 % of what it sends: best-effort samples are lost in about that proportion
// (reliable discovery still gets through, by retransmission).
TEST(Dds, LossyLoopbackConfigDropsBestEffortSamples) {
  Participant a(kLossyDomainA, LoopbackConfig(4, 400, kLossyDomainA));
  Participant b(kLossyDomainB, LoopbackConfig(4, 0, kLossyDomainA));
  Writer<wardfleet_msg_RobotOdometry> writer(a, Topic::kRobotOdometry);
  Reader<wardfleet_msg_RobotOdometry> reader(b, Topic::kRobotOdometry);
  ASSERT_TRUE(WaitForMatch(writer, 30000ms)) << "no discovery over lossy lo";
  ASSERT_TRUE(WaitForReaderMatch(reader, 30000ms)) << "the reader never saw the writer";
  std::this_thread::sleep_for(500ms);  // settle: discovery traffic done before the count
  const int kSamples = 300;
  int got = 0;
  for (int i = 0; i < kSamples; ++i) {
    wardfleet_msg_RobotOdometry odometry{};
    SetId(odometry.robot_id, "robot_" + std::to_string(i));  // one instance each: none replaced
    ASSERT_TRUE(writer.Write(odometry));
    std::this_thread::sleep_for(2ms);  // one sample a packet
    got += reader.Take([](const auto&, const auto&) {});
  }
  std::this_thread::sleep_for(200ms);
  got += reader.Take([](const auto&, const auto&) {});
  // Binomial(300, 0.6): mean 180, standard deviation 8.5; the bounds are about 7 sigma out.
  EXPECT_GT(got, 120);
  EXPECT_LT(got, 240);
}

}  // namespace
}  // namespace wardfleet::proto
