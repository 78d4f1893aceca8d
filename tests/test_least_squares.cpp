// Nonlinear least squares (calib/least_squares.hpp): known coefficients recovered from noisy
// synthetic data, standard errors that cover the truth at their stated confidence, the linear
// case against its closed form, the hold-out split, and refused problems.
#include "propdune/calib/least_squares.hpp"
#include "propdune/core/error.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

using namespace propdune;

namespace {

// A transport law of the bedload kind, q* = A (theta - theta_c)^n for theta > theta_c.
double law(const std::vector<double>& p, double theta) { return p[0] * std::pow(theta - p[1], p[2]); }

struct Synthetic {
  std::vector<double> theta, q, sigma;
};

/// Data with a relative noise rel_noise, or (relative = false) an equal noise of rel_noise times
/// the law at the middle point: the case in which estimating the scatter from the residuals holds.
Synthetic synthetic(const std::vector<double>& truth, double rel_noise, std::uint64_t seed, bool relative = true) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  Synthetic s;
  for (int i = 0; i < 30; ++i) {
    const double theta = 0.08 + 0.02 * i; // 0.08 .. 0.66, all above theta_c
    const double exact = law(truth, theta), sd = rel_noise * (relative ? exact : law(truth, 0.37));
    s.theta.push_back(theta);
    s.q.push_back(exact + sd * noise(rng));
    s.sigma.push_back(sd);
  }
  return s;
}

calib::LeastSquaresProblem problem(const Synthetic& s, bool with_sigma) {
  calib::LeastSquaresProblem pr;
  pr.names = {"A", "theta_c", "n"};
  pr.initial = {5.0, 0.03, 1.2};
  pr.observed = s.q;
  if (with_sigma) pr.sigma = s.sigma;
  pr.model = [theta = s.theta](const std::vector<double>& p, std::size_t i) { return law(p, theta[i]); };
  return pr;
}

} // namespace

TEST_CASE("least squares: a transport law recovered from noisy data", "[calib][fit]") {
  const std::vector<double> truth{8.0, 0.047, 1.5}; // Meyer-Peter & Mueller's form
  const auto fit = calib::fit_least_squares(problem(synthetic(truth, 0.03, 11), true));
  for (std::size_t j = 0; j < truth.size(); ++j) {
    INFO("coefficient " << j << ": " << fit.value[j] << " +- " << fit.standard_error[j] << ", true " << truth[j]);
    CHECK(std::abs(fit.value[j] - truth[j]) < 3 * fit.standard_error[j]);
    CHECK(fit.standard_error[j] < 0.2 * truth[j]);
  }
  CHECK(fit.dof == 27);
  CHECK(fit.chi2 / static_cast<double>(fit.dof) == Approx(1.0).margin(0.6)); // the weighted residuals have unit variance
}

TEST_CASE("least squares: the standard errors cover the truth at their confidence", "[calib][fit]") {
  // 400 independent data sets: the true value lies within 1.96 standard errors in 95 % of them
  // (binomial sd 1.1 %), with the data's sigmas given (relative noise) and with the scatter
  // estimated from the residuals (equal noise: the assumption of that estimate).
  const std::vector<double> truth{8.0, 0.047, 1.5};
  for (bool with_sigma : {true, false}) {
    std::vector<int> covered(3, 0);
    const int sets = 400;
    for (int k = 0; k < sets; ++k) {
      const auto fit = calib::fit_least_squares(problem(synthetic(truth, 0.02, 1000 + k, with_sigma), with_sigma));
      for (std::size_t j = 0; j < 3; ++j)
        if (std::abs(fit.value[j] - truth[j]) < 1.96 * fit.standard_error[j]) ++covered[j];
    }
    for (std::size_t j = 0; j < 3; ++j) {
      const double rate = static_cast<double>(covered[j]) / sets;
      INFO((with_sigma ? "sigma given" : "sigma estimated") << ", coefficient " << j << ": coverage " << rate);
      CHECK(rate > 0.91);
      CHECK(rate < 0.985);
    }
  }
}

TEST_CASE("least squares: a straight line against the closed form", "[calib][fit]") {
  const std::vector<double> x{0, 1, 2, 3, 4, 5, 6}, y{1.1, 2.9, 5.2, 6.8, 9.1, 11.2, 12.8};
  calib::LeastSquaresProblem pr;
  pr.names = {"a", "b"};
  pr.initial = {0, 0};
  pr.observed = y;
  pr.model = [&x](const std::vector<double>& p, std::size_t i) { return p[0] + p[1] * x[i]; };
  const auto fit = calib::fit_least_squares(pr);
  const double n = 7, sx = 21, sxx = 91;
  double sy = 0, sxy = 0;
  for (std::size_t i = 0; i < 7; ++i) {
    sy += y[i];
    sxy += x[i] * y[i];
  }
  const double den = n * sxx - sx * sx, b = (n * sxy - sx * sy) / den, a = (sy - b * sx) / n;
  double ss = 0;
  for (std::size_t i = 0; i < 7; ++i) ss += std::pow(y[i] - a - b * x[i], 2);
  const double s2 = ss / (n - 2);
  CHECK(fit.value[0] == Approx(a).epsilon(1e-8));
  CHECK(fit.value[1] == Approx(b).epsilon(1e-8));
  CHECK(fit.standard_error[1] == Approx(std::sqrt(s2 * n / den)).epsilon(1e-6));
  CHECK(fit.standard_error[0] == Approx(std::sqrt(s2 * sxx / den)).epsilon(1e-6));
}

