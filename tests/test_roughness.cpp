// Rough wall profiles: properties of the generated profile (JRC recovered through Z2 at
// Tse & Cruden's 1.27 mm, zero mean, determinism, the spectral slope recovers H), the
// interpolation, and the input checks.
#include <catch2/catch.hpp>

#include "test_helpers.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <string>
#include <typeinfo>
#include <vector>

#include "propdune/core/error.hpp"
#include "propdune/dem/roughness.hpp"

using namespace propdune::dem;
using propdune::InputError;

namespace {

RoughProfileSpec spec_of(double jrc, std::uint64_t seed, double length = 0.25, double spacing = 0.5e-3,
                         double hurst = 0.8) {
  RoughProfileSpec s;
  s.jrc = jrc;
  s.seed = seed;
  s.length = length;
  s.spacing = spacing;
  s.hurst = hurst;
  return s;
}

/// The Hurst exponent from the periodogram of one period of the profile: a least-squares line
/// through log P(k) vs log k over the middle of the band, k in [kmin, kmax]; P ~ k^-(1+2H).
/// A direct DFT, independent of the generator's FFT.
double fitted_hurst(const RoughProfile& p, std::size_t kmin, std::size_t kmax) {
  const std::size_t M = p.height.size() - 1; // h[M] repeats h[0]
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t k = kmin; k <= kmax; ++k) {
    std::complex<double> X = 0;
    for (std::size_t j = 0; j < M; ++j)
      X += p.height[j] * std::polar(1.0, -2 * std::numbers::pi * static_cast<double>(k * j % M) / static_cast<double>(M));
    const double x = std::log(static_cast<double>(k)), y = std::log(std::norm(X));
    sx += x, sy += y, sxx += x * x, sxy += x * y, ++n;
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return (-slope - 1) / 2;
}

/// Z2 at interval `ds` computed here from its definition (Myers 1962) and Tse & Cruden's
/// correlation JRC = 32.2 + 32.47 log10(Z2), on points s_j = j ds of the profile, independently
/// of z2_of, jrc_from_z2 and RoughProfile::resampled.
double independent_jrc(const RoughProfile& p, double ds) {
  double sum = 0, prev = p.height_at(0.0);
  int n = 0;
  for (std::size_t j = 1; static_cast<double>(j) * ds <= p.length(); ++j, ++n) {
    const double h = p.height_at(static_cast<double>(j) * ds);
    sum += (h - prev) * (h - prev) / (ds * ds);
    prev = h;
  }
  return 32.2 + 32.47 * std::log10(std::sqrt(sum / n));
}

/// Z2 at the lag `lag` samples, over all offsets of the periodic profile: the rms slope of
/// secants lag x spacing long.
double z2_at_lag(const RoughProfile& p, std::size_t lag) {
  const std::size_t M = p.height.size() - 1;
  double sum = 0;
  for (std::size_t j = 0; j < M; ++j) {
    const double dh = p.height[(j + lag) % M] - p.height[j];
    sum += dh * dh;
  }
  const double ds = static_cast<double>(lag) * p.spacing;
  return std::sqrt(sum / static_cast<double>(M)) / ds;
}

using propdune::testing::error_message;

} // namespace

TEST_CASE("Tse & Cruden: JRC = 32.2 + 32.47 log10 Z2 and its inverse", "[roughness]") {
  CHECK(jrc_from_z2(1.0) == Approx(32.2));
  CHECK(jrc_from_z2(0.1) == Approx(32.2 - 32.47));
  CHECK(z2_from_jrc(10) == Approx(std::pow(10.0, -22.2 / 32.47)));
  CHECK(z2_from_jrc(10) == Approx(0.20715).epsilon(1e-4));
  for (const double jrc : {0.0, 2.0, 10.0, 20.0}) CHECK(jrc_from_z2(z2_from_jrc(jrc)) == Approx(jrc).margin(1e-12));
}

