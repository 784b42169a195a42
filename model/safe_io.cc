#include "model/safe_io.h"

#include "model/error.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <random>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace motif {
namespace {

std::string KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

std::string Errno() { return std::strerror(errno); }

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  int release() {
    const int fd = fd_;
    fd_ = -1;
    return fd;
  }

 private:
  int fd_;
};

// Writes all of `data`, retrying short writes and EINTR. False on any error (errno set).
bool WriteAll(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (n == 0) {
      errno = EIO;
      return false;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

std::string ReadInputFile(const std::string& path, const std::string& what, std::size_t max_bytes) {
  const std::string name = what + " '" + path + "'";
  if (path.empty()) throw InputError("cannot open " + what + ": the file name is empty");
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw InputError("cannot open " + name + ": " + Errno());
  if (!S_ISREG(st.st_mode))
    throw InputError("cannot open " + name + ": it is " + KindOf(st.st_mode) + ", expected a regular file");
  // O_NONBLOCK: should the path have become a FIFO since the stat, opening does not block.
  Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY));
  if (fd.get() < 0) throw InputError("cannot open " + name + ": " + Errno());
  if (::fstat(fd.get(), &st) != 0 || !S_ISREG(st.st_mode))
    throw InputError("cannot open " + name + ": it is " + KindOf(st.st_mode) + ", expected a regular file");
  if (static_cast<unsigned long long>(st.st_size) > max_bytes)
    throw InputError(name + ": the file has " + std::to_string(st.st_size) + " bytes, more than the limit of " +
                     std::to_string(max_bytes) + " bytes");
  std::string out;
  out.reserve(static_cast<std::size_t>(st.st_size));
  char buf[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd.get(), buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError("cannot read " + name + ": " + Errno());
    }
    if (n == 0) break;
    if (out.size() + static_cast<std::size_t>(n) > max_bytes)
      throw InputError(name + ": the file is longer than the limit of " + std::to_string(max_bytes) + " bytes");
    out.append(buf, static_cast<std::size_t>(n));
  }
  return out;
}

void WriteFileAtomic(const std::string& path, const std::string& contents, const std::string& what) {
  const std::string name = what + " '" + path + "'";
  if (path.empty()) throw InputError(what + ": the file name is empty");
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw InputError("cannot write " + name + ": it is a directory");
    if (!S_ISREG(st.st_mode)) {
      // A device or FIFO (e.g. /dev/stdout, /dev/full): no rename possible, write through.
      Fd fd(::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY));
      if (fd.get() < 0) throw InputError("cannot write " + name + ": " + Errno());
      if (!WriteAll(fd.get(), contents.data(), contents.size()))
        throw InputError("writing " + name + " failed: " + Errno());
      if (::close(fd.release()) != 0) throw InputError("writing " + name + " failed: " + Errno());
      return;
    }
  }
  const std::filesystem::path target(path);
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : std::filesystem::path(".");
  std::random_device rd;
  // .<name>.tmp<pid>_<random> beside the target, so that the rename stays in one file system.
  std::string tmp_name = ".";
  tmp_name += target.filename().string();
  tmp_name += ".tmp";
  tmp_name += std::to_string(::getpid());
  tmp_name += '_';
  tmp_name += std::to_string(rd());
  const std::string tmp = (dir / tmp_name).string();
  Fd fd(::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644));
  if (fd.get() < 0) throw InputError("cannot write " + name + ": " + Errno());
  auto fail = [&](const std::string& message) {
    const int saved = errno;
    ::unlink(tmp.c_str());
    errno = saved;
    throw InputError(message + ": " + Errno());
  };
  if (!WriteAll(fd.get(), contents.data(), contents.size())) fail("writing " + name + " failed");
  if (::fsync(fd.get()) != 0 && errno != EINVAL && errno != EROFS) fail("writing " + name + " failed");
  if (::close(fd.release()) != 0) fail("writing " + name + " failed");
  // Keep the permissions of a file that is replaced.
  if (::stat(path.c_str(), &st) == 0) ::chmod(tmp.c_str(), st.st_mode & 07777);
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail("cannot write " + name);
}

}  // namespace motif
