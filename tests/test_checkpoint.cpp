// Checkpoints that are not trusted (issue 9, items 6 and 7): a damaged or foreign checkpoint is
// refused by name (truncated, one byte flipped, another case, a corrupt state behind a valid
// checksum) and never reaches the kernels; a killed experiment resumes to outputs byte for byte
// those of the uninterrupted run; the checkpoint fuzzer's seeds load and its regressions are
// refused.
#include "propdune/calib/experiments.hpp"
#include "propdune/core/error.hpp"
#include "propdune/dem/system.hpp"
#include "propdune/io/case_file.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <unistd.h>

#include "test_helpers.hpp"

// The fuzz target's system, record and replay (its entry points left out).
#define PROPDUNE_FUZZ_NO_ENTRY_POINTS
#include "../fuzz/fuzz_checkpoint.cpp"

using namespace propdune;
using Catch::Contains;
namespace fs = std::filesystem;
namespace fc = propdune::fuzz_checkpoint;

namespace {

fs::path scratch(const std::string& name) {
  return fs::temp_directory_path() / fmt::format("propdune-test-ck-{}-{}", ::getpid(), name);
}

std::string slurp(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const fs::path& f, const std::string& bytes) {
  std::ofstream out(f, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

/// A real checkpoint of the fuzz target's system after some steps (list, springs, wall springs).
std::string stepped_image(const fs::path& file) {
  dem::System s = fc::make_system();
  s.run(60);
  s.write_checkpoint(file, "{\"user\":1}", fc::record());
  return slurp(file);
}

/// The message of the InputError that reading `bytes` gives (fails the test when it loads).
std::string refusal(const std::string& bytes, const fs::path& file) {
  spit(file, bytes);
  dem::System s = fc::make_system();
  return propdune::testing::error_message<InputError>([&] { (void)s.read_checkpoint(file, fc::record()); });
}

} // namespace

TEST_CASE("checkpoint: a restart from the new format continues exactly", "[checkpoint]") {
  const auto file = scratch("exact.bin");
  dem::System straight = fc::make_system();
  straight.run(120);
  dem::System first = fc::make_system();
  first.run(60);
  first.write_checkpoint(file, "blob", fc::record());
  dem::System second = fc::make_system();
  CHECK(second.read_checkpoint(file, fc::record()) == "blob");
  second.run(60);
  REQUIRE(second.particles().size() == straight.particles().size());
  CHECK(second.time() == straight.time());
  for (std::size_t i = 0; i < straight.particles().size(); ++i) {
    CHECK(second.particles().x[i] == straight.particles().x[i]); // bit for bit
    CHECK(second.particles().w[i] == straight.particles().w[i]);
  }
  CHECK(second.walls()[2].offset == straight.walls()[2].offset); // the load-controlled lid
  fs::remove(file);
}

TEST_CASE("checkpoint: a truncated file with a valid magic is refused by name", "[checkpoint]") {
  const auto file = scratch("truncated.bin");
  const std::string image = stepped_image(file);
  REQUIRE(image.size() > 1000);
  for (std::size_t keep : {std::size_t{8}, std::size_t{20}, std::size_t{24}, std::size_t{100}, image.size() / 2,
                           image.size() - 1}) {
    INFO("kept " << keep << " of " << image.size() << " bytes");
    const std::string msg = refusal(image.substr(0, keep), file);
    CHECK_THAT(msg, Contains(file.string()));
    CHECK_THAT(msg, Contains("truncated"));
    // Sealed (size and checksum rewritten to match what is left): the state itself is short.
    std::string sealed = image.substr(0, keep);
    dem::seal_checkpoint_image(sealed);
    if (sealed.size() >= dem::kCheckpointHeaderBytes) {
      const std::string msg2 = refusal(sealed, file);
      CHECK_THAT(msg2, Contains(file.string()));
      CHECK_THAT(msg2, Contains("not a usable DEM checkpoint"));
    }
  }
  // Bytes appended are refused as well; an old format by its version.
  CHECK_THAT(refusal(image + "x", file), Contains("past the end"));
  std::string old = image;
  old[7] = '2';
  CHECK_THAT(refusal(old, file), Contains("format '2'"));
  CHECK_THAT(refusal("PDDEMCK1 but nothing else", file), Contains("format '1'"));
  CHECK_THAT(refusal("not a checkpoint at all", file), Contains("wrong magic"));
  fs::remove(file);
}

TEST_CASE("checkpoint: one flipped byte is refused by the checksum", "[checkpoint]") {
  const auto file = scratch("flipped.bin");
  const std::string image = stepped_image(file);
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 40; ++trial) {
    std::string bad = image;
    const std::size_t at = dem::kCheckpointHeaderBytes + rng() % (image.size() - dem::kCheckpointHeaderBytes);
    bad[at] = static_cast<char>(bad[at] ^ (1 << (rng() % 8)));
    INFO("byte " << at);
    const std::string msg = refusal(bad, file);
    CHECK_THAT(msg, Contains(file.string()));
    CHECK_THAT(msg, Contains("checksum mismatch"));
  }
  // A flip in the stored checksum itself, and in the stored size.
  std::string bad = image;
  bad[16] = static_cast<char>(bad[16] ^ 1);
  CHECK_THAT(refusal(bad, file), Contains("checksum mismatch"));
  bad = image;
  bad[8] = static_cast<char>(bad[8] ^ 4);
  CHECK_THAT(refusal(bad, file), Contains(file.string()));
  fs::remove(file);
}

TEST_CASE("checkpoint: a checkpoint of another case is refused naming the key", "[checkpoint]") {
  const auto file = scratch("case.bin");
  (void)stepped_image(file);
  dem::System s = fc::make_system();
  auto other = fc::record();
  other[0].second = "0.6";
  const std::string msg =
      propdune::testing::error_message<InputError>([&] { (void)s.read_checkpoint(file, other); });
  CHECK_THAT(msg, Contains(file.string()));
  CHECK_THAT(msg, Contains("resume refused: contacts.pp_static_friction was 0.5 in the checkpoint, is 0.6 now"));
  other = fc::record();
  other.emplace_back("dem.young_modulus", "5e6");
  CHECK_THAT(propdune::testing::error_message<InputError>([&] { (void)s.read_checkpoint(file, other); }),
             Contains("dem.young_modulus was not set in the checkpoint, is 5e6 now"));
  other = fc::record();
  other.pop_back();
  CHECK_THAT(propdune::testing::error_message<InputError>([&] { (void)s.read_checkpoint(file, other); }),
             Contains("dem.skin was 0.25 in the checkpoint, is not set now"));
  // A refused file leaves the system as it was: it still runs from its own start.
  CHECK(s.time() == 0);
  s.run(5);
  // Another system (one wall fewer) is refused too, even with the right record.
  dem::System t(s.settings(), s.materials());
  CHECK_THAT(propdune::testing::error_message<InputError>([&] { (void)t.read_checkpoint(file, fc::record()); }),
             Contains("walls in the checkpoint"));
  fs::remove(file);
}

TEST_CASE("checkpoint: every word of a sealed checkpoint overwritten is refused or runs, never crashes",
          "[checkpoint]") {
  // Behind a valid checksum (sealed), each 4-byte word in turn set to a value that breaks indices
  // and counts (-1, a huge int, a NaN half, zero, a large offset; one per word, in turn): the
  // reader refuses it by name or the state is sound enough for a step (which may stop with a
  // SolverError). Under the sanitizers of .ci/run any invalid access would fail here.
  const auto file = scratch("words.bin");
  for (const char* which : {"stepped", "stale"}) {
    dem::System s = fc::make_system();
    s.run(60);
    if (std::string(which) == "stale") s.add_particle(dem::Vec3(0, 0, 0.0045), dem::Vec3::Zero(), 0.35e-3, 0);
    s.write_checkpoint(file, "{}", fc::record());
    const std::string image = slurp(file);
    int refused = 0, ran = 0;
    constexpr std::uint32_t values[] = {0xffffffffu, 0x7fffffffu, 0x7ff80000u, 0u, 0x00100000u};
    for (std::size_t at = dem::kCheckpointHeaderBytes, n = 0; at + 4 <= image.size(); at += 4, ++n)
      for (const std::uint32_t v : {values[n % 5], values[(n + 2) % 5]}) {
        std::string bad = image;
        std::memcpy(bad.data() + at, &v, 4);
        if (bad == image) continue;
        dem::seal_checkpoint_image(bad);
        INFO(which << ": word at " << at << " set to " << v);
        const auto outcome = fc::replay(bad);
        (outcome == fc::Outcome::refused ? refused : ran) += 1;
      }
    INFO(which << ": " << refused << " refused, " << ran << " ran");
    CHECK(refused > 1000);
    CHECK(ran > 0); // (a changed velocity or spring is a sound state)
  }
  fs::remove(fc::scratch_file());
  fs::remove(file);
}

TEST_CASE("checkpoint: the fuzzer's seeds load, its regressions are refused", "[checkpoint][fuzz]") {
  const fs::path fuzz = fs::path(PROPDUNE_TEST_DATA) / ".." / ".." / "fuzz";
  int seeds = 0, regressions = 0;
  for (const auto& e : fs::directory_iterator(fuzz / "corpus" / "fuzz_checkpoint")) {
    INFO("seed " << e.path().string() << ": regenerate the seeds with PROPDUNE_FUZZ_WRITE_SEEDS (fuzz_checkpoint.cpp) "
                    "when the format changes");
    CHECK(fc::replay(slurp(e.path())) == fc::Outcome::stepped);
    ++seeds;
  }
  CHECK(seeds >= 3);
  const fs::path reg = fuzz / "regressions" / "fuzz_checkpoint";
  if (fs::exists(reg))
    for (const auto& e : fs::directory_iterator(reg)) {
      if (e.path().filename().string().starts_with(".") || e.path().extension() == ".md") continue;
      INFO("regression " << e.path().string());
      std::string bytes = slurp(e.path());
      CHECK(fc::replay(bytes) == fc::Outcome::refused);
      dem::seal_checkpoint_image(bytes); // the fuzzer tries each input sealed as well
      CHECK(fc::replay(bytes) == fc::Outcome::refused);
      ++regressions;
    }
  WARN(regressions << " fuzzer regression files replayed");
  fs::remove(fc::scratch_file());
}

// ---------------------------------------------------------------------------------------------
// Experiments: resume after a kill, bit for bit

namespace {

Case dem_case(const std::string& extra, const std::string& dem_extra = "") {
  std::string toml = R"(
[proppant]
density = "3223 kg/m3"
diameter = "0.72 mm"
[dem]
young_modulus = "5e6 Pa"
vtk = true
)" + dem_extra + extra;
  return io::read_case_string(toml, "experiment.toml", io::CaseUse::dem);
}

/// Every file of a folder (relative path -> bytes), the checkpoint and lock left out.
std::map<std::string, std::string> folder_files(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), dir).string();
    if (rel == "checkpoint.bin" || rel.find(".propdune") != std::string::npos) continue;
    out[rel] = slurp(e.path());
  }
  return out;
}

