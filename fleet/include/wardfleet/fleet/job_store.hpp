#pragma once
// The durable job store (issue 5): every accepted job and every transition of it, in one SQLite
// file, so that a server killed at any moment loses nothing it acknowledged. docs/jobs.md has the
// schema and the guarantees.
//
// - WAL journal, synchronous=FULL: a Submit or Apply returns only after its commit is on
//   disk.
// - A job and its history change in one transaction: after a failure nothing half-written remains.
// - Idempotent: a request with a client id that is already stored and the same content returns
//   the stored job; the same id with other content is rejected.
//
// Core module: no clock of its own (times are arguments), no threads. One JobStore is one SQLite
// connection; several (in one process or several) may open the same file, each sees what the
// others committed.

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "wardfleet/fleet/job.hpp"

namespace wardfleet::fleet {

/// The store cannot be opened, read or written (disk full, I/O error, read-only file, a file that
/// is not a job store). what() names the path and SQLite's message.
class JobStoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct JobStoreSettings {
  /// ms; how long a write waits for another connection's transaction to end before it fails
  /// (SQLite's busy timeout). [0, 60000].
  int busy_timeout_ms = 5000;
  /// Pages (of 4096 bytes); a cap on the file's size (PRAGMA max_page_count), beyond which writes
  /// fail as on a full disk. Unset: SQLite's default (no practical cap). >= 1.
  std::optional<std::int64_t> max_page_count;

  /// Throws std::invalid_argument naming the field and value.
  void Validate() const;
};

class JobStore {
 public:
  /// Opens the store at `path`, creating the file and its tables when there is none. Throws
  /// JobStoreError naming the path when it cannot be opened for writing (a read-only file or
  /// folder, a missing folder), is not a job store or has a schema version this build does not
  /// know; std::invalid_argument for invalid settings.
  explicit JobStore(const std::string& path, JobStoreSettings settings = {});
  ~JobStore();
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;
  JobStore(JobStore&&) noexcept;
  JobStore& operator=(JobStore&&) noexcept;

  struct SubmitResult {
    Job job;              ///< as stored (for a repeat: as it is now)
    bool created = true;  ///< false: a repeat of a stored request (nothing was written)
  };
  /// Stores a new job (state queued) submitted at time t and returns it after the commit. An
  /// empty request id is replaced by the next free "job-N". A request whose id is stored already
  /// with identical content returns the stored job with created = false. Throws
  /// std::invalid_argument "job 'ID' already exists with different content: FIELD ..." when the
  /// id is stored with other content; JobStoreError naming the path and SQLite's message when the
  /// store cannot be written (nothing of the job is stored then).
  SubmitResult Submit(const JobRequest& request, Time t);

  /// Applies one transition (fleet::ApplyTransition) to the stored job and stores the new state
  /// and the history entry in one transaction; returns the job after the commit. Throws
  /// std::invalid_argument for an unknown job or an illegal transition (naming the job, its state
  /// and `to`); JobStoreError when the store cannot be written (the stored job is unchanged).
  Job Apply(const std::string& job_id, JobState to, Time t, const std::string& cause,
            const Actor& actor, const std::string& robot_id = {});

  /// The stored job with its history, std::nullopt when there is none with that id.
  std::optional<Job> Find(const std::string& job_id) const;
  /// Every job that is not completed, failed or cancelled, with its history, in submission order:
  /// what a restarted server resumes.
  std::vector<Job> LoadUnfinished() const;
  /// The number of stored jobs, finished or not.
  std::int64_t Count() const;

  const std::string& path() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// Copies the job store at `store` to a new file `to` with SQLite's online backup: safe while a
/// server writes the store (the copy is one consistent snapshot, committed jobs only; the server's
/// writes wait at most its busy timeout). The store is opened read-only and must exist; `to` must
/// not (a backup never overwrites). The copy is then opened as a job store and checked
/// (PRAGMA integrity_check). Returns the number of jobs in the copy. Throws JobStoreError naming
/// the path and SQLite's message otherwise (a partial copy is removed).
std::int64_t BackupJobStore(const std::string& store, const std::string& to);

}  // namespace wardfleet::fleet
