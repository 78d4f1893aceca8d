// Dune metrics on synthetic profiles with known answers.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <nlohmann/json.hpp>

#include "propdune/core/dune_metrics.hpp"
#include "propdune/io/results.hpp"

using propdune::dune_metrics;

TEST_CASE("metrics of a trapezoidal bank with a scoured inlet", "[metrics]") {
  // h = 0.01 at the inlet rising at 20 deg to 0.04 at x_up, flat to x_down, falling at 30 deg.
  const double t20 = std::tan(20 * std::numbers::pi / 180), t30 = std::tan(30 * std::numbers::pi / 180);
  const double h0 = 0.01, hc = 0.04, x_up = (hc - h0) / t20, x_down = x_up + 0.05;
  const int N = 2000;
  const double L = 0.3, dx = L / N;
  std::vector<double> x(N), h(N);
  for (int i = 0; i < N; ++i) {
    x[i] = (i + 0.5) * dx;
    h[i] = x[i] < x_up ? h0 + t20 * x[i] : x[i] < x_down ? hc : std::max(hc - t30 * (x[i] - x_down), 0.0);
  }
  const auto m = dune_metrics(x, h, 0.05, 0.6, 0.006, 3000);
  CHECK(m.crest_height == Approx(hc));
  CHECK(m.crest_fraction == Approx(0.8));
  REQUIRE(m.build_angle_deg);
  REQUIRE(m.drawdown_angle_deg);
  CHECK(*m.build_angle_deg == Approx(20).margin(0.05));
  CHECK(*m.drawdown_angle_deg == Approx(30).margin(0.05));
  // Unfilled area: the triangle between the crest level and the build face.
  const double x_band = (0.99 * hc - h0) / t20; // plateau starts where h >= 0.99 h_c
  CHECK(m.crest_x_up == Approx(x_band).margin(dx));
  CHECK(m.unfilled_area == Approx(0.5 * (hc - h0) * x_up).epsilon(0.03));
  // Dune length: first to last point with h >= 0.1 h_c (from the inlet: h0 > 0.1 hc).
  CHECK(m.dune_length == Approx(x_down + 0.9 * hc / t30 - x[0]).margin(2 * dx));
  // Placed volume: phi_b W times the area under h.
  const double area = 0.5 * (h0 + hc) * x_up + hc * (x_down - x_up) + 0.5 * hc * hc / t30;
  CHECK(m.placed_volume == Approx(0.6 * 0.006 * area).epsilon(1e-3));
  CHECK(m.placed_mass == Approx(m.placed_volume * 3000));
}

TEST_CASE("metrics: an empty slot and an unresolved face", "[metrics]") {
  std::vector<double> x{0.05, 0.15, 0.25}, h0{0, 0, 0};
  const auto e = dune_metrics(x, h0, 0.05, 0.6, 0.006, 3000);
  CHECK(e.crest_height == 0);
  CHECK_FALSE(e.build_angle_deg);
  CHECK(e.placed_mass == 0);
  std::vector<double> h{0.01, 0.02, 0.03};
  const auto m = dune_metrics(x, h, 0.05, 0.6, 0.006, 3000);
  CHECK_FALSE(m.drawdown_angle_deg); // crest at the outlet: no downstream face
  CHECK_FALSE(m.build_angle_deg);    // 3 points, only one in the 20-80 % band
}

TEST_CASE("metrics: the summary's JSON reads back bit for bit, a missing angle as none", "[metrics][io]") {
  // compare --resume reads a finished run's metrics from its slot_summary.json (io::metrics_from_json).
  const int N = 400;
  std::vector<double> x(N), h(N);
  for (int i = 0; i < N; ++i) {
    x[i] = (i + 0.5) * 1e-3;
    h[i] = std::max(0.0, 0.03 - 0.4 * std::abs(x[i] - 0.15));
  }
  propdune::DuneMetrics m = dune_metrics(x, h, 0.05, 0.6, 0.006, 3223.0);
  REQUIRE(m.build_angle_deg.has_value());
  m.drawdown_angle_deg.reset();
  const auto text = propdune::io::metrics_json(m).dump(); // through text, as the file holds it
  const propdune::DuneMetrics r = propdune::io::metrics_from_json(nlohmann::json::parse(text));
  CHECK(r.crest_height == m.crest_height);
  CHECK(r.crest_fraction == m.crest_fraction);
  CHECK(r.crest_x_up == m.crest_x_up);
  CHECK(r.crest_x_down == m.crest_x_down);
  CHECK(r.build_angle_deg == m.build_angle_deg);
  CHECK(!r.drawdown_angle_deg.has_value());
  CHECK(r.unfilled_area == m.unfilled_area);
  CHECK(r.unfilled_fraction == m.unfilled_fraction);
  CHECK(r.dune_length == m.dune_length);
  CHECK(r.placed_volume == m.placed_volume);
  CHECK(r.placed_mass == m.placed_mass);
  auto j = propdune::io::metrics_json(m);
  j.erase("unfilled_area_m2");
  CHECK_THROWS(propdune::io::metrics_from_json(j));
}