struct Killed : std::runtime_error {
  Killed() : std::runtime_error("killed") {}
};

/// Runs `run` three times: straight through into a/, and into b/ killed (after its second
/// checkpoint, or from the progress callback between checkpoints) then resumed; compares the
/// folders byte for byte.
template <class Run> void check_resume(const std::string& name, const Case& c, Run run, bool mid_interval) {
  const fs::path dir = scratch("resume-" + name);
  fs::remove_all(dir);
  calib::ExperimentOptions a;
  a.out_dir = dir / "a";
  run(c, a);
  calib::ExperimentOptions b;
  b.out_dir = dir / "b";
  int checkpoints = 0;
  double t_kill = -1;
  if (mid_interval) {
    b.after_checkpoint = [&](double t) {
      if (++checkpoints == 2) t_kill = t;
    };
    b.progress = [&](double t, double, const std::string&) {
      if (t_kill >= 0 && t > t_kill) throw Killed(); // the first output after the second checkpoint
    };
  } else {
    b.after_checkpoint = [&](double) {
      if (++checkpoints == 2) throw Killed();
    };
  }
  CHECK_THROWS_AS(run(c, b), Killed);
  REQUIRE(fs::exists(b.out_dir / "checkpoint.bin"));
  CHECK_FALSE(fs::exists(b.out_dir / (name + "_summary.json"))); // the set reads as unfinished
  calib::ExperimentOptions r;
  r.out_dir = b.out_dir;
  r.resume = true;
  run(c, r);
  CHECK_FALSE(fs::exists(b.out_dir / "checkpoint.bin"));
  const auto fa = folder_files(a.out_dir), fb = folder_files(b.out_dir);
  std::vector<std::string> names_a, names_b;
  for (const auto& [k, v] : fa) names_a.push_back(k);
  for (const auto& [k, v] : fb) names_b.push_back(k);
  CHECK(names_a == names_b); // the same frames
  CHECK(fa.size() > 10);
  for (const auto& [k, v] : fa) {
    INFO(name << ": " << k);
    if (k.ends_with("_summary.json") && name == "repose") continue; // holds the wall time
    CHECK((fb.count(k) && fb.at(k) == v)); // byte for byte
  }
  CHECK(fa.at(name + "_series.csv") == fb.at(name + "_series.csv"));
  fs::remove_all(dir);
}

} // namespace

