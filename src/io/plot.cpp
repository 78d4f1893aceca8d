// gnuplot renderer (see plot.hpp).
#include "propdune/io/plot.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include "propdune/io/files.hpp"

namespace propdune::io {

namespace fs = std::filesystem;

namespace {

/// The gnuplot executable on PATH, or "" (looked up here: no shell is asked).
std::string find_gnuplot() {
  const char* path = std::getenv("PATH");
  std::string_view rest = path ? path : "/usr/bin:/bin";
  while (true) {
    const auto colon = rest.find(':');
    const std::string_view dir = rest.substr(0, colon);
    if (!dir.empty()) {
      const std::string candidate = std::string(dir) + "/gnuplot";
      struct stat st {};
      if (::stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(candidate.c_str(), X_OK) == 0)
        return candidate;
    }
    if (colon == std::string_view::npos) return {};
    rest.remove_prefix(colon + 1);
  }
}

/// Whether the open file `fd` of `size` bytes ends in "</svg>" (and white space).
bool ends_with_svg_close(int fd, std::uint64_t size) {
  const std::uint64_t n = std::min<std::uint64_t>(size, 64);
  std::string tail(n, '\0');
  if (::pread(fd, tail.data(), n, static_cast<off_t>(size - n)) != static_cast<ssize_t>(n)) return false;
  while (!tail.empty() && std::isspace(static_cast<unsigned char>(tail.back()))) tail.pop_back();
  return tail.ends_with("</svg>");
}

} // namespace

std::vector<std::size_t> plotted_profiles(std::size_t n, std::size_t max_curves) {
  std::vector<std::size_t> k;
  if (n == 0) return k;
  if (n <= max_curves || max_curves < 2) {
    for (std::size_t i = 0; i < n; ++i) k.push_back(i);
    return k;
  }
  for (std::size_t j = 0; j < max_curves; ++j) {
    const std::size_t i = (j * (n - 1) + (max_curves - 1) / 2) / (max_curves - 1);
    if (k.empty() || i != k.back()) k.push_back(i);
  }
  return k;
}

std::string render_gnuplot(const fs::path& dir, const std::string& script, const std::string& output,
                           const std::vector<std::string>& labels) {
  const std::string exe = find_gnuplot();
  if (exe.empty())
    return fmt::format("gnuplot not found: the plot was not made (install gnuplot-nox); the data files and {} are "
                       "written",
                       script);
  // The output temporary is made here, exclusively: gnuplot's own open then truncates our file.
  const fs::path tmp = temporary_name(dir, output);
  ::close(create_exclusive(tmp));
  std::vector<std::string> args = {exe, "-c", script, tmp.filename().string()};
  args.insert(args.end(), labels.begin(), labels.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string cwd = dir.empty() ? std::string(".") : dir.string();
  const pid_t parent = ::getpid();

  const pid_t pid = ::fork();
  if (pid < 0) {
    ::unlink(tmp.c_str());
    return "cannot start gnuplot (fork failed): the plot was not made; the data files are written";
  }
  if (pid == 0) { // child: async-signal-safe calls only until exec
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127); // the parent died before prctl took effect
    const int null = ::open("/dev/null", O_RDWR);
    if (null >= 0) {
      ::dup2(null, 0);
      ::dup2(null, 1);
      ::dup2(null, 2);
    }
    if (::chdir(cwd.c_str()) != 0) ::_exit(126);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  struct stat st {};
  const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0 && ::stat(tmp.c_str(), &st) == 0 && st.st_size > 0;
  if (!ok) {
    ::unlink(tmp.c_str());
    return fmt::format("gnuplot failed on {}: the plot was not made; the data files are written", script);
  }
  // gnuplot exits 0 when its own writes fail (a full disk leaves the SVG cut in the middle of a
  // path): a plot is taken only whole, its closing tag the last thing in it.
  const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (output.ends_with(".svg") && !(fd >= 0 && ends_with_svg_close(fd, static_cast<std::uint64_t>(st.st_size)))) {
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    return fmt::format("gnuplot's {} is cut short (a full disk?): the plot was not made; the data files are written",
                       output);
  }
  sync_and_close(fd, tmp);
  commit_temporary(tmp, dir / output);
  return {};
}

} // namespace propdune::io
