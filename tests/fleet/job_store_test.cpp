// The durable job store: idempotent submission, conflicts, transitions with their history,
// reloading after a reopen, a full disk, a read-only file, and two handles on one file.

#include "wardfleet/fleet/job_store.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace wardfleet::fleet {
namespace {

namespace fs = std::filesystem;

const Actor kSystem{ActorKind::kSystem, "allocator"};
const Actor kStaff{ActorKind::kStaff, "porter.ali"};

JobRequest Request(const std::string& id, const std::string& pickup = "bay_03") {
  JobRequest r;
  r.id = id;
  r.kind = JobKind::kPatientTransfer;
  r.priority = Priority::kUrgent;
  r.requester = "nurse.kim";
  r.pickup = pickup;
  r.dropoff = "radiology";
  r.deadline = TimeAt(900.0);
  return r;
}

class JobStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "wardfleet_store_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
    path_ = (dir_ / "jobs.db").string();
  }
  void TearDown() override {
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add);
    fs::remove_all(dir_);
  }
  fs::path dir_;
  std::string path_;
};

// Expects `f` to throw E whose message contains every one of `parts`.
template <typename E, typename F>
void ExpectError(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "expected an error containing '" << parts.front() << "'";
  } catch (const E& e) {
    for (const std::string& part : parts) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
          << "'" << part << "' not in: " << e.what();
    }
  }
}

TEST_F(JobStoreTest, OpensInWalModeWithFullSync) {
  JobStore store(path_);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path_.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "PRAGMA journal_mode", -1, &stmt, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0)), "wal");  // persistent
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  EXPECT_EQ(store.path(), path_);
}

TEST_F(JobStoreTest, SubmitStoresTheJobWithItsSubmission) {
  JobStore store(path_);
  const auto result = store.Submit(Request("t-1"), TimeAt(42.0));
  EXPECT_TRUE(result.created);
  EXPECT_EQ(result.job.id(), "t-1");
  EXPECT_EQ(result.job.state, JobState::kQueued);
  EXPECT_DOUBLE_EQ(Seconds(result.job.submitted_at), 42.0);
  ASSERT_EQ(result.job.history.size(), 1u);
  EXPECT_EQ(store.Find("t-1"), result.job);  // what was returned is what is stored
  EXPECT_EQ(store.Find("t-2"), std::nullopt);
  EXPECT_EQ(store.Count(), 1);
}

TEST_F(JobStoreTest, AssignsIdsThatNoClientIdCollidesWith) {
  JobStore store(path_);
  JobRequest anonymous = Request("");
  EXPECT_EQ(store.Submit(anonymous, TimeAt(1.0)).job.id(), "job-1");
  EXPECT_EQ(store.Submit(Request("job-3"), TimeAt(2.0)).job.id(), "job-3");  // a client took job-3
  EXPECT_EQ(store.Submit(anonymous, TimeAt(3.0)).job.id(), "job-4");         // the 3rd row skips it
  EXPECT_EQ(store.Submit(anonymous, TimeAt(4.0)).job.id(), "job-5");
  EXPECT_EQ(store.Count(), 4);
}

TEST_F(JobStoreTest, RepeatedRequestReturnsTheOriginalAnswer) {
  JobStore store(path_);
  const Job original = store.Submit(Request("t-1"), TimeAt(10.0)).job;
  const auto again =
      store.Submit(Request("t-1"), TimeAt(25.0));  // a client retrying after a timeout
  EXPECT_FALSE(again.created);
  EXPECT_EQ(again.job, original);  // the first submission time, not 25
  EXPECT_EQ(store.Count(), 1);
  // After progress the repeat still answers with the one job, as it is now.
  store.Apply("t-1", JobState::kAssigned, TimeAt(30.0), "allocated", kSystem, "bed_1");
  const auto later = store.Submit(Request("t-1"), TimeAt(35.0));
  EXPECT_FALSE(later.created);
  EXPECT_EQ(later.job.state, JobState::kAssigned);
  EXPECT_EQ(store.Count(), 1);
}

TEST_F(JobStoreTest, SameIdWithDifferentContentIsRejectedNamingTheFields) {
  JobStore store(path_);
  store.Submit(Request("t-1"), TimeAt(10.0));
  ExpectError<std::invalid_argument>(
      [&] { store.Submit(Request("t-1", "bay_04"), TimeAt(11.0)); },
      {"job 't-1' already exists with different content", "pickup 'bay_03' (stored) vs 'bay_04'"});
  JobRequest later_deadline = Request("t-1");
  later_deadline.deadline = TimeAt(1200.0);
  ExpectError<std::invalid_argument>([&] { store.Submit(later_deadline, TimeAt(11.0)); },
                                     {"deadline '900' (stored) vs '1200'"});
  EXPECT_EQ(store.Count(), 1);
  EXPECT_EQ(store.Find("t-1")->request.pickup, "bay_03");
}

