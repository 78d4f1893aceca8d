#pragma once
// Safe file handling for every result, checkpoint and input file of propdune.
//
// Results: a file is written to a fresh temporary in its folder (O_CREAT|O_EXCL|O_NOFOLLOW, so
// no planted link is ever opened), fsync'ed, renamed over the target (rename replaces a link, it
// does not follow it) and the folder is fsync'ed: a reader sees the old file or the new one,
// never a half-written one, even after a crash or a full disk.
// A result set (several files) is marked complete by a commit file written last
// (OutputDir::begin_set / commit); the marker is removed first, so a folder without it holds an
// unfinished set.
// Output folders are locked (flock) for the lifetime of an OutputDir: a second run on the same
// --out stops at once with a clear message instead of mixing files.
// Inputs: regular files only, with a size cap (no /dev/zero, no FIFO).
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace propdune::io {

/// Write `bytes` to `file` atomically (see above). Throws FileError naming the path and cause.
void write_file_atomic(const std::filesystem::path& file, std::string_view bytes);

/// Remove `file` if it exists (not following a link); FileError on failure other than "absent".
void remove_file(const std::filesystem::path& file);

/// A unique temporary name in `dir` for `target_name` (".propdune-tmp.<name>.<pid>.<n>.<rand>"):
/// two processes, or two threads, never share one.
std::filesystem::path temporary_name(const std::filesystem::path& dir, std::string_view target_name);
/// Create the temporary `tmp` exclusively (never through a link); returns the open descriptor.
int create_exclusive(const std::filesystem::path& tmp);
/// fsync `fd` then close it; FileError naming `path` on failure (the descriptor is closed).
void sync_and_close(int fd, const std::filesystem::path& path);
/// Rename `tmp` over `file` and fsync the folder; on failure removes `tmp` and throws FileError.
void commit_temporary(const std::filesystem::path& tmp, const std::filesystem::path& file);

/// `dir` and its parents created if missing; FileError naming the folder and the cause.
void make_folder(const std::filesystem::path& dir);
/// A subfolder the program names inside an output folder (vtk/, runs/<pair>/, rom/): a link
/// planted in its place is removed first, so nothing is written through it. (The --out folder
/// itself may be a link: that one is the user's choice, made with make_folder / OutputDir.)
void make_subfolder(const std::filesystem::path& dir);

/// A folder of the data propdune ships (`closures`, `validation`): the environment variable
/// `env_var` when set; installed, <prefix>/share/propdune/<folder> beside <prefix>/bin/propdune
/// (found from /proc/self/exe); an uninstalled build, the source tree's <folder>.
std::filesystem::path bundled_data_dir(std::string_view folder, const char* env_var);

/// Whether a reader follows a symbolic link as the file's last component: an input the user names
/// may be a link; a file a run wrote into its own output folder (read back by a resume) is never
/// one, so a link there is refused in the same open that reads it (no check-then-open race).
enum class Links { follow, refuse };
/// Read a whole input file: a regular file (not a device, FIFO or folder) of at most `max_bytes`.
/// `what` names it in errors ("case file", "closure set"); InputError on any refusal.
std::string read_regular_file(const std::filesystem::path& file, std::size_t max_bytes, std::string_view what,
                              Links links = Links::follow);
/// The first `n` bytes of a regular file (fewer when it is shorter) and its size in bytes: lets a
/// reader check a header's declared size against the file before reading the rest.
struct FileHead {
  std::string bytes;
  std::uint64_t size = 0;
};
FileHead read_regular_file_head(const std::filesystem::path& file, std::size_t n, std::string_view what);
/// Half the machine's physical memory: the most a reader may load of a file whose size it is told.
std::size_t memory_cap_bytes();

/// An output folder held by this process: created if needed, checked writable before any work,
/// locked against a second propdune run, stale temporaries of killed runs removed.
class OutputDir {
public:
  /// `option` names the command-line option in errors ("--out").
  explicit OutputDir(std::filesystem::path dir, std::string_view option = "--out");
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  const std::filesystem::path& path() const { return dir_; }
  std::filesystem::path operator/(std::string_view name) const { return dir_ / name; }

  /// Start a result set whose commit marker is `marker` (e.g. "summary.json"): the old marker is
  /// removed first, so until commit() the folder reads as unfinished.
  void begin_set(std::string_view marker);
  /// Write the marker last: the set is complete.
  void commit(std::string_view bytes);

private:
  std::filesystem::path dir_;
  std::string marker_;
  int lock_fd_ = -1;
};

} // namespace propdune::io
