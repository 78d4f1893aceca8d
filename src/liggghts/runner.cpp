// LIGGGHTS run as a child process on an exported deck (see runner.hpp). fork and exec rather than
// posix_spawn for one reason: the child asks the kernel for SIGTERM when its parent dies
// (PR_SET_PDEATHSIG), which posix_spawn cannot set; between fork and exec it makes only
// async-signal-safe calls (the program's path and argument vector are built before the fork).
#include "propdune/liggghts/runner.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <thread>

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include "propdune/core/error.hpp"
#include "propdune/io/files.hpp"

namespace propdune::liggghts {
namespace fs = std::filesystem;

namespace {

constexpr int max_ranks = 4096;
constexpr const char* screen_file = "liggghts.out";
constexpr auto poll_interval = std::chrono::milliseconds(200);
constexpr double progress_interval = 2.0; // s between progress calls
constexpr std::size_t error_tail_bytes = 600;

/// The first executable regular file `name` in PATH's absolute folders. Empty and relative entries
/// (the working folder, by POSIX, and folders below it) are skipped: the child runs in the run
/// folder, so a relative entry would find a program planted there.
std::optional<fs::path> find_on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string_view rest = path ? path : "/usr/local/bin:/usr/bin:/bin";
  while (!rest.empty()) {
    const auto colon = rest.find(':');
    const std::string_view folder = rest.substr(0, colon);
    rest = colon == std::string_view::npos ? std::string_view() : rest.substr(colon + 1);
    if (folder.empty() || folder.front() != '/') continue;
    const fs::path candidate = fs::path(folder) / name;
    struct stat st {};
    if (::stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(candidate.c_str(), X_OK) == 0)
      return candidate;
  }
  return std::nullopt;
}

/// The last `n` bytes of a text file (for an error message), or "" when it cannot be read.
std::string file_tail(const fs::path& file, std::size_t n) {
  std::ifstream in(file, std::ios::binary | std::ios::ate);
  if (!in) return {};
  const auto size = static_cast<std::size_t>(in.tellg());
  const std::size_t from = size > n ? size - n : 0;
  in.seekg(static_cast<std::streamoff>(from));
  std::string text(size - from, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (from > 0) text.erase(0, text.find('\n') + 1); // from a whole line
  std::string lines; // one line (the CLI prints an error on one): the file's lines joined by " | "
  std::size_t at = 0;
  while (at < text.size()) {
    const auto end = std::min(text.find('\n', at), text.size());
    if (end > at) lines += (lines.empty() ? "" : " | ") + printable(text.substr(at, end - at));
    at = end + 1;
  }
  return lines;
}

/// Remove what a run of an exported deck writes in `dir` (the dumps, the records of the tilt,
/// bounce and roll decks, the logs), links included (the link, never its target).
void clear_run_files(const fs::path& dir) {
  std::vector<fs::path> stale;
  std::error_code ec;
  for (const auto& d : fs::directory_iterator(dir, ec)) {
    const std::string name = d.path().filename().string();
    const bool dump = name.starts_with("dump.") && name.ends_with(".liggghts");
    if (dump || name == "log.liggghts" || name == "log.cite" || name == screen_file || name == tilt_track_file ||
        name == bounce_trajectory_file || name == roll_sensor_file)
      stale.push_back(d.path());
  }
  if (ec) throw FileError(fmt::format("{}: cannot list the run folder: {}", printable(dir.string()), ec.message()));
  for (const auto& p : stale) io::remove_file(p);
}

/// The step of the newest dump in `dir` (0 when none yet); a dump that cannot be listed counts as none.
long newest_dump_step(const fs::path& dir) {
  try {
    const auto files = dump_files(dir);
    if (files.empty()) return 0;
    const std::string name = files.back().filename().string(); // dump.<step>.liggghts
    return std::stol(name.substr(5, name.size() - 14));
  } catch (const std::exception&) {
    return 0;
  }
}

[[noreturn]] void child_fail(int report_fd) {
  const int err = errno;
  [[maybe_unused]] const auto n = ::write(report_fd, &err, sizeof err);
  ::_exit(127);
}

/// In the child, after fork: only async-signal-safe calls. On failure, errno to `report_fd`.
/// PR_SET_PDEATHSIG fires when the thread that forked ends: run_deck must be called from a
/// thread that outlives the run (the CLI's main thread).
[[noreturn]] void exec_child(const char* dir, const char* program, char* const argv[], pid_t parent, int report_fd) {
  // The death signal must not be ignored or blocked, whatever propdune inherited.
  ::signal(SIGTERM, SIG_DFL);
  ::signal(SIGINT, SIG_DFL);
  sigset_t none;
  ::sigemptyset(&none);
  ::sigprocmask(SIG_SETMASK, &none, nullptr);
  if (::prctl(PR_SET_PDEATHSIG, SIGTERM) != 0) child_fail(report_fd);
  if (::getppid() != parent) ::_exit(127); // the parent died before prctl took effect
  if (::chdir(dir) != 0) child_fail(report_fd);
  const int in = ::open("/dev/null", O_RDONLY);
  const int out = ::open(screen_file, O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW, 0644);
  if (in < 0 || out < 0) child_fail(report_fd);
  if (::dup2(in, 0) < 0 || ::dup2(out, 1) < 0 || ::dup2(out, 2) < 0) child_fail(report_fd);
  // With a standard stream closed in propdune, open returns 0, 1 or 2: that one is now in place.
  if (in > 2) ::close(in);
  if (out > 2) ::close(out);
  ::execv(program, argv);
  child_fail(report_fd);
}

/// The running child: on an exception out of run_deck (a progress callback's, a failed wait) it
/// is stopped and reaped, so no run writes on into a folder whose lock is released.
class ChildGuard {
public:
  explicit ChildGuard(pid_t pid) : pid_(pid) {}
  ChildGuard(const ChildGuard&) = delete;
  ChildGuard& operator=(const ChildGuard&) = delete;
  ~ChildGuard() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
  }
  void reaped() { pid_ = 0; }

private:
  pid_t pid_;
};

/// SIGCHLD at its default while a run lasts: an ignored SIGCHLD (inherited across exec from
/// whatever started propdune) makes the kernel reap the child, and waitpid could not report it.
class DefaultSigchld {
public:
  DefaultSigchld() {
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    ::sigemptyset(&dfl.sa_mask);
    ::sigaction(SIGCHLD, &dfl, &saved_);
  }
  DefaultSigchld(const DefaultSigchld&) = delete;
  DefaultSigchld& operator=(const DefaultSigchld&) = delete;
  ~DefaultSigchld() { ::sigaction(SIGCHLD, &saved_, nullptr); }

private:
  struct sigaction saved_ {};
};

} // namespace

