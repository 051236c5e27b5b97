// A writer's lock on an output file: while one process writes a study (ppsim mc, merge), a second writer, a
// --resume or a --force on the same path is refused with "in use by process N" instead of breaking it.
#pragma once
#include <string>

namespace ppsim::h5 {

// A POSIX write lock (fcntl F_SETLK) on the file beside `path` named `path + ".lock"`, which holds the
// writer's pid. The lock, not the file, is the truth: a lock file left by a killed process is free (the
// kernel releases a dead process's locks), so a kill -9 never blocks the --resume that follows it.
// The lock file is removed when the lock is released.
class FileLock {
 public:
  FileLock() = default;
  // Throws ConfigError "<path>: in use by process N (…)" when another process holds the lock, and
  // std::runtime_error when the lock file cannot be made (a read-only folder, say).
  static FileLock acquire(const std::string& path);
  FileLock(FileLock&& o) noexcept;
  FileLock& operator=(FileLock&& o) noexcept;
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  ~FileLock();
  bool held() const { return fd_ >= 0; }

 private:
  void release();
  int fd_ = -1;
  std::string lock_path_;
};

}  // namespace ppsim::h5
