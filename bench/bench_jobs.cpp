// Job request to acknowledgement over DDS (issue 5: p99 at most 50 ms on this machine). A client
// writes a JobRequest and waits for its JobReply; the server side is the serve process's own
// JobDesk around the real fleet step (fleet::Fleet) and fleet::JobStore (a temporary file, WAL with
// synchronous=FULL: every acknowledgement waits for its commit to be on disk). Each request is a
// new job (a new id), so every one is a commit.
//
// The two sides are two DDS domains of one process with one external domain id (proto::
// LoopbackConfig): they talk over the loopback interface as two processes would, not through
// Cyclone's in-process shortcut. The responder runs on its own thread, woken by a WaitSet, as the
// server's receiver is (in `wardfleet serve` the cycle thread answers between cycles; a cycle's
// work, typically 10 to 30 ms, comes on top when a request arrives during one).
//
// Reported: the round trip's p50, p99 and max (ms, wall time: the latency a person sees), and the
// store's size.
//
// BM_JobRequestToAckServe does the same against a running `wardfleet serve` on the domain
// WARDFLEET_BENCH_JOBS_DOMAIN (CYCLONEDDS_URI as the server's), skipped without it: the whole
// path, with the cycle thread answering between cycles. Its jobs (bay_01 to bay_02, kinds in turn)
// may not start for a day, so that no robot moves for them.

#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "bench_timing.hpp"
#include "wardfleet/fleet/fleet.hpp"
#include "wardfleet/fleet/job_store.hpp"
#include "wardfleet/map/facility.hpp"
#include "wardfleet/map/world_map.hpp"
#include "wardfleet/planner/planner.hpp"
#include "wardfleet/proto/dds.hpp"
#include "wardfleet/server/job_desk.hpp"
#include "wardfleet/server/validation.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace wardfleet;