TEST_CASE("least squares: a model not finite beyond the minimum is stepped around, and past it no false minimum is reported",
          "[calib][fit]") {
  // y = a^3 x (data with a small wobble), the model NaN for a > 1.2. Started at a = 0.1, the
  // Gauss-Newton step is about +33, deep into the NaN region (GSL's EDOM made it retry that step
  // until its iterations ran out): such steps must be rejected and the fit end at the true a.
  const std::vector<double> x{1, 2, 3, 4, 5, 6};
  auto make = [&](double a_true) {
    calib::LeastSquaresProblem pr;
    pr.names = {"a"};
    pr.initial = {0.1};
    for (std::size_t i = 0; i < x.size(); ++i)
      pr.observed.push_back(a_true * a_true * a_true * x[i] + (i % 2 ? 1e-3 : -1e-3));
    pr.model = [&x](const std::vector<double>& p, std::size_t i) {
      return p[0] > 1.2 ? std::numeric_limits<double>::quiet_NaN() : p[0] * p[0] * p[0] * x[i];
    };
    return pr;
  };
  const auto fit = calib::fit_least_squares(make(1.0));
  CHECK(fit.value[0] == Approx(1.0).epsilon(1e-3));
  // Truth a = 2 lies in the NaN region: the fit cannot reach it, and must not report the edge it
  // stops at as a minimum.
  CHECK_THROWS_AS(calib::fit_least_squares(make(2.0)), SolverError);
  // A model that throws: its own exception, not a GSL status, reaches the caller.
  auto pr = make(1.0);
  pr.model = [](const std::vector<double>&, std::size_t) -> double { throw InputError("the model's own error"); };
  CHECK_THROWS_WITH(calib::fit_least_squares(pr), "the model's own error");
}

TEST_CASE("least squares: the hold-out split fits on the rest and reports the error on it", "[calib][fit]") {
  const std::vector<double> truth{8.0, 0.047, 1.5};
  const auto s = synthetic(truth, 0.02, 5);
  const auto out = calib::fit_with_hold_out(problem(s, true), calib::HoldOut{5, 2});
  REQUIRE(out.held.size() == 6);
  for (std::size_t i : out.held) CHECK(i % 5 == 2);
  CHECK(out.kept.size() + out.held.size() == s.q.size());
  CHECK(out.fit.dof == 24 - 3);
  // The held-out points scatter like the noise (2 %), not more: the law generalises.
  CHECK(out.held_max_relative < 0.07);
  CHECK(out.held_rms > 0);
}

TEST_CASE("least squares: ill-posed problems are refused by name", "[calib][fit]") {
  calib::LeastSquaresProblem pr;
  pr.names = {"a", "b"};
  pr.initial = {0, 0};
  pr.observed = {1, 2};
  pr.model = [](const std::vector<double>& p, std::size_t i) { return p[0] + p[1] * static_cast<double>(i); };
  CHECK_THROWS_AS(calib::fit_least_squares(pr), InputError); // 2 points, 2 coefficients
  pr.observed = {1, 2, 3};
  pr.sigma = {1, 0, 1};
  CHECK_THROWS_AS(calib::fit_least_squares(pr), InputError); // a zero standard error
  pr.sigma.clear();
  pr.model = [](const std::vector<double>& p, std::size_t) { return p[0] + p[1]; }; // b not separable
  CHECK_THROWS_AS(calib::fit_least_squares(pr), SolverError);
}

TEST_CASE("least squares: a held-out zero is measured against its scale, not itself", "[calib][fit]") {
  const std::vector<double> truth{8.0, 0.047, 1.5};
  const auto s = synthetic(truth, 0.02, 5);
  auto pr = problem(s, true);
  pr.observed[2] = 1e-12; // held out (i % 5 == 2): a run without transport, a flux at rounding level
  const auto bare = calib::fit_with_hold_out(pr, calib::HoldOut{5, 2});
  CHECK(bare.held_max_relative > 1e6); // relative to its own noise: meaningless
  pr.scale.resize(pr.observed.size());
  for (std::size_t i = 0; i < pr.scale.size(); ++i) pr.scale[i] = std::max(std::abs(pr.observed[i]), 1e-3);
  const auto scaled = calib::fit_with_hold_out(pr, calib::HoldOut{5, 2});
  CHECK(scaled.fit.value == bare.fit.value); // the scale enters the report, not the fit
  const double r2 = std::abs(pr.observed[2] - pr.model(scaled.fit.value, 2));
  CHECK(scaled.held_max_relative >= r2 / 1e-3 * (1 - 1e-12));
  CHECK(scaled.held_max_relative < std::max(r2 / 1e-3, 0.07) * (1 + 1e-12));
  CHECK(scaled.held_worst == 2); // the zero's error is the largest, and it is named
  pr.scale[0] = 0;
  CHECK_THROWS_WITH(calib::fit_with_hold_out(pr, calib::HoldOut{5, 2}), Catch::Contains("relative-error scale of point 0"));
}
