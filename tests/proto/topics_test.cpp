// The topics' QoS are what docs/topics.md says, and samples round-trip through Cyclone DDS in this
// process on a domain of the test's own (keys, sequences, transient-local late joiners).

#include "wardfleet/proto/topics.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

namespace wardfleet::proto {
namespace {

constexpr dds_domainid_t kDomain = 87;  // this test's own

// A participant, deleted (with everything under it) at the end of the test.
struct Participant {
  dds_entity_t id = dds_create_participant(kDomain, nullptr, nullptr);
  ~Participant() { dds_delete(id); }
};

dds_entity_t MakeTopic(dds_entity_t participant, Topic topic) {
  const Qos qos = MakeQos(topic);
  return dds_create_topic(participant, Spec(topic).descriptor, Spec(topic).name, qos.get(),
                          nullptr);
}

// Takes whatever `reader` has, waiting up to 2 s for at least `count` samples.
template <typename T>
std::vector<T> TakeAtLeast(dds_entity_t participant, dds_entity_t reader, std::size_t count) {
  const dds_entity_t waitset = dds_create_waitset(participant);
  const dds_entity_t condition = dds_create_readcondition(reader, DDS_ANY_STATE);
  dds_waitset_attach(waitset, condition, 0);
  std::vector<T> out;
  const dds_time_t until = dds_time() + DDS_SECS(2);
  while (out.size() < count && dds_time() < until) {
    dds_waitset_wait_until(waitset, nullptr, 0, until);
    void* samples[16] = {};
    dds_sample_info_t infos[16];
    const int n = dds_take(reader, samples, infos, 16, 16);
    for (int i = 0; i < n; ++i) {
      if (infos[i].valid_data) out.push_back(*static_cast<const T*>(samples[i]));
    }
    // Bounded strings are arrays inside the sample, so the copies above are whole (sequences
    // would still point into the loan; this helper is for sequence-free types).
    if (n > 0) dds_return_loan(reader, samples, n);
  }
  dds_delete(waitset);
  return out;
}

TEST(Topics, QosIsWhatTheTableSays) {
  for (Topic topic : kAllTopics) {
    const TopicSpec& spec = Spec(topic);
    const Qos qos = MakeQos(topic);
    dds_reliability_kind_t reliability;
    dds_duration_t blocking;
    ASSERT_TRUE(dds_qget_reliability(qos.get(), &reliability, &blocking)) << spec.name;
    EXPECT_EQ(reliability == DDS_RELIABILITY_RELIABLE, spec.reliable) << spec.name;
    dds_history_kind_t history;
    int32_t depth = 0;
    ASSERT_TRUE(dds_qget_history(qos.get(), &history, &depth)) << spec.name;
    EXPECT_EQ(history, DDS_HISTORY_KEEP_LAST) << spec.name;
    EXPECT_EQ(depth, spec.history_depth) << spec.name;
    dds_durability_kind_t durability;
    ASSERT_TRUE(dds_qget_durability(qos.get(), &durability)) << spec.name;
    EXPECT_EQ(durability == DDS_DURABILITY_TRANSIENT_LOCAL, spec.transient_local) << spec.name;
    dds_duration_t deadline = 0;
    if (spec.deadline_s > 0.0) {
      ASSERT_TRUE(dds_qget_deadline(qos.get(), &deadline)) << spec.name;
      EXPECT_EQ(deadline, static_cast<dds_duration_t>(spec.deadline_s * 1e9)) << spec.name;
    }
    EXPECT_EQ(std::string(spec.name).rfind("wardfleet/", 0), 0u) << spec.name;
  }
}

TEST(Topics, OdometryIsKeyedByRobot) {
  Participant p;
  ASSERT_GT(p.id, 0) << dds_strretcode(p.id);
  const dds_entity_t topic = MakeTopic(p.id, Topic::kRobotOdometry);
  ASSERT_GT(topic, 0) << dds_strretcode(topic);
  const Qos qos = MakeQos(Topic::kRobotOdometry);
  const dds_entity_t reader = dds_create_reader(p.id, topic, qos.get(), nullptr);
  const dds_entity_t writer = dds_create_writer(p.id, topic, qos.get(), nullptr);
  ASSERT_GT(reader, 0);
  ASSERT_GT(writer, 0);
  // Wait for the writer to see the reader.
  dds_set_status_mask(writer, DDS_PUBLICATION_MATCHED_STATUS);
  for (int i = 0; i < 200; ++i) {
    dds_publication_matched_status_t matched;
    dds_get_publication_matched_status(writer, &matched);
    if (matched.current_count > 0) break;
    dds_sleepfor(DDS_MSECS(10));
  }
  wardfleet_msg_RobotOdometry sample{};
  std::strcpy(sample.robot_id, "bed_1");
  sample.v_f = 0.5;
  sample.last_command_seq = 7;
  ASSERT_EQ(dds_write(writer, &sample), DDS_RETCODE_OK);
  sample.v_f = 0.6;  // the same robot again: KEEP_LAST 1 keeps only this one
  sample.last_command_seq = 8;
  ASSERT_EQ(dds_write(writer, &sample), DDS_RETCODE_OK);
  std::strcpy(sample.robot_id, "cart_1");
  sample.v_f = 0.2;
  ASSERT_EQ(dds_write(writer, &sample), DDS_RETCODE_OK);
  dds_sleepfor(DDS_MSECS(100));
  const auto got = TakeAtLeast<wardfleet_msg_RobotOdometry>(p.id, reader, 2);
  ASSERT_EQ(got.size(), 2u);
  int seen = 0;
  for (const auto& s : got) {
    if (std::string(s.robot_id) == "bed_1") {
      EXPECT_EQ(s.last_command_seq, 8u);
      EXPECT_DOUBLE_EQ(s.v_f, 0.6);
      ++seen;
    } else {
      EXPECT_EQ(std::string(s.robot_id), "cart_1");
      EXPECT_DOUBLE_EQ(s.v_f, 0.2);
      ++seen;
    }
  }
  EXPECT_EQ(seen, 2);
}

TEST(Topics, ALateJoinerGetsTheFleetState) {
  Participant p;
  ASSERT_GT(p.id, 0) << dds_strretcode(p.id);
  const dds_entity_t topic = MakeTopic(p.id, Topic::kFleetState);
  ASSERT_GT(topic, 0) << dds_strretcode(topic);
  const Qos qos = MakeQos(Topic::kFleetState);
  const dds_entity_t writer = dds_create_writer(p.id, topic, qos.get(), nullptr);
  ASSERT_GT(writer, 0);
  wardfleet_msg_RobotState robots[2]{};
  std::strcpy(robots[0].robot_id, "bed_1");
  robots[0].x = 12.5;
  std::strcpy(robots[1].robot_id, "cart_1");
  robots[1].x = 40.0;
  wardfleet_msg_FleetState state{};
  std::strcpy(state.server_id, "server");
  state.cycle = 42;
  state.robots._buffer = robots;
  state.robots._length = 2;
  state.robots._maximum = 2;
  state.robots._release = false;
  ASSERT_EQ(dds_write(writer, &state), DDS_RETCODE_OK);
  // The reader comes after the sample was written.
  const dds_entity_t reader = dds_create_reader(p.id, topic, qos.get(), nullptr);
  ASSERT_GT(reader, 0);
  const dds_entity_t waitset = dds_create_waitset(p.id);
  dds_waitset_attach(waitset, dds_create_readcondition(reader, DDS_ANY_STATE), 0);
  dds_waitset_wait(waitset, nullptr, 0, DDS_SECS(2));
  void* samples[1] = {};
  dds_sample_info_t info;
  ASSERT_EQ(dds_take(reader, samples, &info, 1, 1), 1);
  ASSERT_TRUE(info.valid_data);
  const auto* got = static_cast<const wardfleet_msg_FleetState*>(samples[0]);
  EXPECT_EQ(got->cycle, 42u);
  ASSERT_EQ(got->robots._length, 2u);
  EXPECT_STREQ(got->robots._buffer[1].robot_id, "cart_1");
  EXPECT_DOUBLE_EQ(got->robots._buffer[1].x, 40.0);
  dds_return_loan(reader, samples, 1);
}

}  // namespace
}  // namespace wardfleet::proto
