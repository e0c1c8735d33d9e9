#include "coteach/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

namespace coteach::io {
namespace {

namespace fs = std::filesystem;

std::runtime_error write_error(const fs::path& path, const std::string& what, int err) {
  return std::runtime_error("cannot write '" + path.string() + "': " + what + ": " +
                            std::strerror(err));
}

fs::path directory_of(const fs::path& path) {
  fs::path dir = path.parent_path();
  return dir.empty() ? fs::path(".") : dir;
}

// Unique within the process (counter) and across processes (pid); the leading dot keeps
// half-written files out of casual directory listings and globs like *.csv.
fs::path temp_path_for(const fs::path& path) {
  static std::atomic<unsigned long> counter{0};
  const unsigned long n = counter.fetch_add(1);
  return directory_of(path) /
         ("." + path.filename().string() + ".tmp." + std::to_string(static_cast<long>(::getpid())) +
          "." + std::to_string(n));
}

// Writes all of content to fd, retrying on EINTR; 0, or the errno of the failed write.
int write_all(int fd, std::string_view content) {
  const char* data = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    data += n;
    left -= static_cast<std::size_t>(n);
  }
  return 0;
}

// Creates the temporary file, writes and fsyncs it. Removes it and throws on failure.
void write_temp(const fs::path& target, const fs::path& temp, std::string_view content) {
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) throw write_error(target, "cannot create temporary file", errno);
  if (const int err = write_all(fd, content); err != 0) {
    ::close(fd);
    ::unlink(temp.c_str());
    throw write_error(target, "write failed", err);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    ::unlink(temp.c_str());
    throw write_error(target, "fsync failed", err);
  }
  // close() can report a deferred write error (e.g. on network file systems).
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(temp.c_str());
    throw write_error(target, "close failed", err);
  }
}

// Makes the new directory entry durable; a failure here does not undo the write, so it is
// ignored (some file systems do not support fsync on directories).
void sync_directory(const fs::path& path) {
  const int fd = ::open(directory_of(path).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// A character device (/dev/null, a terminal) or a FIFO is written to, never replaced: renaming a
// regular file over /dev/null would turn the device into a file. Returns false for any other
// target (including one that does not exist).
bool write_stream_target(const fs::path& path, std::string_view content) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !(S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode))) {
    return false;
  }
  // O_NONBLOCK: opening a FIFO nobody reads fails (ENXIO) instead of waiting forever.
  const int fd = ::open(path.c_str(), O_WRONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    throw write_error(path, err == ENXIO ? "no process is reading this FIFO" : "cannot open",
                      err);
  }
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags & ~O_NONBLOCK);
  if (const int err = write_all(fd, content); err != 0) {
    ::close(fd);
    throw write_error(path, "write failed", err);
  }
  if (::close(fd) != 0) throw write_error(path, "close failed", errno);
  return true;
}

}  // namespace

void write_file_atomic(const fs::path& path, std::string_view content) {
  if (write_stream_target(path, content)) return;
  const fs::path temp = temp_path_for(path);
  write_temp(path, temp, content);
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(temp.c_str());
    throw write_error(path, "cannot rename temporary file over it", err);
  }
  sync_directory(path);
}

void write_file_new(const fs::path& path, std::string_view content) {
  const fs::path temp = temp_path_for(path);
  write_temp(path, temp, content);
  int rc = ::link(temp.c_str(), path.c_str());
  int err = rc == 0 ? 0 : errno;
  if (rc != 0 && err != EEXIST) {
    // File systems without hard links: renameat2 with RENAME_NOREPLACE gives the same
    // no-overwrite guarantee.
    const int link_err = err;
    rc = ::renameat2(AT_FDCWD, temp.c_str(), AT_FDCWD, path.c_str(), RENAME_NOREPLACE);
    err = rc == 0 ? 0 : errno;
    // Not supported either: the link error is the one that explains the failure.
    if (rc != 0 && (err == EINVAL || err == ENOSYS)) err = link_err;
  }
  ::unlink(temp.c_str());  // after link: drops the extra name; after renameat2: already gone
  if (rc != 0) {
    if (err == EEXIST) {
      throw FileExistsError("cannot write '" + path.string() + "': file already exists");
    }
    throw write_error(path, "cannot create file", err);
  }
  sync_directory(path);
}

}  // namespace coteach::io