std::vector<std::string> run_command(int ranks, const std::string& liggghts) {
  if (ranks < 1 || ranks > max_ranks)
    throw InputError(fmt::format("--ranks = {}: the LIGGGHTS ranks must be a whole number in [1, {}]", ranks, max_ranks));
  std::vector<std::string> words{liggghts, "-in", "in.liggghts"};
  if (ranks == 1) return words;
  std::vector<std::string> mpi{"mpirun"};
  if (::geteuid() == 0) mpi.emplace_back("--allow-run-as-root");
  mpi.insert(mpi.end(), {"-np", std::to_string(ranks)});
  mpi.insert(mpi.end(), words.begin(), words.end());
  return mpi;
}

std::vector<std::string> require_programs(int ranks) {
  const auto names = run_command(ranks);
  auto found = [](const std::string& name) {
    const auto at = find_on_path(name);
    if (!at)
      throw FileError(fmt::format("'{}' is not on PATH (its absolute folders): install it (Debian: apt-get install "
                                  "--no-install-recommends {}) or run with --engine propdune",
                                  name, name == "mpirun" ? "openmpi-bin" : "liggghts"));
    return at->string();
  };
  auto words = run_command(ranks, found("liggghts")); // mpirun is given liggghts' absolute path
  words.front() = found(names.front());
  return words;
}

double run_deck(const fs::path& dir, const RunOptions& options) {
  const auto words = require_programs(options.ranks);
  const fs::path program = words.front();
  const fs::path absolute_dir = fs::absolute(dir);
  clear_run_files(absolute_dir);
  std::vector<char*> argv;
  for (const auto& w : words) argv.push_back(const_cast<char*>(w.c_str()));
  argv.push_back(nullptr);

  const DefaultSigchld sigchld;
  std::array<int, 2> report{};
  if (::pipe2(report.data(), O_CLOEXEC) != 0)
    throw FileError(fmt::format("cannot start {}: pipe: {}", words.front(), std::strerror(errno)));
  const auto start = std::chrono::steady_clock::now();
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    ::close(report[0]);
    ::close(report[1]);
    throw FileError(fmt::format("cannot start {}: fork: {}", words.front(), std::strerror(err)));
  }
  if (pid == 0) {
    ::close(report[0]);
    exec_child(absolute_dir.c_str(), program.c_str(), argv.data(), parent, report[1]);
  }
  ChildGuard child(pid);
  ::close(report[1]);
  int child_errno = 0;
  ssize_t got = 0;
  do got = ::read(report[0], &child_errno, sizeof child_errno); // EOF: exec succeeded (the pipe closed on exec)
  while (got < 0 && errno == EINTR);
  ::close(report[0]);

  int status = 0;
  double last_progress = 0;
  for (;;) {
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) {
      child.reaped();
      break;
    }
    if (r < 0 && errno != EINTR)
      throw FileError(fmt::format("waiting for {}: {}", words.front(), std::strerror(errno)));
    std::this_thread::sleep_for(poll_interval);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (options.progress && wall - last_progress >= progress_interval) {
      last_progress = wall;
      options.progress(newest_dump_step(absolute_dir), options.deck_steps);
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (got == static_cast<ssize_t>(sizeof child_errno))
    throw FileError(fmt::format("cannot start {} in {}: {}", program.string(), printable(dir.string()),
                                std::strerror(child_errno)));
  const fs::path screen = dir / screen_file;
  const std::string command = fmt::format("{}", fmt::join(words, " "));
  if (WIFSIGNALED(status))
    throw SolverError(fmt::format("`{}` in {} was killed by signal {}; its output ({}) ends: {}", command,
                                  printable(dir.string()), WTERMSIG(status), printable(screen.string()),
                                  file_tail(screen, error_tail_bytes)));
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw SolverError(fmt::format("`{}` in {} failed (exit status {}); its output ({}) ends: {}", command,
                                  printable(dir.string()), WIFEXITED(status) ? WEXITSTATUS(status) : -1,
                                  printable(screen.string()), file_tail(screen, error_tail_bytes)));
  if (options.progress) options.progress(newest_dump_step(absolute_dir), options.deck_steps);
  return wall;
}

ReposeRun run_repose(const Case& c, const fs::path& dir, int ranks, const TimeProgress& progress) {
  const ExportedDeck deck = export_deck(c, Experiment::repose, dir);
  RunOptions o;
  o.ranks = ranks;
  o.deck_steps = deck.steps;
  if (progress)
    o.progress = [&progress, dt = deck.time_step](long step, long steps) {
      progress(static_cast<double>(step) * dt, static_cast<double>(steps) * dt, "liggghts");
    };
  const double wall = run_deck(dir, o);
  return {import_repose(c, dir), wall};
}

} // namespace propdune::liggghts