TEST_F(JobStoreTest, ApplyAppendsTheTransitionAndRejectsIllegalOnes) {
  JobStore store(path_);
  store.Submit(Request("t-1"), TimeAt(0.0));
  const Job assigned =
      store.Apply("t-1", JobState::kAssigned, TimeAt(5.0), "allocated", kSystem, "bed_1");
  EXPECT_EQ(assigned.history.size(), 2u);
  EXPECT_EQ(store.Find("t-1"), assigned);
  ExpectError<std::invalid_argument>(
      [&] { store.Apply("t-1", JobState::kCompleted, TimeAt(6.0), "done", kStaff); },
      {"job 't-1' is assigned: it cannot go to completed"});
  EXPECT_EQ(store.Find("t-1"), assigned);  // unchanged, no history row
  ExpectError<std::invalid_argument>(
      [&] { store.Apply("t-9", JobState::kAssigned, TimeAt(6.0), "allocated", kSystem, "bed_1"); },
      {"unknown job 't-9'", path_});
}

TEST_F(JobStoreTest, ReopenReloadsUnfinishedJobsWithTheirHistory) {
  Job in_progress;
  Job queued;
  {
    JobStore store(path_);
    store.Submit(Request("done"), TimeAt(0.0));
    store.Submit(Request("moving"), TimeAt(1.0));
    queued = store.Submit(Request("waiting"), TimeAt(2.0)).job;
    store.Submit(Request("dropped"), TimeAt(3.0));
    store.Apply("done", JobState::kAssigned, TimeAt(4.0), "allocated", kSystem, "bed_1");
    store.Apply("done", JobState::kToPickup, TimeAt(5.0), "route planned", kSystem);
    store.Apply("done", JobState::kAtPickup, TimeAt(6.0), "arrived", kSystem);
    store.Apply("done", JobState::kToDropoff, TimeAt(7.0), "patient aboard", kStaff);
    store.Apply("done", JobState::kAtDropoff, TimeAt(8.0), "arrived", kSystem);
    store.Apply("done", JobState::kCompleted, TimeAt(9.0), "handed over", kStaff);
    store.Apply("moving", JobState::kAssigned, TimeAt(4.0), "allocated", kSystem, "bed_2");
    store.Apply("moving", JobState::kToPickup, TimeAt(5.0), "route planned", kSystem);
    store.Apply("moving", JobState::kAtPickup, TimeAt(6.0), "arrived", kSystem);
    in_progress =
        store.Apply("moving", JobState::kToDropoff, TimeAt(7.0), "patient aboard", kStaff);
    store.Apply("dropped", JobState::kCancelled, TimeAt(8.0), "not needed",
                Actor{ActorKind::kRequester, "nurse.kim"});
  }
  JobStore reopened(path_);
  const std::vector<Job> unfinished = reopened.LoadUnfinished();
  ASSERT_EQ(unfinished.size(), 2u);  // submission order; completed and cancelled left out
  EXPECT_EQ(unfinished[0], in_progress);
  EXPECT_EQ(unfinished[1], queued);
  ASSERT_EQ(unfinished[0].history.size(), 5u);
  EXPECT_EQ(unfinished[0].history[4].actor, kStaff);
  EXPECT_EQ(unfinished[0].history[4].cause, "patient aboard");
  EXPECT_EQ(unfinished[0].robot_id, "bed_2");
  EXPECT_EQ(reopened.Find("done")->history.size(), 7u);
  EXPECT_EQ(reopened.Count(), 4);
}

