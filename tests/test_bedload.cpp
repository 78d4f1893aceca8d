// The periodic bedload cell (calib/bedload.hpp), on a small cell of the seed's grains (1.4 mm,
// 3223 kg/m^3, slickwater, aperture 6 mm): no transport well below the threshold, a flux that rises
// with the drive above it, the bank height the ROM sees, and a resumed run equal to the
// uninterrupted one.
#include "propdune/calib/bedload.hpp"
#include "propdune/io/case_file.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "test_helpers.hpp"

using namespace propdune;

namespace {

/// A cell of 12 x 4.3 grains in plan, a 3-grain bed and a 4-grain gap (about 200 grains).
Case small_cell(double flow_rate, const std::string& extra = {}, double settle = 0.15, double spin_up = 0.1) {
  const std::string toml = fmt::format(R"(
[slot]
length = "0.25 m"
height = "0.05 m"
aperture = "6 mm"
well = "vertical"
{}[dem]
young_modulus = "5e6 Pa"
vtk = false
threads = 1
{}
[bedload]
length = "16.8 mm"
bed_depth = "4.2 mm"
gap = "5.6 mm"
flow_rate = "{} m2/s"
settle_time = "{} s"
spin_up = "{} s"
duration = "0.2 s"
batches = 5
)",
                                       testing::seed_slurry_toml(), extra, flow_rate, settle, spin_up);
  return io::read_case_string(toml, "bedload.toml", io::CaseUse::dem);
}

double flux_scale(const calib::BedloadResult& r) {
  return std::sqrt((r.density_ratio - 1) * 9.81 * std::pow(r.grain_diameter, 3));
}

} // namespace

TEST_CASE("bedload cell: no transport well below the threshold, a flux rising with the drive above it",
          "[calib][bedload]") {
  // 1e-3 m^2/s over the 4-grain gap: U ~ 0.2 m/s, Re on D_h ~ 1100, laminar; the bed shear is about a
  // tenth of the threshold. 4e-3 and 6e-3: turbulent, theta well above any threshold.
  // The quiet run settles longer: the flow's start shakes a loose bed for ~0.15 s.
  const auto quiet = calib::run_bedload(small_cell(1e-3, {}, 0.3, 0.2));
  const auto lo = calib::run_bedload(small_cell(4e-3));
  const auto hi = calib::run_bedload(small_cell(6e-3));
  INFO("q* = " << quiet.flux_star << ", " << lo.flux_star << ", " << hi.flux_star << "; theta = " << quiet.shields
               << ", " << lo.shields << ", " << hi.shields);
  CHECK(quiet.shields < 0.03);
  // At rest: the flux of the second half of the window (after the start-up's last settling) is
  // below 1e-5 of the transport scale sqrt(R g d^3), five decades under the transporting runs.
  CHECK(std::abs(quiet.flux_second_half) < 1e-5 * flux_scale(quiet));
  CHECK(lo.flux_star > 0.5);
  CHECK(hi.flux > lo.flux + 3 * (hi.flux_stderr + lo.flux_stderr));
  // The mean flux is steady over the window (its two halves agree within 10 %).
  CHECK(hi.flux_first_half == Approx(hi.flux_second_half).epsilon(0.1));
  // The ROM's bank height of the cell: the grains' volume over the plan area and the packing.
  CHECK(quiet.packed_gap == Approx(quiet.height - quiet.packed_height));
  CHECK(quiet.packed_height > 4.2e-3);
  CHECK(quiet.packed_height < quiet.height);
  // The profiles integrate to the flux: int phi v_x dz = q_s (the same grains, the same samples).
  double q = 0;
  for (double f : hi.profiles.flux_density) q += f * (hi.height / static_cast<double>(hi.profiles.z.size()));
  CHECK(q == Approx(hi.flux).epsilon(1e-6));
}

TEST_CASE("bedload cell: a killed run resumes to the uninterrupted run's result", "[calib][bedload]") {
  const Case c = small_cell(4e-3, "checkpoint_interval = \"0.1 s\"\noutput_interval = \"0.05 s\"");
  testing::ScratchDir whole("bedload-whole"), killed("bedload-killed");
  calib::ExperimentOptions a;
  a.out_dir = whole.path;
  const auto ref = calib::run_bedload(c, a);
  calib::ExperimentOptions b;
  b.out_dir = killed.path;
  int written = 0;
  b.after_checkpoint = [&](double) {
    if (++written == 3) throw std::runtime_error("killed"); // at t = 0.3 s: in the averaging window, after the settling and spin-up
  };
  CHECK_THROWS_WITH(calib::run_bedload(c, b), "killed");
  b.after_checkpoint = {};
  b.resume = true;
  const auto res = calib::run_bedload(c, b);
  CHECK(res.flux == ref.flux);
  CHECK(res.flux_stderr == ref.flux_stderr);
  CHECK(res.bed_shear == ref.bed_shear);
  CHECK(res.steps == ref.steps);
  CHECK(std::filesystem::exists(killed.path / "bedload_summary.json"));
  CHECK(!std::filesystem::exists(killed.path / "checkpoint.bin"));
}