void BM_JobRequestToAck(benchmark::State& state) {
  const map::Facility facility = map::DefaultFacility();
  const map::WorldMap world(facility);
  const fs::path dir =
      fs::temp_directory_path() / ("wardfleet_bench_jobs_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  fleet::JobStore store((dir / "jobs.sqlite").string());
  fleet::Fleet fleet(facility, world, &store);
  fleet.AddJobRobot("cart_1", fleet::RobotModel::Cart(), "parking_01");
  fleet.AddJobRobot("bed_1", fleet::RobotModel::Bed(), "parking_02");

  // Cyclone's default ports (7400 + 250 x domain + ...) stay below 65536 only up to domain 232:
  // domain 235 failed to create its sockets.
  const uint32_t external = 150 + static_cast<uint32_t>(getpid() % 80);
  proto::Participant server(1, proto::LoopbackConfig(4, 0, external));
  proto::Participant client(2, proto::LoopbackConfig(4, 0, external));
  server::JobDesk desk(server, "bench");
  desk.SetFleet(&fleet);
  proto::Reader<wardfleet_msg_JobRequest> requests(server, proto::Topic::kJobRequest);
  proto::WaitSet server_wait(server);
  server_wait.Attach(requests.ReadCondition(), 1);
  std::atomic<bool> stop{false};
  std::jthread responder([&] {
    while (!stop.load()) {
      server_wait.Wait(std::chrono::milliseconds(200));
      requests.Take([&](const wardfleet_msg_JobRequest& m, const dds_sample_info_t&) {
        if (server::Check(m)) return;
        desk.OnRequest(m, fleet::TimeAt(server::UnixNow()));
        desk.PublishChanged();
      });
    }
  });

  proto::Writer<wardfleet_msg_JobRequest> writer(client, proto::Topic::kJobRequest);
  proto::Reader<wardfleet_msg_JobReply> replies(client, proto::Topic::kJobReply);
  proto::WaitSet client_wait(client);
  client_wait.Attach(replies.ReadCondition(), 1);
  const auto match_end = Clock::now() + std::chrono::seconds(20);
  while ((writer.MatchedReaders() == 0 || replies.MatchedWriters() == 0) &&
         Clock::now() < match_end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (writer.MatchedReaders() == 0 || replies.MatchedWriters() == 0) {
    state.SkipWithError("the client and the responder did not match within 20 s");
    stop = true;
    server_wait.Wake();
    return;
  }

  std::vector<double> ms;
  int n = 0;
  int rejected = 0;
  for (auto _ : state) {
    ++n;
    fleet::JobRequest r;
    r.id = "bench-" + std::to_string(n);
    r.kind = n % 2 == 0 ? fleet::JobKind::kPatientTransfer : fleet::JobKind::kMaterial;
    r.priority = fleet::Priority::kRoutine;
    r.requester = "bench";
    r.pickup = "bay_01";
    r.dropoff = "bay_02";
    const std::string request_id = "req-" + std::to_string(n);
    proto::Sample<wardfleet_msg_JobRequest> msg(proto::Topic::kJobRequest);
    server::FillRequest(r, request_id, *msg);
    const auto start = Clock::now();
    writer.Write(*msg);
    bool answered = false;
    while (!answered) {
      client_wait.Wait(std::chrono::seconds(5));
      replies.Take([&](const wardfleet_msg_JobReply& reply, const dds_sample_info_t&) {
        if (server::TextOf(reply.request_id) != request_id) return;
        answered = true;
        rejected += !reply.accepted;
      });
      if (!answered && Clock::now() - start > std::chrono::seconds(5)) break;
    }
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  stop = true;
  server_wait.Wake();
  responder.join();
  using bench::Percentile;
  state.counters["p50_ms"] = Percentile(ms, 0.5);
  state.counters["p99_ms"] = Percentile(ms, 0.99);
  state.counters["max_ms"] = Percentile(ms, 1.0);
  state.counters["rejected"] = rejected;
  state.counters["stored_jobs"] = static_cast<double>(store.Count());
  std::error_code ec;
  fs::remove_all(dir, ec);
}
BENCHMARK(BM_JobRequestToAck)->Iterations(1000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_JobRequestToAckServe(benchmark::State& state) {
  const char* domain_text = std::getenv("WARDFLEET_BENCH_JOBS_DOMAIN");
  if (domain_text == nullptr) {
    state.SkipWithError("set WARDFLEET_BENCH_JOBS_DOMAIN to a running serve's domain");
    for (auto _ : state) {
    }
    return;
  }
  proto::Participant client(static_cast<uint32_t>(std::stoul(domain_text)));
  proto::Writer<wardfleet_msg_JobRequest> writer(client, proto::Topic::kJobRequest);
  proto::Reader<wardfleet_msg_JobReply> replies(client, proto::Topic::kJobReply);
  proto::WaitSet client_wait(client);
  client_wait.Attach(replies.ReadCondition(), 1);
  const auto match_end = Clock::now() + std::chrono::seconds(20);
  while ((writer.MatchedReaders() == 0 || replies.MatchedWriters() == 0) &&
         Clock::now() < match_end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (writer.MatchedReaders() == 0 || replies.MatchedWriters() == 0) {
    state.SkipWithError("no server on that domain within 20 s");
    for (auto _ : state) {
    }
    return;
  }
  std::vector<double> ms;
  int n = 0, rejected = 0;
  const std::string run = std::to_string(getpid());
  for (auto _ : state) {
    ++n;
    fleet::JobRequest r;
    r.id = "bench-" + run + "-" + std::to_string(n);
    r.kind = n % 2 == 0 ? fleet::JobKind::kPatientTransfer : fleet::JobKind::kMaterial;
    r.requester = "bench";
    r.pickup = "bay_01";
    r.dropoff = "bay_02";
    r.earliest_start = fleet::TimeAt(server::UnixNow() + 86400.0);
    const std::string request_id = "req-" + run + "-" + std::to_string(n);
    proto::Sample<wardfleet_msg_JobRequest> msg(proto::Topic::kJobRequest);
    server::FillRequest(r, request_id, *msg);
    const auto start = Clock::now();
    writer.Write(*msg);
    bool answered = false;
    while (!answered && Clock::now() - start < std::chrono::seconds(5)) {
      client_wait.Wait(std::chrono::seconds(1));
      replies.Take([&](const wardfleet_msg_JobReply& reply, const dds_sample_info_t&) {
        if (server::TextOf(reply.request_id) != request_id) return;
        answered = true;
        rejected += !reply.accepted;
      });
    }
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
  }
  using bench::Percentile;
  state.counters["p50_ms"] = Percentile(ms, 0.5);
  state.counters["p99_ms"] = Percentile(ms, 0.99);
  state.counters["max_ms"] = Percentile(ms, 1.0);
  state.counters["rejected"] = rejected;
}
BENCHMARK(BM_JobRequestToAckServe)->Iterations(300)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  wardfleet::planner::SeedOmpl(1);
  spdlog::set_level(spdlog::level::warn);  // the desk logs every job accepted
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
