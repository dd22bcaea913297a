#include "deformd/planner/library/library_file.h"

#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>
#include <vector>

namespace deformd::planner {
namespace {

std::string SystemError(const std::string& what, const std::string& path) {
  return what + " '" + path + "': " + std::strerror(errno);
}

std::string FolderOf(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

// Closes a descriptor on every exit path.
class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) : fd_(fd) {}
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  int get() const { return fd_; }
  // Closes now and reports whether close succeeded (it can report a deferred write error).
  bool Close() {
    const int fd = fd_;
    fd_ = -1;
    return ::close(fd) == 0;
  }

 private:
  int fd_;
};

// Removes the temporary files that earlier writes of `name` left in `folder` when their process
// died before the rename (a write that fails removes its own). Only files older than
// kStaleTempSeconds: a younger one may belong to a write still in progress. Best effort: a file
// that cannot be removed stays.
constexpr double kStaleTempSeconds = 60.0;

int RemoveStaleTemporaries(const std::string& folder, const std::string& name,
                           const std::string& own, double min_age_s = kStaleTempSeconds) {
  const std::string prefix = "." + name + ".tmp-";
  DIR* dir = ::opendir(folder.c_str());
  if (dir == nullptr) return 0;
  int removed = 0;
  const std::time_t now = std::time(nullptr);
  while (const dirent* entry = ::readdir(dir)) {
    const std::string file = entry->d_name;
    // mkstemp's suffix is six characters.
    if (file.size() != prefix.size() + 6 || file.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string full = folder + "/" + file;
    struct stat info {};
    if (full == own || ::lstat(full.c_str(), &info) != 0 || !S_ISREG(info.st_mode)) continue;
    if (std::difftime(now, info.st_mtime) >= min_age_s && ::unlink(full.c_str()) == 0) ++removed;
  }
  ::closedir(dir);
  return removed;
}

}  // namespace

void WriteFileAtomically(const std::string& path, std::string_view bytes, WriteFault fault) {
  if (path.empty()) throw std::runtime_error("cannot write a file with an empty path");
  const std::string folder = FolderOf(path);
  const std::string name = path.substr(path.find_last_of('/') + 1);
  if (name.empty()) throw std::runtime_error("cannot write '" + path + "': it names a folder");
  std::string temp_template = folder + "/." + name + ".tmp-XXXXXX";
  std::vector<char> temp_name(temp_template.begin(), temp_template.end());
  temp_name.push_back('\0');
  FileDescriptor fd(::mkstemp(temp_name.data()));
  if (fd.get() < 0)
    throw std::runtime_error(SystemError("cannot create a temporary file in", folder));
  const std::string temp(temp_name.data());
  auto fail = [&temp](const std::string& message) {
    ::unlink(temp.c_str());
    throw std::runtime_error(message);
  };
  ::fchmod(fd.get(), 0644);
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd.get(), bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(SystemError("cannot write", temp));
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd.get()) != 0) fail(SystemError("cannot flush", temp));
  if (!fd.Close()) fail(SystemError("cannot close", temp));
  if (fault == WriteFault::kStopBeforeRename) return;
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    fail(SystemError("cannot rename " + temp + " to", path));
  }
  RemoveStaleTemporaries(folder, name, temp);
  FileDescriptor dir(::open(folder.c_str(), O_RDONLY | O_DIRECTORY));
  if (dir.get() < 0 || ::fsync(dir.get()) != 0) {
    throw std::runtime_error(SystemError("wrote the file but cannot flush its folder", folder));
  }
}

int RemoveTemporaryFiles(const std::string& path) {
  if (path.empty()) return 0;
  const std::string name = path.substr(path.find_last_of('/') + 1);
  if (name.empty()) return 0;
  return RemoveStaleTemporaries(FolderOf(path), name, std::string(), -1e18);
}

std::string ReadWholeFile(const std::string& path) {
  FileDescriptor fd(::open(path.c_str(), O_RDONLY));
  if (fd.get() < 0) throw std::runtime_error(SystemError("cannot open", path));
  struct stat info {};
  if (::fstat(fd.get(), &info) != 0) throw std::runtime_error(SystemError("cannot read", path));
  if (S_ISDIR(info.st_mode)) throw std::runtime_error("cannot read '" + path + "': it is a folder");
  std::string bytes;
  bytes.reserve(static_cast<std::size_t>(info.st_size));
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd.get(), buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(SystemError("cannot read", path));
    }
    if (n == 0) break;
    bytes.append(buffer, static_cast<std::size_t>(n));
  }
  return bytes;
}

}  // namespace deformd::planner
