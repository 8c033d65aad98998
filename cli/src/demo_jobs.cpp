#include "demo_jobs.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "wardfleet/fleet/job_store.hpp"
#include "wardfleet/runs/runner.hpp"
#include "wardfleet/server/job_desk.hpp"
#include "wardfleet/server/validation.hpp"

namespace wardfleet::cli {

using server::Check;
using server::FillRequest;
using server::FromWire;
using server::TextOf;

namespace {

constexpr double kResendAfter = 1.0;  // s

nlohmann::json MeanP95(std::vector<double> v) {
  if (v.empty()) return {{"mean", nullptr}, {"p95", nullptr}};
  std::sort(v.begin(), v.end());
  double sum = 0.0;
  for (double x : v) sum += x;
  auto round1 = [](double x) { return std::round(10.0 * x) / 10.0; };
  return {{"mean", round1(sum / static_cast<double>(v.size()))},
          {"p95", round1(runs::QuantileOfSorted(v, 0.95))}};
}

}  // namespace

DemoJobs::DemoJobs(proto::Participant& participant, std::vector<runs::TimedRequest> stream)
    : stream_(std::move(stream)),
      requests_(participant, proto::Topic::kJobRequest),
      replies_(participant, proto::Topic::kJobReply),
      status_(participant, proto::Topic::kJobStatus) {
  for (std::size_t i = 0; i < stream_.size(); ++i) index_["demo-" + stream_[i].request.id] = i;
}

void DemoJobs::Step(double elapsed) {
  // A request is written only to a server that reads requests and writes replies (a volatile
  // topic: a sample written before the match is lost).
  if (requests_.MatchedReaders() > 0 && replies_.MatchedWriters() > 0) {
    while (next_ < stream_.size() && stream_[next_].t <= elapsed) {
      unanswered_["demo-" + stream_[next_].request.id] = -1e9;
      ++next_;
    }
    for (auto& [request_id, sent] : unanswered_) {
      if (elapsed - sent < kResendAfter) continue;
      wardfleet_msg_JobRequest m{};
      FillRequest(stream_[index_.at(request_id)].request, request_id, m);
      if (requests_.Write(m)) sent = elapsed;
    }
  }
  replies_.Take([&](const wardfleet_msg_JobReply& r, const dds_sample_info_t&) {
    if (Check(r)) return;
    const auto it = unanswered_.find(TextOf(r.request_id));
    if (it == unanswered_.end()) return;  // not ours, or answered already
    if (r.accepted) {
      accepted_.insert(TextOf(r.job_id));
    } else {
      rejected_[it->first] = TextOf(r.reason);
    }
    unanswered_.erase(it);
  });
  status_.Take([&](const wardfleet_msg_JobStatus& s, const dds_sample_info_t&) {
    if (Check(s)) return;
    const fleet::JobState state = FromWire(s.state);
    final_[TextOf(s.job_id)] = fleet::IsFinal(state);
  });
}

int DemoJobs::finished() const {
  int n = 0;
  for (const std::string& id : accepted_) {
    const auto it = final_.find(id);
    n += it != final_.end() && it->second ? 1 : 0;
  }
  return n;
}

bool DemoJobs::Done() const {
  return next_ == stream_.size() && unanswered_.empty() &&
         finished() == static_cast<int>(accepted_.size());
}

nlohmann::json SummariseJobs(const std::string& store_path, const DemoJobs& jobs, double run_s,
                             const nlohmann::json& server_jobs) {
  const fleet::JobStore store(store_path);
  int completed = 0, failed = 0, cancelled = 0, unfinished = 0, lost = 0;
  std::vector<double> completion, waiting, travel;
  for (const std::string& id : jobs.accepted()) {
    const std::optional<fleet::Job> job = store.Find(id);
    if (!job) {
      ++lost;
      continue;
    }
    switch (job->state) {
      case fleet::JobState::kCompleted:
        ++completed;
        break;
      case fleet::JobState::kFailed:
        ++failed;
        break;
      case fleet::JobState::kCancelled:
        ++cancelled;
        break;
      default:
        ++unfinished;
        break;
    }
    const std::vector<fleet::Transition>& h = job->history;
    if (job->state == fleet::JobState::kCompleted) {
      completion.push_back(fleet::Seconds(h.back().t - job->submitted_at));
    }
    double moving = 0.0;
    bool started = false;
    for (std::size_t k = 0; k < h.size(); ++k) {
      const bool driving =
          h[k].to == fleet::JobState::kToPickup || h[k].to == fleet::JobState::kToDropoff;
      if (h[k].to == fleet::JobState::kToPickup && !started) {
        started = true;
        waiting.push_back(fleet::Seconds(h[k].t - job->submitted_at));
      }
      if (driving && k + 1 < h.size()) moving += fleet::Seconds(h[k + 1].t - h[k].t);
    }
    if (job->state == fleet::JobState::kCompleted) travel.push_back(moving);
  }
  nlohmann::json out;
  out["jobs_requested"] = jobs.requested();
  out["jobs_total"] = jobs.accepted().size();
  out["jobs_rejected"] = jobs.rejected().size();
  out["jobs_completed"] = completed;
  out["jobs_failed"] = failed;
  out["jobs_cancelled"] = cancelled;
  out["jobs_unfinished"] = unfinished;
  out["jobs_lost"] = lost;
  out["deadlocks"] = server_jobs.value("deadlocks", 0);
  out["long_waits"] = server_jobs.value("long_waits", 0);
  out["deadlocks_resolved"] = server_jobs.value("deadlocks_resolved", 0);
  out["completion_time_s"] = MeanP95(completion);
  out["waiting_time_s"] = MeanP95(waiting);
  out["travel_time_s"] = MeanP95(travel);
  nlohmann::json utilisation = nlohmann::json::object();
  if (server_jobs.contains("utilisation")) {
    for (const auto& [id, u] : server_jobs["utilisation"].items()) {
      utilisation[id] = std::round(1000.0 * u.get<double>()) / 1000.0;
    }
  }
  out["utilisation"] = utilisation;
  out["jobs_per_hour"] = run_s > 0.0 ? std::round(10.0 * completed * 3600.0 / run_s) / 10.0 : 0.0;
  nlohmann::json why = nlohmann::json::object();
  for (const auto& [request, reason] : jobs.rejected()) why[request] = reason;
  out["rejections"] = why;
  return out;
}

}  // namespace wardfleet::cli