TEST_CASE("rough profile: Z2 falls with the interval as the spectrum says, so the JRC needs Tse & Cruden's",
          "[roughness]") {
  // Over all offsets of a periodic profile, the mean squared secant over l = n ds is fixed by the
  // power spectrum alone (the phases drop out): <(h(s + l) - h(s))^2> = sum_k 2 P_k (1 - cos(2 pi
  // k n / M)), P_k ~ k^-(1 + 2H) for modes 0 < k < M/2 (Fourier filtering, file header). So Z2 at
  // lag n, Z2(n) = sqrt(that) / l, is the same for every seed and falls with the interval roughly
  // as l^(H - 1), the self-affine scaling (exactly so for l << L, which 500 intervals do not
  // reach: the local slope over lags 2 .. 8 lies within 0.04 of H - 1 for H = 0.5, 0.8). That is
  // why the correlation is tied to its 0.05 in interval: at twice it a wall reads some 13 % less
  // Z2 at H = 0.8, two points of JRC.
  for (const double H : {0.3, 0.5, 0.8})
    for (const std::uint64_t seed : {1u, 2u, 77u}) {
      CAPTURE(H, seed);
      const RoughProfile p = rough_profile(spec_of(10, seed, 0.25, 0.5e-3, H));
      const std::size_t M = p.height.size() - 1;
      auto predicted = [&](std::size_t n) {
        double sum = 0;
        for (std::size_t k = 1; 2 * k < M; ++k)
          sum += 2 * std::pow(static_cast<double>(k), -(1 + 2 * H)) *
                 (1 - std::cos(2 * std::numbers::pi * static_cast<double>(k * n) / static_cast<double>(M)));
        return std::sqrt(sum) / static_cast<double>(n);
      };
      for (const std::size_t n : {2u, 4u, 8u, 16u, 32u})
        CHECK(z2_at_lag(p, n) / z2_at_lag(p, 1) == Approx(predicted(n) / predicted(1)).epsilon(1e-10));
      if (H >= 0.5) {
        const double slope = std::log(z2_at_lag(p, 8) / z2_at_lag(p, 2)) / std::log(4.0);
        CHECK(slope == Approx(H - 1).margin(0.04));
      }
    }
}

TEST_CASE("Z2 (Myers 1962): rms of the first difference over the spacing", "[roughness]") {
  std::vector<double> ramp;
  for (int i = 0; i <= 10; ++i) ramp.push_back(0.3 * 1e-3 * i);
  CHECK(z2_of(ramp, 1e-3) == Approx(0.3));
  const std::vector<double> zigzag{0, 1, 0, 1, 0};          // slopes +-1 / ds
  CHECK(z2_of(zigzag, 0.5) == Approx(2.0));
  const std::vector<double> steps{0, 0, 3, 3};              // one slope of 3 among three
  CHECK(z2_of(steps, 1.0) == Approx(std::sqrt(3.0)));
}

TEST_CASE("rough profile: the JRC through Z2 at 1.27 mm equals the target", "[roughness]") {
  for (const double jrc : {2.0, 5.0, 10.0, 15.0})
    for (const std::uint64_t seed : {1u, 2u, 3u, 2020u}) {
      INFO("JRC " << jrc << ", seed " << seed);
      const RoughProfile p = rough_profile(spec_of(jrc, seed));
      // Resample at 1.27 mm here, independently of RoughProfile::resampled.
      std::vector<double> y;
      for (std::size_t j = 0; static_cast<double>(j) * tse_cruden_interval <= p.length(); ++j)
        y.push_back(p.height_at(static_cast<double>(j) * tse_cruden_interval));
      CHECK(y.size() == 197); // floor(0.25 m / 1.27 mm) + 1
      CHECK(jrc_from_z2(z2_of(y, tse_cruden_interval)) == Approx(jrc).margin(1e-9));
      CHECK(independent_jrc(p, 0.05 * 0.0254) == Approx(jrc).margin(1e-9)); // 0.05 in
      // The seed sets the shape and the JRC only the amplitude (Z2 is proportional to it): the
      // same seed at JRC 12 is this profile times Z2(12) / Z2(jrc) = 10^((12 - jrc) / 32.47).
      const RoughProfile q = rough_profile(spec_of(12, seed));
      REQUIRE(q.height.size() == p.height.size());
      const double k = std::pow(10.0, (12 - jrc) / 32.47);
      double dev = 0;
      for (std::size_t i = 0; i < p.height.size(); ++i) dev = std::max(dev, std::abs(q.height[i] - k * p.height[i]));
      CHECK(dev < 1e-12 * q.rms_height());
      // Finer sampling sees steeper slopes (H < 1): Z2 at 0.5 mm exceeds Z2 at 1.27 mm.
      CHECK(p.z2() > p.z2_at(tse_cruden_interval));
    }
  // A spacing coarser than 1.27 mm: the piecewise-linear wall is what is matched.
  const RoughProfile coarse = rough_profile(spec_of(10, 7, 0.1, 2e-3));
  CHECK(independent_jrc(coarse, 0.05 * 0.0254) == Approx(10).margin(1e-9));
  // The ends of Barton's scale.
  CHECK(independent_jrc(rough_profile(spec_of(0, 1)), 0.05 * 0.0254) == Approx(0).margin(1e-9));
  CHECK(independent_jrc(rough_profile(spec_of(20, 1)), 0.05 * 0.0254) == Approx(20).margin(1e-9));
}

