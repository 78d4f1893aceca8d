// Safe file handling (see files.hpp). POSIX calls directly: the guarantees asked for (no link
// followed, exclusive creation, fsync of file and folder, advisory lock) are not in <filesystem>.
#include "propdune/io/files.hpp"

#include <cstdlib>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <random>

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include "propdune/core/error.hpp"

namespace propdune::io {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kTmpPrefix = ".propdune-tmp.";

[[noreturn]] void fail(const fs::path& path, std::string_view what, int err) {
  throw FileError(fmt::format("{}: {}: {}", printable(path.string()), what, std::strerror(err)));
}

fs::path folder_of(const fs::path& file) {
  const fs::path parent = file.parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

void sync_folder(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) fail(dir, "cannot open the folder to sync it", errno);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  // Some file systems (tmpfs on old kernels, network mounts) refuse fsync on a folder.
  if (rc != 0 && err != EINVAL && err != ENOTSUP) fail(dir, "cannot sync the folder", err);
}

} // namespace

fs::path temporary_name(const fs::path& dir, std::string_view target_name) {
  static std::atomic<unsigned long> counter{0};
  static const unsigned long salt = std::random_device{}();
  return dir / fmt::format("{}{}.{}.{}.{:x}", kTmpPrefix, target_name, ::getpid(), counter.fetch_add(1), salt);
}

int create_exclusive(const fs::path& tmp) {
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) fail(tmp, "cannot create the file", errno);
  return fd;
}

void sync_and_close(int fd, const fs::path& path) {
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    fail(path, "cannot write the file to disk", err);
  }
  if (::close(fd) != 0) fail(path, "cannot close the file", errno);
}

void commit_temporary(const fs::path& tmp, const fs::path& file) {
  if (::rename(tmp.c_str(), file.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail(file, "cannot move the new file into place", err);
  }
  sync_folder(folder_of(file));
}

void write_file_atomic(const fs::path& file, std::string_view bytes) {
  const fs::path tmp = temporary_name(folder_of(file), file.filename().string());
  // Errors name the target the user knows, not the temporary.
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) fail(file, "cannot create the file", errno);
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : EIO;
      ::close(fd);
      ::unlink(tmp.c_str());
      fail(file, "cannot write the file", err);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  try {
    sync_and_close(fd, file);
  } catch (...) {
    ::unlink(tmp.c_str());
    throw;
  }
  commit_temporary(tmp, file);
}

void remove_file(const fs::path& file) {
  if (::unlink(file.c_str()) != 0 && errno != ENOENT) fail(file, "cannot remove the file", errno);
}

namespace {

/// An open regular file (not a device, FIFO or folder) and its size; closed with the object.
struct RegularFile {
  int fd = -1;
  std::uint64_t size = 0;
  RegularFile(const fs::path& file, std::string_view what, Links links = Links::follow) {
    // O_NONBLOCK: opening a FIFO must not wait for a writer; the type is checked right after.
    // O_NOFOLLOW: a link as the last component fails the open itself (ELOOP).
    fd = ::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | (links == Links::refuse ? O_NOFOLLOW : 0));
    if (fd < 0) {
      const int err = errno;
      if (err == ELOOP && links == Links::refuse)
        throw InputError(fmt::format("{}: the {} is a symbolic link, where propdune writes only regular files",
                                     printable(file.string()), what));
      throw InputError(fmt::format("{}: cannot open the {}: {}", printable(file.string()), what, std::strerror(err)));
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
      ::close(fd);
      throw InputError(fmt::format("{}: the {} is not a regular file", printable(file.string()), what));
    }
    size = static_cast<std::uint64_t>(st.st_size);
  }
  ~RegularFile() { ::close(fd); }
  RegularFile(const RegularFile&) = delete;
  RegularFile& operator=(const RegularFile&) = delete;

  /// Up to `n` bytes from the start (fewer if the file shrank while reading).
  std::string read(std::size_t n) const {
    std::string data(n, '\0');
    std::size_t got = 0;
    while (got < n) {
      const ssize_t k = ::read(fd, data.data() + got, n - got);
      if (k < 0 && (errno == EINTR || errno == EAGAIN)) continue;
      if (k <= 0) break;
      got += static_cast<std::size_t>(k);
    }
    data.resize(got);
    return data;
  }
};

} // namespace

