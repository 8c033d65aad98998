#pragma once
// A job store's file for an in-process run: the one given, or a fresh temporary file removed
// afterwards (with SQLite's -wal and -shm files).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>

namespace wardfleet::runs {

class TempStore {
 public:
  explicit TempStore(std::string path = {}) : path_(std::move(path)) {
    if (path_.empty()) {
      char name[96];
      static int counter = 0;
      std::snprintf(name, sizeof name, "wardfleet-sim-%d-%d.sqlite", static_cast<int>(getpid()),
                    ++counter);
      path_ = (std::filesystem::temp_directory_path() / name).string();
      owned_ = true;
      Remove();
    }
  }
  ~TempStore() {
    if (owned_) Remove();
  }
  TempStore(const TempStore&) = delete;
  TempStore& operator=(const TempStore&) = delete;
  const std::string& path() const { return path_; }

 private:
  void Remove() {
    std::error_code ec;
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(path_ + suffix, ec);
  }
  std::string path_;
  bool owned_ = false;
};

}  // namespace wardfleet::runs
