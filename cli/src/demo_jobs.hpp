#pragma once
// `wardfleet demo --jobs M` (docs/server.md, "Demo"): the hospital system's side of the demo. It
// sends a seeded stream of job requests (runs::JobStream) to the server over DDS as they fall due,
// follows the jobs' status, and at the end summarises them from the server's job store. Internal
// to cli/.

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "wardfleet/proto/dds.hpp"
#include "wardfleet/runs/ward_sim.hpp"

namespace wardfleet::cli {

class DemoJobs {
 public:
  DemoJobs(proto::Participant& participant, std::vector<runs::TimedRequest> stream);

  /// One step at `elapsed` s since the stream began: sends the requests that are due (and again,
  /// every second, those a server has not answered), and reads the replies and the job status.
  void Step(double elapsed);
  /// Every request is answered, and every accepted job is completed, failed or cancelled.
  bool Done() const;

  const std::set<std::string>& accepted() const { return accepted_; }
  /// Request id -> the server's reason.
  const std::map<std::string, std::string>& rejected() const { return rejected_; }
  int finished() const;
  std::size_t requested() const { return stream_.size(); }

 private:
  std::vector<runs::TimedRequest> stream_;
  std::size_t next_ = 0;
  std::map<std::string, double> unanswered_;  // request id -> when last sent (elapsed s)
  std::map<std::string, std::size_t> index_;  // request id -> its index in stream_
  std::set<std::string> accepted_;            // job ids
  std::map<std::string, std::string> rejected_;
  std::map<std::string, bool> final_;  // job id -> final, from JobStatus
  proto::Writer<wardfleet_msg_JobRequest> requests_;
  proto::Reader<wardfleet_msg_JobReply> replies_;
  proto::Reader<wardfleet_msg_JobStatus> status_;
};

/// The jobs' figures from the store at `store_path` after the run: states, completion, waiting
/// (submitted to on the way to the pickup) and travel (on the way to the pickup and to the
/// drop-off) times as {mean, p95}, jobs lost (accepted but not in the store), jobs per hour over
/// `run_s`, and the server's job figures (`server_jobs`: its stats file's "jobs": deadlocks,
/// long waits, utilisation). Throws what JobStore throws when the store cannot be read.
nlohmann::json SummariseJobs(const std::string& store_path, const DemoJobs& jobs, double run_s,
                             const nlohmann::json& server_jobs);

}  // namespace wardfleet::cli
