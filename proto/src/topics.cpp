#include "wardfleet/proto/topics.hpp"

#include <stdexcept>
#include <string>

namespace wardfleet::proto {

namespace {

// docs/topics.md, row by row.
const TopicSpec kSpecs[] = {
    // name, descriptor, reliable, depth, transient_local, deadline, liveliness, rate
    {"wardfleet/isn/cloud", &wardfleet_msg_IsnCloud_desc, false, 1, false, 1.5, 3.0, 2.0},
    {"wardfleet/isn/detections", &wardfleet_msg_IsnDetections_desc, false, 2, false, 0.3, 1.0,
     10.0},
    {"wardfleet/robot/info", &wardfleet_msg_RobotInfo_desc, true, 1, true, 0.0, 1.0, 0.0},
    {"wardfleet/robot/odometry", &wardfleet_msg_RobotOdometry_desc, false, 1, false, 0.1, 1.0,
     50.0},
    {"wardfleet/robot/command", &wardfleet_msg_ControlCommand_desc, true, 1, false, 0.2, 1.0, 10.0},
    {"wardfleet/robot/plan", &wardfleet_msg_RobotPlan_desc, false, 1, false, 0.3, 1.0, 10.0},
    {"wardfleet/fleet/state", &wardfleet_msg_FleetState_desc, true, 1, true, 2.0, 3.0, 1.0},
    // Jobs: requests, commands and replies keyed per request (depth 1 each), volatile: a request
    // is for the server running now. Status keyed per job, transient local: late joiners see
    // every job.
    {"wardfleet/job/request", &wardfleet_msg_JobRequest_desc, true, 1, false, 0.0, 0.0, 0.0},
    {"wardfleet/job/command", &wardfleet_msg_JobCommand_desc, true, 1, false, 0.0, 0.0, 0.0},
    {"wardfleet/job/reply", &wardfleet_msg_JobReply_desc, true, 1, false, 0.0, 0.0, 0.0},
    {"wardfleet/job/status", &wardfleet_msg_JobStatus_desc, true, 1, true, 0.0, 0.0, 0.0},
    // Alarms keyed per alarm, transient local: a nurse station that joins late sees them all.
    {"wardfleet/fleet/alarm", &wardfleet_msg_FleetAlarm_desc, true, 1, true, 0.0, 0.0, 0.0},
};

dds_duration_t Seconds(double s) { return static_cast<dds_duration_t>(s * 1e9); }

}  // namespace

const TopicSpec& Spec(Topic topic) {
  const auto i = static_cast<std::size_t>(topic);
  if (i >= std::size(kSpecs)) {
    throw std::invalid_argument("proto::Spec: no topic " + std::to_string(i));
  }
  return kSpecs[i];
}

Qos MakeQos(Topic topic) {
  const TopicSpec& spec = Spec(topic);
  Qos qos(dds_create_qos());
  dds_qset_reliability(qos.get(),
                       spec.reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                       Seconds(0.1));
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, spec.history_depth);
  dds_qset_durability(
      qos.get(), spec.transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  if (spec.deadline_s > 0.0) dds_qset_deadline(qos.get(), Seconds(spec.deadline_s));
  if (spec.liveliness_s > 0.0) {
    dds_qset_liveliness(qos.get(), DDS_LIVELINESS_AUTOMATIC, Seconds(spec.liveliness_s));
  }
  return qos;
}

}  // namespace wardfleet::proto
