// The seed's Eq. 27 against the bedload cell (see include/propdune/calib/eq27_check.hpp).
#include "propdune/calib/eq27_check.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multifit.h>
#include <nlohmann/json.hpp>

#include "propdune/core/error.hpp"
#include "propdune/core/gsl_error_guard.hpp"
#include "propdune/io/files.hpp"
#include "propdune/io/plot.hpp"

namespace propdune::calib {

namespace {

/// F(mu) = sqrt(mu_m - mu_d) / mu_m^2 of Eq. 27 with the set's mapping, 0 where mu_m <= mu_d.
double friction_factor(const closures::ClosureSet& set, double mu_s, double mu_r) {
  const double mu_m = set.creep_mu_m_scale * mu_s, mu_d = set.creep_mu_d_scale * mu_r;
  return mu_m > mu_d ? std::sqrt(mu_m - mu_d) / (mu_m * mu_m) : 0.0;
}

/// The rest of Eq. 27's u*-independent part, rho_f^2 / (2 rho_w^2 eps g) / sqrt(c d g) (s^3/m^2 with
/// K_c = 1 and F(mu) taken out): what sets q at given u* and F across grains and fluids. Dividing it
/// out lets runs of several grain sizes and densities enter one fit of n and m.
double grain_factor(const closures::ClosureSet& set, const Case& c) {
  closures::CreepParams p = set.creep_params(c);
  p.K_c = 1.0;
  return closures::creep_coefficient(p) /
         friction_factor(set, c.contacts.pp_static_friction, c.contacts.pp_rolling_friction);
}

} // namespace

Eq27Check check_eq27(const std::vector<Case>& cases, const std::vector<BedloadResult>& runs,
                     const std::vector<std::string>& ids, const closures::ClosureSet& set) {
  if (cases.size() != runs.size() || ids.size() != runs.size())
    throw InputError(fmt::format("Eq. 27 check: {} cases, {} runs and {} ids", cases.size(), runs.size(), ids.size()));
  Eq27Check out;
  std::vector<std::size_t> use;
  std::vector<double> factor; // the grain factor G of each run in use
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& r = runs[i];
    Eq27Row row;
    row.id = ids[i];
    row.mu_s = cases[i].contacts.pp_static_friction;
    row.mu_r = cases[i].contacts.pp_rolling_friction;
    row.u_star = r.u_star;
    row.shields = r.shields;
    row.flux = r.flux;
    row.flux_stderr = r.flux_stderr;
    row.eq27_flux = closures::creep_flux(r.u_star, set.creep_params(cases[i]));
    // Fitted: transport, a positive bed shear, an open channel of at least a grain over the bed
    // surface (where the sheared bed dilates into the whole gap the cell's z_b, hence its u*, is
    // not defined), and Eq. 27 defined (mu_m > mu_d).
    row.transporting = r.flux_star > out.min_flux_star && r.u_star > 0 && r.gap >= r.grain_diameter &&
                       friction_factor(set, row.mu_s, row.mu_r) > 0;
    if (row.transporting) {
      const double G = grain_factor(set, cases[i]);
      if (!(G > 0 && std::isfinite(G)))
        throw InputError(fmt::format("Eq. 27 check: run {}: the law's grain and fluid factor is {} (fluid density "
                                     "{} kg/m3, grain density {} kg/m3, diameter {} m): allowed a finite value > 0",
                                     printable(row.id), G, cases[i].fluid.density, cases[i].proppant.density,
                                     cases[i].proppant.diameter()));
      use.push_back(i);
      factor.push_back(G);
    }
    out.rows.push_back(row);
  }
  out.fitted = use.size();
  if (use.empty()) return out;
  const double F0 = friction_factor(set, out.rows[use[0]].mu_s, out.rows[use[0]].mu_r);
  for (std::size_t i : use)
    if (std::abs(friction_factor(set, out.rows[i].mu_s, out.rows[i].mu_r) / F0 - 1) > 1e-9) out.friction_varied = true;
  const std::size_t p = out.friction_varied ? 3 : 2, n = use.size();
  if (n <= p) return out;