std::string read_regular_file(const fs::path& file, std::size_t max_bytes, std::string_view what, Links links) {
  const RegularFile f(file, what, links);
  if (f.size > max_bytes)
    throw InputError(fmt::format("{}: the {} has {} bytes: allowed up to {}", printable(file.string()), what, f.size,
                                 max_bytes));
  return f.read(static_cast<std::size_t>(f.size));
}

FileHead read_regular_file_head(const fs::path& file, std::size_t n, std::string_view what) {
  const RegularFile f(file, what);
  return {f.read(static_cast<std::size_t>(std::min<std::uint64_t>(n, f.size))), f.size};
}

std::size_t memory_cap_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return std::size_t{1} << 32; // unknown: 4 GiB
  return static_cast<std::size_t>(pages) / 2 * static_cast<std::size_t>(page);
}

OutputDir::OutputDir(fs::path dir, std::string_view option) : dir_(std::move(dir)) {
  const std::string name = printable(dir_.string());
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw FileError(fmt::format("{} {}: cannot create the folder: {}", option, name, ec.message()));
  if (!fs::is_directory(dir_, ec)) throw FileError(fmt::format("{} {}: not a folder", option, name));
  const fs::path lock = dir_ / ".propdune.lock";
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (lock_fd_ < 0)
    throw FileError(fmt::format("{} {}: the folder is not writable (cannot create its lock file): {}", option, name,
                                std::strerror(errno)));
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(lock_fd_);
    lock_fd_ = -1;
    if (err == EWOULDBLOCK)
      throw FileError(fmt::format("{} {}: another propdune run is writing to this folder: give another {} or wait "
                                  "for it to finish",
                                  option, name, option));
    throw FileError(fmt::format("{} {}: cannot lock the folder: {}", option, name, std::strerror(err)));
  }
  // Writable for real (a lock file may exist in a folder since made read-only): make and drop a
  // temporary. Then remove the temporaries of killed runs: the lock says none is being written.
  const fs::path probe = temporary_name(dir_, "probe");
  ::close(create_exclusive(probe));
  ::unlink(probe.c_str());
  if (DIR* d = ::opendir(dir_.c_str())) {
    while (const dirent* e = ::readdir(d))
      if (std::string_view(e->d_name).starts_with(kTmpPrefix)) ::unlinkat(::dirfd(d), e->d_name, 0);
    ::closedir(d);
  }
}

OutputDir::~OutputDir() {
  if (lock_fd_ >= 0) ::close(lock_fd_); // closing releases the flock
}

void OutputDir::begin_set(std::string_view marker) {
  marker_ = std::string(marker);
  remove_file(dir_ / marker_);
  sync_folder(dir_);
}

void OutputDir::commit(std::string_view bytes) {
  if (marker_.empty()) throw std::logic_error("OutputDir::commit without begin_set");
  write_file_atomic(dir_ / marker_, bytes);
}

void make_subfolder(const std::filesystem::path& dir) {
  // A link planted in place of the subfolder is removed, never written through (its target is
  // left alone), like a planted link in place of a file.
  std::error_code ec;
  if (fs::is_symlink(fs::symlink_status(dir, ec)) && ::unlink(dir.c_str()) != 0)
    fail(dir, "cannot remove the link in place of the folder", errno);
  make_folder(dir);
}

void make_folder(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw FileError(fmt::format("{}: cannot create the folder: {}", printable(dir.string()), ec.message()));
  if (!std::filesystem::is_directory(dir, ec))
    throw FileError(fmt::format("{}: cannot create the folder: a file of that name is in the way", printable(dir.string())));
}

std::filesystem::path bundled_data_dir(std::string_view folder, const char* env_var) {
  if (const char* env = std::getenv(env_var); env && *env) return env;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed = exe.parent_path().parent_path() / "share" / "propdune" / folder;
    if (std::filesystem::is_directory(installed, ec)) return installed;
  }
  return std::filesystem::path(PROPDUNE_SOURCE_DIR) / folder;
}

} // namespace propdune::io
