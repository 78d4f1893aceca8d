#pragma once
// The seed's Eq. 27 tested against the bedload cell (docs/design.md section 6). Eq. 27, the creep
// law the seed takes from aeolian creep, reads
//   q = K_c rho_f^2 / (2 rho_w^2 eps g mu_m^2) sqrt((mu_m - mu_d) / (c d g)) u*^4,
// so log (q / G) = log A + n log u* + m log F(mu) with n = 4, m = 1, A = K_c,
// F = sqrt(mu_m - mu_d) / mu_m^2, mu_m = s_m mu_s and mu_d = s_d mu_r (the closure set's mapping),
// and G = rho_f^2 / (2 rho_w^2 eps g sqrt(c d g)) the law's own grain and fluid factor (divided
// out, so runs of several grains and fluids enter one fit).
// The check fits n and m (and A) to the cell's transporting runs by weighted linear least squares
// in the logarithms (GSL gsl_multifit_wlinear, weights from the flux's standard errors with a
// relative floor), each with its standard error, and lists every run beside Eq. 27's flux at the
// cell's own u*. Whatever the answer: a run table (CSV), the fit (JSON) and a log-log plot.
#include <cstddef>
#include <string>
#include <vector>

#include "propdune/calib/bedload.hpp"
#include "propdune/closures/closure_set.hpp"
#include "propdune/core/case.hpp"

namespace propdune::calib {

struct Eq27Row {
  std::string id;
  double mu_s = 0, mu_r = 0;   // pp contact parameters of the run
  double u_star = 0;           // m/s, the cell's (total bed shear)
  double shields = 0;
  double flux = 0, flux_stderr = 0; // m^2/s, the cell's q_s
  double eq27_flux = 0;        // m^2/s, Eq. 27 (the set's creep law) at the cell's u*
  bool transporting = false;   // q* above the cut, u* > 0, an open gap >= d over z_b: enters the fit
};

struct Eq27Check {
  std::vector<Eq27Row> rows;
  std::size_t fitted = 0;
  bool friction_varied = false;   // more than one value of F(mu) among the fitted runs: m is fitted
  double exponent = 0, exponent_stderr = 0; // n of q ~ u*^n (Eq. 27: 4)
  double friction_power = 0, friction_power_stderr = 0; // m of q ~ F(mu)^m (Eq. 27: 1)
  double log_prefactor = 0;      // ln A (Eq. 27: ln K_c)
  double rms_log_residual = 0;   // of ln q
  double median_ratio = 0;       // median of q_cell / q_Eq27 over the fitted runs (0: the set's Eq. 27 gives none)
  double relative_floor = 0.05;  // of the flux, in quadrature with its standard error
  double min_flux_star = 1e-3;   // transporting: q* above this
};

/// Fits and tabulates (see the header). `cases[i]` is the case run i was made from. Throws
/// InputError for sizes that disagree; with fewer transporting runs than coefficients the fit is
/// left at zero (rows are still listed).
Eq27Check check_eq27(const std::vector<Case>& cases, const std::vector<BedloadResult>& runs,
                     const std::vector<std::string>& ids, const closures::ClosureSet& set);

/// Writes eq27.csv, eq27.json, eq27.gp and eq27.svg (gnuplot, when present) into `dir`; returns
/// "" or why there is no plot.
std::string write_eq27_check(const std::filesystem::path& dir, const Eq27Check& check, const std::string& set_name);

} // namespace propdune::calib
