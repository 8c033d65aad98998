#include "wardfleet/fleet/job_store.hpp"

#include <sqlite3.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <utility>

namespace wardfleet::fleet {
namespace {

// Schema version 1 (PRAGMA user_version). A job is one row of `jobs`, its history the rows of
// `history` with its seq, numbered from 0 (the submission). docs/jobs.md.
constexpr int kSchemaVersion = 1;
constexpr const char* kSchema = R"sql(
CREATE TABLE jobs(
  seq INTEGER PRIMARY KEY,
  id TEXT NOT NULL UNIQUE,
  kind TEXT NOT NULL,
  priority TEXT NOT NULL,
  requester TEXT NOT NULL,
  pickup TEXT NOT NULL,
  dropoff TEXT NOT NULL,
  earliest_start REAL,
  deadline REAL,
  submitted_at REAL NOT NULL,
  state TEXT NOT NULL,
  robot_id TEXT NOT NULL,
  failure_reason TEXT NOT NULL);
CREATE INDEX jobs_by_state ON jobs(state);
CREATE TABLE history(
  job_seq INTEGER NOT NULL REFERENCES jobs(seq),
  n INTEGER NOT NULL,
  t REAL NOT NULL,
  from_state TEXT,
  to_state TEXT NOT NULL,
  cause TEXT NOT NULL,
  actor_kind TEXT NOT NULL,
  actor_name TEXT NOT NULL,
  robot_id TEXT NOT NULL,
  PRIMARY KEY(job_seq, n)) WITHOUT ROWID;
PRAGMA user_version = 1;
)sql";

constexpr const char* kJobColumns =
    "seq, id, kind, priority, requester, pickup, dropoff, earliest_start, deadline, submitted_at, "
    "state, robot_id, failure_reason";

struct DbCloser {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
struct StmtFinalizer {
  void operator()(sqlite3_stmt* stmt) const { sqlite3_finalize(stmt); }
};
using DbHandle = std::unique_ptr<sqlite3, DbCloser>;

std::string FormatTime(const std::optional<Time>& t) {
  if (!t) return "none";
  std::ostringstream out;
  out << Seconds(*t);
  return out.str();
}

}  // namespace

void JobStoreSettings::Validate() const {
  if (busy_timeout_ms < 0 || busy_timeout_ms > 60000) {
    throw std::invalid_argument("JobStoreSettings.busy_timeout_ms = " +
                                std::to_string(busy_timeout_ms) + " (expected 0 to 60000)");
  }
  if (max_page_count && *max_page_count < 1) {
    throw std::invalid_argument("JobStoreSettings.max_page_count = " +
                                std::to_string(*max_page_count) + " (expected >= 1)");
  }
}

class JobStore::Impl {
 public:
  Impl(std::string path, const JobStoreSettings& settings) : path_(std::move(path)) {
    sqlite3* raw = nullptr;
    const int rc =
        sqlite3_open_v2(path_.c_str(), &raw, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
    db_.reset(raw);  // sqlite3_open_v2 hands out a handle even when it fails
    if (rc != SQLITE_OK) Fail("opening", rc);
    // SQLite falls back to reading when the file cannot be opened for writing.
    if (sqlite3_db_readonly(db_.get(), "main") == 1) {
      throw JobStoreError("job store '" + path_ +
                          "' is read-only (file or folder permissions): it cannot take jobs");
    }
    sqlite3_extended_result_codes(db_.get(), 1);
    sqlite3_busy_timeout(db_.get(), settings.busy_timeout_ms);
    const std::string mode = QueryText("PRAGMA journal_mode = WAL", "setting WAL mode");
    if (mode != "wal") {
      throw JobStoreError("job store '" + path_ + "': journal mode is '" + mode +
                          "', not WAL (the file system may not support it)");
    }
    Exec("PRAGMA synchronous = FULL", "setting synchronous=FULL");
    Exec("PRAGMA foreign_keys = ON", "enabling foreign keys");
    if (settings.max_page_count) {
      Exec("PRAGMA max_page_count = " + std::to_string(*settings.max_page_count),
           "setting max_page_count");
    }
    Tx tx(*this);
    const std::string version = QueryText("PRAGMA user_version", "reading the schema version");
    if (version == "0") {
      Exec(kSchema, "creating the tables");
    } else if (version != std::to_string(kSchemaVersion)) {
      throw JobStoreError("job store '" + path_ + "' has schema version " + version +
                          "; this build knows version " + std::to_string(kSchemaVersion));
    }
    tx.Commit();
  }

  // A prepared statement; bind parameters are 1-based as in SQLite.
  class Stmt {
   public:
    Stmt(Impl& store, const std::string& sql) : store_(store) {
      sqlite3_stmt* raw = nullptr;
      const int rc = sqlite3_prepare_v2(store.db_.get(), sql.c_str(), -1, &raw, nullptr);
      stmt_.reset(raw);
      if (rc != SQLITE_OK) store.Fail("preparing '" + sql + "'", rc);
    }
    Stmt& Bind(int i, const std::string& text) {
      Check(sqlite3_bind_text(stmt_.get(), i, text.c_str(), static_cast<int>(text.size()),
                              SQLITE_TRANSIENT));
      return *this;
    }
    Stmt& Bind(int i, std::int64_t value) {
      Check(sqlite3_bind_int64(stmt_.get(), i, value));
      return *this;
    }
    Stmt& Bind(int i, double value) {
      Check(sqlite3_bind_double(stmt_.get(), i, value));
      return *this;
    }
    /// A time as Unix seconds (REAL): the store's column type.
    Stmt& Bind(int i, Time t) { return Bind(i, Seconds(t)); }
    Stmt& Bind(int i, const std::optional<Time>& t) {
      Check(t ? sqlite3_bind_double(stmt_.get(), i, Seconds(*t))
              : sqlite3_bind_null(stmt_.get(), i));
      return *this;
    }
    /// True while there is a row.
    bool Step(const std::string& what) {
      const int rc = sqlite3_step(stmt_.get());
      if (rc == SQLITE_ROW) return true;
      if (rc == SQLITE_DONE) return false;
      store_.Fail(what, rc);
    }
    std::string Text(int col) const {
      const auto* p = sqlite3_column_text(stmt_.get(), col);
      return p ? std::string(reinterpret_cast<const char*>(p),
                             static_cast<std::size_t>(sqlite3_column_bytes(stmt_.get(), col)))
               : std::string();
    }
    std::int64_t Int(int col) const { return sqlite3_column_int64(stmt_.get(), col); }
    double Real(int col) const { return sqlite3_column_double(stmt_.get(), col); }
    Time TimeOf(int col) const { return TimeAt(Real(col)); }
    std::optional<Time> OptionalTime(int col) const {
      if (sqlite3_column_type(stmt_.get(), col) == SQLITE_NULL) return std::nullopt;
      return TimeOf(col);
    }
    bool IsNull(int col) const { return sqlite3_column_type(stmt_.get(), col) == SQLITE_NULL; }

   private:
    void Check(int rc) {
      if (rc != SQLITE_OK) store_.Fail("binding a parameter", rc);
    }
    Impl& store_;
    std::unique_ptr<sqlite3_stmt, StmtFinalizer> stmt_;
  };

  // BEGIN IMMEDIATE (write) or BEGIN (read snapshot); rolled back unless committed.
  class Tx {
   public:
    explicit Tx(Impl& store, bool write = true) : store_(store) {
      store_.Exec(write ? "BEGIN IMMEDIATE" : "BEGIN", "starting a transaction");
    }
    ~Tx() {
      // After some errors (SQLITE_FULL, SQLITE_IOERR) SQLite has rolled back already.
      if (!committed_ && sqlite3_get_autocommit(store_.db_.get()) == 0) {
        sqlite3_exec(store_.db_.get(), "ROLLBACK", nullptr, nullptr, nullptr);
      }
    }
    Tx(const Tx&) = delete;
    Tx& operator=(const Tx&) = delete;
    void Commit() {
      store_.Exec("COMMIT", "committing");
      committed_ = true;
    }

   private:
    Impl& store_;
    bool committed_ = false;
  };

  [[noreturn]] void Fail(const std::string& what, int rc) const {
    const char* message = db_ ? sqlite3_errmsg(db_.get()) : sqlite3_errstr(rc);
    throw JobStoreError("job store '" + path_ + "': " + what + " failed: " + message + " (" +
                        sqlite3_errstr(rc) + ", code " + std::to_string(rc) + ")");
  }

  void Exec(const std::string& sql, const std::string& what) {
    const int rc = sqlite3_exec(db_.get(), sql.c_str(), nullptr, nullptr, nullptr);
    if (rc != SQLITE_OK) Fail(what, rc);
  }

  std::string QueryText(const std::string& sql, const std::string& what) {
    Stmt s(*this, sql);
    return s.Step(what) ? s.Text(0) : std::string();
  }

  // The job called `id` with its seq and history.
  std::optional<std::pair<std::int64_t, Job>> Load(const std::string& id) {
    Stmt s(*this, std::string("SELECT ") + kJobColumns + " FROM jobs WHERE id = ?1");
    s.Bind(1, id);
    if (!s.Step("reading job '" + id + "'")) return std::nullopt;
    return ReadJob(s);
  }

  std::pair<std::int64_t, Job> ReadJob(const Stmt& s) {
    const std::int64_t seq = s.Int(0);
    Job job;
    job.request.id = s.Text(1);
    try {
      job.request.kind = ParseJobKind(s.Text(2));
      job.request.priority = ParsePriority(s.Text(3));
      job.request.requester = s.Text(4);
      job.request.pickup = s.Text(5);
      job.request.dropoff = s.Text(6);
      job.request.earliest_start = s.OptionalTime(7);
      job.request.deadline = s.OptionalTime(8);
      job.submitted_at = s.TimeOf(9);
      job.state = ParseJobState(s.Text(10));
      job.robot_id = s.Text(11);
      job.failure_reason = s.Text(12);
      Stmt h(*this,
             "SELECT t, from_state, to_state, cause, actor_kind, actor_name, robot_id "
             "FROM history WHERE job_seq = ?1 ORDER BY n");
      h.Bind(1, seq);
      while (h.Step("reading the history of job '" + job.id() + "'")) {
        Transition tr;
        tr.t = h.TimeOf(0);
        if (!h.IsNull(1)) tr.from = ParseJobState(h.Text(1));
        tr.to = ParseJobState(h.Text(2));
        tr.cause = h.Text(3);
        tr.actor = Actor{ParseActorKind(h.Text(4)), h.Text(5)};
        tr.robot_id = h.Text(6);
        job.history.push_back(std::move(tr));
      }
    } catch (const std::invalid_argument& e) {
      throw JobStoreError("job store '" + path_ + "': job '" + job.id() +
                          "' is damaged: " + e.what());
    }
    return {seq, std::move(job)};
  }

  void InsertHistory(std::int64_t seq, std::size_t n, const Transition& tr) {
    Stmt s(*this,
           "INSERT INTO history(job_seq, n, t, from_state, to_state, cause, actor_kind, "
           "actor_name, robot_id) VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)");
    s.Bind(1, seq).Bind(2, static_cast<std::int64_t>(n)).Bind(3, tr.t);
    if (tr.from) s.Bind(4, std::string(ToString(*tr.from)));
    s.Bind(5, std::string(ToString(tr.to)))
        .Bind(6, tr.cause)
        .Bind(7, std::string(ToString(tr.actor.kind)))
        .Bind(8, tr.actor.name)
        .Bind(9, tr.robot_id);
    s.Step("storing the history of job seq " + std::to_string(seq));
  }

  std::string path_;
  DbHandle db_;
};

namespace {

// The fields in which `stored` and `asked` differ, for the conflict message.
std::string Differences(const JobRequest& stored, const JobRequest& asked) {
  std::string out;
  const auto add = [&out](const std::string& field, const std::string& a, const std::string& b) {
    if (a == b) return;
    out += (out.empty() ? "" : ", ") + field + " '" + a + "' (stored) vs '" + b + "'";
  };
  add("kind", ToString(stored.kind), ToString(asked.kind));
  add("priority", ToString(stored.priority), ToString(asked.priority));
  add("requester", stored.requester, asked.requester);
  add("pickup", stored.pickup, asked.pickup);
  add("dropoff", stored.dropoff, asked.dropoff);
  add("earliest_start", FormatTime(stored.earliest_start), FormatTime(asked.earliest_start));
  add("deadline", FormatTime(stored.deadline), FormatTime(asked.deadline));
  // Times that print alike but differ in their last bits.
  return out.empty() ? "a time differs below the printed precision" : out;
}

}  // namespace

JobStore::JobStore(const std::string& path, JobStoreSettings settings) {
  settings.Validate();
  impl_ = std::make_unique<Impl>(path, settings);
}
JobStore::~JobStore() = default;
JobStore::JobStore(JobStore&&) noexcept = default;
JobStore& JobStore::operator=(JobStore&&) noexcept = default;

const std::string& JobStore::path() const { return impl_->path_; }

JobStore::SubmitResult JobStore::Submit(const JobRequest& request, Time t) {
  if (!std::isfinite(Seconds(t))) {
    throw std::invalid_argument("JobStore::Submit: submission time " + std::to_string(Seconds(t)) +
                                " is not finite");
  }
  Impl& s = *impl_;
  Impl::Tx tx(s);
  JobRequest stored_request = request;
  if (!request.id.empty()) {
    if (auto existing = s.Load(request.id)) {
      Job& job = existing->second;
      if (job.request == request) return {std::move(job), false};  // read only: tx rolls back
      throw std::invalid_argument(
          "job '" + request.id +
          "' already exists with different content: " + Differences(job.request, request));
    }
  } else {
    Impl::Stmt next(s, "SELECT COALESCE(MAX(seq), 0) + 1 FROM jobs");
    next.Step("choosing a job id");
    for (std::int64_t n = next.Int(0);; ++n) {
      stored_request.id = "job-" + std::to_string(n);
      if (!s.Load(stored_request.id)) break;  // a client may have used this name
    }
  }
  Job job = NewJob(std::move(stored_request), t);
  Impl::Stmt insert(s,
                    "INSERT INTO jobs(id, kind, priority, requester, pickup, dropoff, "
                    "earliest_start, deadline, submitted_at, state, robot_id, failure_reason) "
                    "VALUES(?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)");
  const JobRequest& r = job.request;
  insert.Bind(1, r.id)
      .Bind(2, std::string(ToString(r.kind)))
      .Bind(3, std::string(ToString(r.priority)))
      .Bind(4, r.requester)
      .Bind(5, r.pickup)
      .Bind(6, r.dropoff)
      .Bind(7, r.earliest_start)
      .Bind(8, r.deadline)
      .Bind(9, job.submitted_at)
      .Bind(10, std::string(ToString(job.state)))
      .Bind(11, job.robot_id)
      .Bind(12, job.failure_reason);
  insert.Step("storing job '" + r.id + "'");
  s.InsertHistory(sqlite3_last_insert_rowid(s.db_.get()), 0, job.history.front());
  tx.Commit();
  return {std::move(job), true};
}

Job JobStore::Apply(const std::string& job_id, JobState to, Time t, const std::string& cause,
                    const Actor& actor, const std::string& robot_id) {
  Impl& s = *impl_;
  Impl::Tx tx(s);
  auto loaded = s.Load(job_id);
  if (!loaded) {
    throw std::invalid_argument("unknown job '" + job_id + "' in job store '" + s.path_ + "'");
  }
  auto& [seq, job] = *loaded;
  const Transition& tr = ApplyTransition(job, to, t, cause, actor, robot_id);
  Impl::Stmt update(s,
                    "UPDATE jobs SET state = ?1, robot_id = ?2, failure_reason = ?3 "
                    "WHERE seq = ?4");
  update.Bind(1, std::string(ToString(job.state)))
      .Bind(2, job.robot_id)
      .Bind(3, job.failure_reason)
      .Bind(4, seq);
  update.Step("updating job '" + job_id + "'");
  s.InsertHistory(seq, job.history.size() - 1, tr);
  tx.Commit();
  return std::move(job);
}

std::optional<Job> JobStore::Find(const std::string& job_id) const {
  Impl::Tx tx(*impl_, /*write=*/false);
  auto loaded = impl_->Load(job_id);
  if (!loaded) return std::nullopt;
  return std::move(loaded->second);
}

std::vector<Job> JobStore::LoadUnfinished() const {
  Impl& s = *impl_;
  Impl::Tx tx(s, /*write=*/false);  // one snapshot for the jobs and their histories
  Impl::Stmt q(s, std::string("SELECT ") + kJobColumns +
                      " FROM jobs WHERE state NOT IN ('completed', 'failed', 'cancelled') "
                      "ORDER BY seq");
  std::vector<Job> jobs;
  while (q.Step("reading unfinished jobs")) jobs.push_back(s.ReadJob(q).second);
  return jobs;
}

std::int64_t JobStore::Count() const {
  Impl::Stmt q(*impl_, "SELECT COUNT(*) FROM jobs");
  q.Step("counting jobs");
  return q.Int(0);
}

std::int64_t BackupJobStore(const std::string& store, const std::string& to) {
  namespace fs = std::filesystem;
  if (!fs::is_regular_file(store)) {
    throw JobStoreError("job store '" + store + "': no such file (is --store right?)");
  }
  if (fs::exists(to)) {
    throw JobStoreError("backup '" + to + "': the file exists already (a backup never overwrites)");
  }
  const auto fail = [](const std::string& what, sqlite3* db) {
    return JobStoreError(what + ": " + (db ? sqlite3_errmsg(db) : "out of memory"));
  };
  sqlite3* raw = nullptr;
  int rc = sqlite3_open_v2(store.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr);
  DbHandle from(raw);
  if (rc != SQLITE_OK) throw fail("job store '" + store + "': opening failed", from.get());
  sqlite3_busy_timeout(from.get(), 5000);
  raw = nullptr;
  rc = sqlite3_open_v2(to.c_str(), &raw, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  DbHandle copy(raw);
  const auto remove_copy = [&] {
    copy.reset();
    std::error_code ec;
    fs::remove(to, ec);
  };
  if (rc != SQLITE_OK) {
    JobStoreError e = fail("backup '" + to + "': creating failed", copy.get());
    remove_copy();
    throw e;
  }
  sqlite3_backup* backup = sqlite3_backup_init(copy.get(), "main", from.get(), "main");
  if (backup == nullptr) {
    JobStoreError e = fail("backup '" + to + "'", copy.get());
    remove_copy();
    throw e;
  }
  // All pages in one step: one consistent snapshot; a busy or locked source is waited for.
  do {
    rc = sqlite3_backup_step(backup, -1);
    if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED) sqlite3_sleep(20);
  } while (rc == SQLITE_OK || rc == SQLITE_BUSY || rc == SQLITE_LOCKED);
  sqlite3_backup_finish(backup);
  if (rc != SQLITE_DONE) {
    JobStoreError e("backup of '" + store + "' to '" + to + "' failed: " + sqlite3_errstr(rc));
    remove_copy();
    throw e;
  }
  from.reset();
  std::string integrity;
  {
    sqlite3_stmt* raw_stmt = nullptr;
    if (sqlite3_prepare_v2(copy.get(), "PRAGMA integrity_check", -1, &raw_stmt, nullptr) ==
        SQLITE_OK) {
      std::unique_ptr<sqlite3_stmt, StmtFinalizer> stmt(raw_stmt);
      if (sqlite3_step(stmt.get()) == SQLITE_ROW) {
        integrity = reinterpret_cast<const char*>(sqlite3_column_text(stmt.get(), 0));
      }
    }
  }
  if (integrity != "ok") {
    remove_copy();
    throw JobStoreError("backup '" + to + "' fails SQLite's integrity check: " + integrity);
  }
  copy.reset();
  try {
    JobStore check(to);  // a job store of this build's schema
    return check.Count();
  } catch (const JobStoreError&) {
    remove_copy();
    throw;
  }
}

}  // namespace wardfleet::fleet