  // ln (q / G) = ln A + n ln u* [+ m ln F], G the grain factor, weighted by 1 / var(ln q).
  gsl_matrix* X = gsl_matrix_alloc(n, p);
  gsl_vector *y = gsl_vector_alloc(n), *w = gsl_vector_alloc(n), *c = gsl_vector_alloc(p);
  gsl_matrix* cov = gsl_matrix_alloc(p, p);
  gsl_multifit_linear_workspace* ws = gsl_multifit_linear_alloc(n, p);
  for (std::size_t k = 0; k < n; ++k) {
    const auto& row = out.rows[use[k]];
    gsl_matrix_set(X, k, 0, 1.0);
    gsl_matrix_set(X, k, 1, std::log(row.u_star));
    if (p == 3) gsl_matrix_set(X, k, 2, std::log(friction_factor(set, row.mu_s, row.mu_r)));
    gsl_vector_set(y, k, std::log(row.flux / factor[k]));
    const double rel = row.flux_stderr / row.flux;
    gsl_vector_set(w, k, 1.0 / (rel * rel + out.relative_floor * out.relative_floor));
  }
  double chi2 = 0;
  int status = 0;
  {
    const GslErrorHandlerOff gsl_errors_as_status;
    status = gsl_multifit_wlinear(X, w, y, c, cov, &chi2, ws);
  }
  if (status == GSL_SUCCESS) {
    // The weights are estimates (a floor added): scale the covariance by chi2/dof when above 1.
    const double scale = std::max(1.0, chi2 / static_cast<double>(n - p));
    out.log_prefactor = gsl_vector_get(c, 0);
    out.exponent = gsl_vector_get(c, 1);
    out.exponent_stderr = std::sqrt(scale * gsl_matrix_get(cov, 1, 1));
    if (p == 3) {
      out.friction_power = gsl_vector_get(c, 2);
      out.friction_power_stderr = std::sqrt(scale * gsl_matrix_get(cov, 2, 2));
    }
    double ss = 0;
    for (std::size_t k = 0; k < n; ++k) {
      double fit = 0;
      for (std::size_t j = 0; j < p; ++j) fit += gsl_matrix_get(X, k, j) * gsl_vector_get(c, j);
      ss += std::pow(gsl_vector_get(y, k) - fit, 2);
    }
    out.rms_log_residual = std::sqrt(ss / static_cast<double>(n));
  }
  gsl_multifit_linear_free(ws);
  gsl_matrix_free(cov);
  gsl_vector_free(c);
  gsl_vector_free(w);
  gsl_vector_free(y);
  gsl_matrix_free(X);
  if (status != GSL_SUCCESS)
    throw SolverError(fmt::format("Eq. 27 check: the log-linear fit failed ({})", gsl_strerror(status)));
  std::vector<double> ratios; // where the set's Eq. 27 gives a flux (a set with creep.K = 0 gives none)
  for (std::size_t i : use)
    if (out.rows[i].eq27_flux > 0) ratios.push_back(out.rows[i].flux / out.rows[i].eq27_flux);
  if (!ratios.empty()) {
    std::nth_element(ratios.begin(), ratios.begin() + static_cast<long>(ratios.size() / 2), ratios.end());
    out.median_ratio = ratios[ratios.size() / 2];
  }
  return out;
}

std::string write_eq27_check(const std::filesystem::path& dir, const Eq27Check& e, const std::string& set_name) {
  std::string csv = "id,mu_s,mu_r,u_star_m_s,shields,flux_m2_s,flux_stderr_m2_s,eq27_flux_m2_s,ratio,fitted\n";
  std::string dat = "# u_star_m_s flux_m2_s eq27_flux_m2_s (transporting runs)\n";
  for (const auto& r : e.rows) {
    csv += fmt::format("{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.3g},{:.6g},{:.4g},{}\n", r.id, r.mu_s, r.mu_r, r.u_star,
                       r.shields, r.flux, r.flux_stderr, r.eq27_flux, r.eq27_flux > 0 ? r.flux / r.eq27_flux : 0.0,
                       r.transporting ? 1 : 0);
    if (r.transporting && r.eq27_flux > 0) dat += fmt::format("{:.6g} {:.6g} {:.6g}\n", r.u_star, r.flux, r.eq27_flux);
  }
  io::write_file_atomic(dir / "eq27.csv", csv);
  io::write_file_atomic(dir / "eq27.dat", dat);
  const nlohmann::json j = {{"closure_set", set_name},
                            {"runs", e.rows.size()},
                            {"fitted", e.fitted},
                            {"exponent_n", e.exponent},
                            {"exponent_n_stderr", e.exponent_stderr},
                            {"eq27_exponent_n", 4.0},
                            {"friction_varied", e.friction_varied},
                            {"friction_power_m", e.friction_power},
                            {"friction_power_m_stderr", e.friction_power_stderr},
                            {"eq27_friction_power_m", 1.0},
                            {"log_prefactor", e.log_prefactor},
                            {"rms_log_residual", e.rms_log_residual},
                            {"median_ratio_cell_over_eq27", e.median_ratio},
                            {"relative_floor", e.relative_floor},
                            {"min_flux_star", e.min_flux_star}};
  io::write_file_atomic(dir / "eq27.json", j.dump(2) + "\n");
  const std::string gp =
      "# Eq. 27 against the bedload cell. Run as: gnuplot -c eq27.gp OUTPUT.svg SET_NAME\n"
      "set terminal svg size 800,560 dynamic enhanced font 'Helvetica,12'\nset output ARG1\n"
      "set logscale xy\nset grid\nset key top left\n"
      "set xlabel 'u* (m/s), the cell''s total bed shear'\nset ylabel 'grain flux q_s (m^2/s per unit aperture)'\n"
      "set title 'bedload cell vs seed Eq. 27 (closure set '.ARG2.')'\n"
      "plot 'eq27.dat' using 1:2 with points pt 7 ps 0.8 title 'cell', \\\n"
      "     'eq27.dat' using 1:3 with points pt 6 ps 0.8 title 'Eq. 27 at the cell''s u*'\n";
  io::write_file_atomic(dir / "eq27.gp", gp);
  return io::render_gnuplot(dir, "eq27.gp", "eq27.svg", {set_name});
}

} // namespace propdune::calib