TEST_CASE("rough profile: grid, zero mean, periodic, derived rms height", "[roughness]") {
  const RoughProfile p = rough_profile(spec_of(10, 1));
  CHECK(p.height.size() == 501); // 0.25 m / 0.5 mm = 500 = 2^2 5^3 intervals
  CHECK(p.spacing == Approx(0.5e-3));
  CHECK(p.length() == Approx(0.25));
  CHECK(p.height.front() == p.height.back());
  const double rms = p.rms_height();
  CHECK(std::abs(p.mean_height()) < 1e-12 * rms);
  double arithmetic = 0;
  for (std::size_t i = 0; i + 1 < p.height.size(); ++i) arithmetic += p.height[i];
  CHECK(std::abs(arithmetic) / 500 < 1e-12 * rms);
  // A self-affine profile with Z2 ~ 0.2 over 0.25 m: millimetres of rms height.
  CHECK(rms > 1e-3);
  CHECK(rms < 5e-3);

  // Spacing rounded down to a fast FFT size: 0.25 / 0.7 mm = 357.1 -> 360 = 2^3 3^2 5 intervals.
  const RoughProfile q = rough_profile(spec_of(10, 1, 0.25, 0.7e-3));
  CHECK(q.height.size() == 361);
  CHECK(q.spacing == Approx(0.25 / 360));
  CHECK(q.spacing <= 0.7e-3);

  // A roll-off at 0.1 m keeps the rms height from growing with the length, at the same JRC.
  RoughProfileSpec r = spec_of(10, 1);
  r.rolloff_length = 0.1;
  const RoughProfile ro = rough_profile(r);
  CHECK(ro.jrc() == Approx(10).margin(1e-9));
  CHECK(ro.rms_height() < rms);
}

TEST_CASE("rough profile: the same seed gives the same profile, another seed another", "[roughness]") {
  const RoughProfile a = rough_profile(spec_of(10, 42)), b = rough_profile(spec_of(10, 42));
  CHECK(a.height == b.height);
  const RoughProfile c = rough_profile(spec_of(10, 43));
  REQUIRE(c.height.size() == a.height.size());
  double max_diff = 0;
  for (std::size_t i = 0; i < a.height.size(); ++i) max_diff = std::max(max_diff, std::abs(a.height[i] - c.height[i]));
  CHECK(max_diff > 0.5 * a.rms_height());
}

TEST_CASE("rough profile: the spectral slope recovers the Hurst exponent", "[roughness]") {
  // Fourier filtering fixes each mode's amplitude (k^-(1/2 + H)) and draws only its phase, so the
  // periodogram of the profile is the synthesised power law itself, not a random sample of it:
  // the estimator has no statistical spread over seeds, only rounding (measured: within 5e-14 of
  // H for seeds 1 .. 8, H = 0.3 .. 0.8). A generator that drew random amplitudes (Rayleigh, the
  // other common choice), or mis-set the exponent, would scatter by ~0.1 or shift the mean.
  for (const double H : {0.3, 0.5, 0.8}) {
    double worst = 0;
    for (std::uint64_t seed = 1; seed <= 8; ++seed) {
      const RoughProfile p = rough_profile(spec_of(10, seed, 0.25, 0.5e-3, H));
      // 500 intervals: modes 1 .. 249; the middle of the band in log k is 8 .. 64.
      worst = std::max(worst, std::abs(fitted_hurst(p, 8, 64) - H));
      // the whole band too
      worst = std::max(worst, std::abs(fitted_hurst(p, 1, 249) - H));
    }
    INFO("H " << H << ": largest deviation of the fitted exponent over 8 seeds " << worst);
    CHECK(worst < 1e-9);
  }
}