TEST_CASE("checkpoint: a killed experiment resumes to the outputs of the uninterrupted run", "[checkpoint][calib]") {
  const Case tilt = dem_case("[contacts]\npw_static_friction = 0.3\n[tilt]\nstart_angle = \"14 deg\"\n"
                             "end_angle = \"20 deg\"\nramp_time = \"0.3 s\"\n");
  const Case roll = dem_case("[roll]\nplate_speed = 0.1\nduration = \"0.06 s\"\n");
  for (bool mid : {false, true}) {
    INFO((mid ? "killed between checkpoints" : "killed at a checkpoint"));
    check_resume("tilt", tilt, [](const Case& c, const calib::ExperimentOptions& o) { calib::run_tilt(c, o); }, mid);
    check_resume("roll", roll, [](const Case& c, const calib::ExperimentOptions& o) { calib::run_roll(c, o); }, mid);
  }
  const Case repose = dem_case("[contacts]\nmedium = \"air\"\n[repose]\ncolumn_height = \"3 mm\"\ncolumn_width = "
                               "\"3 mm\"\ncell_depth = \"2.5 mm\"\ncell_length = \"10 mm\"\nsettle_time = \"0.01 s\"\n"
                               "max_time = \"0.03 s\"\n");
  check_resume("repose", repose, [](const Case& c, const calib::ExperimentOptions& o) { calib::run_repose(c, o); },
               true);
}