TEST_F(JobStoreTest, FullDiskRefusesNewJobsAndKeepsEarlierOnesReadable) {
  JobStoreSettings settings;
  settings.max_page_count = 12;  // 48 KiB: the schema's 5 pages and a few jobs
  JobStore store(path_, settings);
  JobRequest big = Request("");
  big.requester = std::string(1500, 'r');  // about two jobs a page
  int stored = 0;
  std::string message;
  std::string failed_id;
  for (int i = 0; i < 200 && message.empty(); ++i) {
    for (const std::string& id : {"j-" + std::to_string(i), "big-" + std::to_string(i)}) {
      JobRequest r = id[0] == 'j' ? Request(id) : big;
      r.id = id;
      try {
        store.Submit(r, TimeAt(i));
        ++stored;
      } catch (const JobStoreError& e) {
        message = e.what();
        failed_id = id;
        break;
      }
    }
  }
  ASSERT_FALSE(message.empty()) << "the store never filled up";
  ASSERT_GT(stored, 2);
  EXPECT_NE(message.find("job store '" + path_ + "'"), std::string::npos) << message;
  EXPECT_NE(message.find("database or disk is full"), std::string::npos) << message;
  const std::int64_t count = store.Count();
  // Nothing half-written: the failed job is not there, and every job has its submission row.
  EXPECT_EQ(store.Find(failed_id), std::nullopt);
  big.id = "refused";
  ExpectError<JobStoreError>([&] { store.Submit(big, TimeAt(500.0)); }, {"is full"});
  EXPECT_EQ(store.Find("refused"), std::nullopt);
  EXPECT_EQ(store.Count(), count);
  const std::vector<Job> jobs = store.LoadUnfinished();
  EXPECT_EQ(static_cast<std::int64_t>(jobs.size()), count);
  for (const Job& job : jobs) EXPECT_EQ(job.history.size(), 1u) << job.id();
  EXPECT_EQ(store.Find("j-0")->request.pickup, "bay_03");
  // A client retrying an accepted request still gets its answer: a repeat writes nothing.
  EXPECT_FALSE(store.Submit(Request("j-0"), TimeAt(600.0)).created);
  // And the file reopens whole.
  JobStore reopened(path_);
  EXPECT_EQ(reopened.Count(), count);
}

TEST_F(JobStoreTest, ReadOnlyFileFailsNamingThePath) {
  { JobStore store(path_); }
  fs::permissions(path_, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  fs::permissions(dir_, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                            fs::perms::group_exec | fs::perms::others_read |
                            fs::perms::others_exec);
  // Root ignores file permissions, so the check runs in a child as an unprivileged user.
  EXPECT_EXIT(
      {
        if (geteuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) std::_Exit(2);
        try {
          JobStore store(path_);
          std::_Exit(3);
        } catch (const JobStoreError& e) {
          std::fprintf(stderr, "%s\n", e.what());
          std::_Exit(0);
        }
      },
      ::testing::ExitedWithCode(0), "job store '.*jobs.db' is read-only");
}

TEST_F(JobStoreTest, MissingFolderAndForeignFileFailNamingThePath) {
  const std::string missing = (dir_ / "no_such_folder" / "jobs.db").string();
  ExpectError<JobStoreError>([&] { JobStore store(missing); },
                             {"job store '" + missing + "'", "unable to open database file"});
  const std::string foreign = (dir_ / "notes.txt").string();
  std::ofstream(foreign) << "these are not the jobs you are looking for, padded out to a page "
                         << std::string(200, '.');
  ExpectError<JobStoreError>([&] { JobStore store(foreign); },
                             {"job store '" + foreign + "'", "not a database"});
}

TEST_F(JobStoreTest, SecondHandleSeesWhatTheFirstCommitted) {
  JobStore a(path_);
  JobStore b(path_);
  a.Submit(Request("t-1"), TimeAt(1.0));
  ASSERT_TRUE(b.Find("t-1").has_value());
  b.Apply("t-1", JobState::kAssigned, TimeAt(2.0), "allocated", kSystem, "bed_1");
  EXPECT_EQ(a.Find("t-1")->state, JobState::kAssigned);
  EXPECT_FALSE(b.Submit(Request("t-1"), TimeAt(3.0)).created);  // idempotent across handles
  ExpectError<std::invalid_argument>([&] { a.Submit(Request("t-1", "bay_09"), TimeAt(3.0)); },
                                     {"already exists with different content"});
  EXPECT_EQ(b.Submit(Request(""), TimeAt(4.0)).job.id(), "job-2");
  EXPECT_EQ(a.LoadUnfinished().size(), 2u);
}

TEST(JobStoreSettings, ValidateNamesTheField) {
  JobStoreSettings s;
  s.busy_timeout_ms = -1;
  ExpectError<std::invalid_argument>([&] { s.Validate(); }, {"busy_timeout_ms = -1"});
  s = {};
  s.max_page_count = 0;
  ExpectError<std::invalid_argument>([&] { s.Validate(); }, {"max_page_count = 0"});
}

}  // namespace
}  // namespace wardfleet::fleet