TEST_CASE("RoughProfile: linear interpolation between samples, slope per segment", "[roughness]") {
  const RoughProfile p{0.1, {0.0, 1.0, 3.0, 2.0}};
  CHECK(p.length() == Approx(0.3));
  CHECK(p.height_at(0.0) == 0.0);
  CHECK(p.height_at(0.05) == Approx(0.5));
  CHECK(p.height_at(0.125) == Approx(1.5));
  CHECK(p.height_at(0.2) == Approx(3.0));
  CHECK(p.height_at(0.275) == Approx(2.25));
  CHECK(p.height_at(p.length()) == 2.0);
  CHECK(p.slope_at(0.05) == Approx(10));
  CHECK(p.slope_at(0.15) == Approx(20));
  CHECK(p.slope_at(0.25) == Approx(-10));
  CHECK(p.slope_at(p.length()) == Approx(-10));
  CHECK_THROWS_AS(p.height_at(-1e-9), std::out_of_range);
  CHECK_THROWS_AS(p.height_at(0.31), std::out_of_range);
  CHECK_THROWS_AS(p.slope_at(std::nan("")), std::out_of_range);
  CHECK(p.mean_height() == Approx((0.5 + 2.0 + 2.5) / 3));
  CHECK_THROWS_AS((RoughProfile{0.1, {1.0}}).height_at(0), std::logic_error);

  // On a generated profile: the samples themselves, the mid-points their averages.
  const RoughProfile g = rough_profile(spec_of(10, 5));
  for (const std::size_t i : {0u, 1u, 137u, 499u}) {
    const double s = static_cast<double>(i) * g.spacing;
    CHECK(g.height_at(s) == Approx(g.height[i]).margin(1e-15));
    CHECK(g.height_at(s + 0.5 * g.spacing) == Approx(0.5 * (g.height[i] + g.height[i + 1])).margin(1e-15));
    CHECK(g.slope_at(s + 0.25 * g.spacing) == Approx((g.height[i + 1] - g.height[i]) / g.spacing));
  }
  const RoughProfile r = g.resampled(tse_cruden_interval);
  CHECK(r.height.size() == 197);
  CHECK(r.height[3] == Approx(g.height_at(3 * tse_cruden_interval)));
}

TEST_CASE("rough profile: bad inputs name the parameter, value and range", "[roughness]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto msg_of = [](RoughProfileSpec s) { return error_message<InputError>([&] { rough_profile(s); }); };
  RoughProfileSpec s;
  for (const double v : {-0.1, 20.5, nan}) {
    s = {};
    s.jrc = v;
    CHECK_THAT(msg_of(s), Catch::Contains("jrc =") && Catch::Contains("0 .. 20"));
  }
  for (const double v : {0.0, -1.0, 5e-3, nan, std::numeric_limits<double>::infinity()}) {
    s = {};
    s.length = v;
    CHECK_THAT(msg_of(s), Catch::Contains("length =") && Catch::Contains(">= 0.01016 m"));
  }
  for (const double v : {0.0, -1e-3, 0.25 / 8, 0.1, 1e-9, nan}) {
    s = {};
    s.spacing = v;
    CHECK_THAT(msg_of(s), Catch::Contains("spacing =") && Catch::Contains("length / 8"));
  }
  for (const double v : {0.0, 1.0, -0.5, nan}) {
    s = {};
    s.hurst = v;
    CHECK_THAT(msg_of(s), Catch::Contains("hurst =") && Catch::Contains("exclusive"));
  }
  for (const double v : {-0.1, 1e-3, nan}) {
    s = {};
    s.rolloff_length = v;
    CHECK_THAT(msg_of(s), Catch::Contains("rolloff_length =") && Catch::Contains("8 x spacing"));
  }
  CHECK_THAT(error_message<InputError>([] { z2_from_jrc(25); }), Catch::Contains("jrc = 25"));
  CHECK_THAT(error_message<InputError>([] { jrc_from_z2(0); }), Catch::Contains("Z2 = 0"));
  CHECK_THAT(error_message<InputError>([] { z2_of({1.0}, 1e-3); }), Catch::Contains("1 samples"));
  CHECK_THAT(error_message<InputError>([] { z2_of({1.0, 2.0}, 0); }), Catch::Contains("ds = 0"));
  s = {};
  CHECK_NOTHROW(rough_profile(s)); // the defaults are valid (the seed's slot, JRC 10)
}
