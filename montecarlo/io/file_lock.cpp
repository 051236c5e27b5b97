#include "montecarlo/io/file_lock.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>

#include "core/errors.hpp"

namespace ppsim::h5 {
namespace {

struct flock wholeFile(short type) {
  struct flock l {};
  l.l_type = type;
  l.l_whence = SEEK_SET;
  l.l_start = 0;
  l.l_len = 0;  // to the end, whatever the size
  return l;
}

// The pid of the process holding a lock on the open file `fd` that conflicts with a write lock, 0 if none.
long conflictingPid(int fd) {
  struct flock l = wholeFile(F_WRLCK);
  if (fcntl(fd, F_GETLK, &l) != 0 || l.l_type == F_UNLCK) return 0;
  return static_cast<long>(l.l_pid);
}

std::string inUse(const std::string& path, long pid) {
  return path + ": in use by process " + std::to_string(pid) +
         " (another ppsim writes it; wait for it to end, or stop it: its finished runs stay in the file and --resume "
         "completes them)";
}

}  // namespace

FileLock FileLock::acquire(const std::string& path) {
  const std::string lock_path = path + ".lock";
  // The lock file may be unlinked by its previous holder between our open and our lock: then we hold a lock on
  // a file nobody else can see. So after locking, check that the path still names the file we locked.
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
      const int err = errno;
      const std::filesystem::path folder = std::filesystem::path(path).parent_path();
      if (err == ENOENT && !folder.empty() && !std::filesystem::is_directory(folder))
        throw ConfigError(path + ": cannot write there (no folder " + folder.string() + ")");
      if (err == EACCES || err == EROFS || err == ENOENT || err == ENOTDIR)
        throw ConfigError(path + ": cannot write there (cannot make " + lock_path + ": " + std::strerror(err) + ")");
      throw std::runtime_error("cannot make the lock file " + lock_path + ": " + std::strerror(err));
    }
    struct flock l = wholeFile(F_WRLCK);
    if (fcntl(fd, F_SETLK, &l) != 0) {
      const int err = errno;
      const long pid = conflictingPid(fd);
      ::close(fd);
      if (err == EACCES || err == EAGAIN) {
        if (pid == 0) continue;  // released between the two calls: try again
        throw ConfigError(inUse(path, pid));
      }
      throw std::runtime_error("cannot lock " + lock_path + ": " + std::strerror(err));
    }
    struct stat held {
    }, named{};
    if (fstat(fd, &held) != 0 || stat(lock_path.c_str(), &named) != 0 || held.st_ino != named.st_ino ||
        held.st_dev != named.st_dev) {
      ::close(fd);
      continue;
    }
    const std::string pid = std::to_string(static_cast<long>(getpid())) + "\n";
    if (ftruncate(fd, 0) != 0 || pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
      ::close(fd);
      throw std::runtime_error("cannot write the lock file " + lock_path + ": " + std::strerror(errno));
    }
    FileLock lock;
    lock.fd_ = fd;
    lock.lock_path_ = lock_path;
    return lock;
  }
  throw std::runtime_error("cannot lock " + lock_path + ": it keeps being replaced");
}

FileLock::FileLock(FileLock&& o) noexcept : fd_(std::exchange(o.fd_, -1)), lock_path_(std::move(o.lock_path_)) {}

FileLock& FileLock::operator=(FileLock&& o) noexcept {
  if (this != &o) {
    release();
    fd_ = std::exchange(o.fd_, -1);
    lock_path_ = std::move(o.lock_path_);
  }
  return *this;
}

FileLock::~FileLock() { release(); }

void FileLock::release() {
  if (fd_ < 0) return;
  ::unlink(lock_path_.c_str());  // while still locked: the next writer re-checks the inode it locked
  ::close(fd_);
  fd_ = -1;
}

}  // namespace ppsim::h5