TEST_CASE("checkpoint: an experiment resumed with another mu_s is refused naming the key", "[checkpoint][calib]") {
  const fs::path dir = scratch("resume-case");
  fs::remove_all(dir);
  const std::string tilt = "[tilt]\nstart_angle = \"14 deg\"\nend_angle = \"20 deg\"\nramp_time = \"0.3 s\"\n";
  const Case c = dem_case("[contacts]\npw_static_friction = 0.3\n" + tilt);
  calib::ExperimentOptions o;
  o.out_dir = dir;
  o.after_checkpoint = [](double) { throw Killed(); };
  CHECK_THROWS_AS(calib::run_tilt(c, o), Killed);
  o.after_checkpoint = {};
  o.resume = true;
  const Case changed = dem_case("[contacts]\npw_static_friction = 0.25\n" + tilt);
  const std::string msg = propdune::testing::error_message<InputError>([&] { calib::run_tilt(changed, o); });
  CHECK_THAT(msg, Contains((dir / "checkpoint.bin").string()));
  CHECK_THAT(msg, Contains("resume refused: contacts.pw_static_friction was 0.3 in the checkpoint, is 0.25 now"));
  // Keys a resume may change: the thread count; and the tables of the other experiments.
  const Case threads =
      dem_case("[contacts]\npw_static_friction = 0.3\n[roll]\nduration = \"0.2 s\"\n" + tilt, "threads = 3\n");
  CHECK_NOTHROW(calib::run_tilt(threads, o));
  fs::remove_all(dir);
}
