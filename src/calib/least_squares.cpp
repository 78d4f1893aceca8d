// Nonlinear least squares with standard errors and a hold-out split (calib/least_squares.hpp).
#include "propdune/calib/least_squares.hpp"

#include <cmath>
#include <exception>
#include <memory>

#include <fmt/format.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

#include "propdune/core/error.hpp"
#include "propdune/core/gsl_error_guard.hpp"

namespace propdune::calib {

namespace {

struct Callback {
  const LeastSquaresProblem* problem;
  std::vector<double> p;
  std::exception_ptr error; // thrown by the model: kept here, never unwound through GSL's C frames
};

/// The weighted residual given where the model is not finite. GSL's trust region takes a status
/// other than success as a failure of the whole fit (an EDOM made it retry the same trial step
/// until its iterations ran out): a residual this large instead makes the trial step's cost rise,
/// so the step is rejected and the region shrinks. Small enough that n of them squared stay finite.
constexpr double kRejectedResidual = 1e100;

int residuals(const gsl_vector* x, void* data, gsl_vector* f) {
  auto* cb = static_cast<Callback*>(data);
  const auto& pr = *cb->problem;
  for (std::size_t j = 0; j < cb->p.size(); ++j) cb->p[j] = gsl_vector_get(x, j);
  try {
    for (std::size_t i = 0; i < pr.observed.size(); ++i) {
      const double r = pr.model(cb->p, i) - pr.observed[i];
      gsl_vector_set(f, i, !std::isfinite(r) ? kRejectedResidual : pr.sigma.empty() ? r : r / pr.sigma[i]);
    }
  } catch (...) {
    cb->error = std::current_exception();
    return GSL_EBADFUNC;
  }
  return GSL_SUCCESS;
}

/// Whether x is a stationary point of the weighted cost: every column of the Jacobian J is nearly
/// orthogonal to the residual f, |J_j . f| <= tol |J_j| |f| (a zero column passes), or the residual
/// is below 1e-8 of the weighted data `data_norm` (data fitted to rounding: f is noise, its angle
/// to J means nothing). GSL stops on a small step, which a run of rejected steps also gives, away
/// from any minimum.
bool stationary(const gsl_matrix* J, const gsl_vector* f, double tol, double data_norm) {
  double f2 = 0;
  for (std::size_t i = 0; i < f->size; ++i) f2 += gsl_vector_get(f, i) * gsl_vector_get(f, i);
  if (std::sqrt(f2) <= 1e-8 * data_norm) return true;
  for (std::size_t j = 0; j < J->size2; ++j) {
    double dot = 0, c2 = 0;
    for (std::size_t i = 0; i < J->size1; ++i) {
      dot += gsl_matrix_get(J, i, j) * gsl_vector_get(f, i);
      c2 += gsl_matrix_get(J, i, j) * gsl_matrix_get(J, i, j);
    }
    if (!(std::abs(dot) <= tol * std::sqrt(c2 * f2))) return false; // also a NaN
  }
  return true;
}

void check_problem(const LeastSquaresProblem& pr) {
  const std::size_t n = pr.observed.size(), p = pr.initial.size();
  if (p == 0 || pr.names.size() != p)
    throw InputError(fmt::format("least squares: {} coefficients with {} names", p, pr.names.size()));
  if (!pr.model) throw InputError("least squares: no model");
  if (n <= p)
    throw InputError(fmt::format("least squares: {} points cannot determine {} coefficients with an error estimate "
                                 "(more points than coefficients needed)",
                                 n, p));
  if (!pr.sigma.empty() && pr.sigma.size() != n)
    throw InputError(fmt::format("least squares: {} standard errors for {} points", pr.sigma.size(), n));
  if (!pr.scale.empty() && pr.scale.size() != n)
    throw InputError(fmt::format("least squares: {} relative-error scales for {} points", pr.scale.size(), n));
  for (std::size_t j = 0; j < p; ++j)
    if (!std::isfinite(pr.initial[j]))
      throw InputError(fmt::format("least squares: the start of {} is {}", pr.names[j], pr.initial[j]));
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(pr.observed[i])) throw InputError(fmt::format("least squares: point {} is {}", i, pr.observed[i]));
    if (!pr.sigma.empty() && !(pr.sigma[i] > 0 && std::isfinite(pr.sigma[i])))
      throw InputError(fmt::format("least squares: the standard error of point {} is {}; it must be positive", i,
                                   pr.sigma[i]));
    if (!pr.scale.empty() && !(pr.scale[i] > 0 && std::isfinite(pr.scale[i])))
      throw InputError(fmt::format("least squares: the relative-error scale of point {} is {}; it must be positive",
                                   i, pr.scale[i]));
  }
}

} // namespace

LeastSquaresFit fit_least_squares(const LeastSquaresProblem& pr) {
  check_problem(pr);
  const std::size_t n = pr.observed.size(), p = pr.initial.size();
  const GslErrorHandlerOff gsl_errors_as_status; // every status below is checked
  gsl_multifit_nlinear_parameters params = gsl_multifit_nlinear_default_parameters();
  params.trs = gsl_multifit_nlinear_trs_lm;
  params.scale = gsl_multifit_nlinear_scale_more; // invariant to the coefficients' units
  std::unique_ptr<gsl_multifit_nlinear_workspace, decltype(&gsl_multifit_nlinear_free)> w(
      gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &params, n, p), &gsl_multifit_nlinear_free);
  if (!w) throw SolverError("least squares: GSL could not allocate the workspace");
  Callback cb{&pr, std::vector<double>(p), nullptr};
  gsl_multifit_nlinear_fdf fdf{};
  fdf.f = residuals;
  fdf.df = nullptr; // forward differences
  fdf.fvv = nullptr;
  fdf.n = n;
  fdf.p = p;
  fdf.params = &cb;
  std::vector<double> start = pr.initial;
  gsl_vector_view x0 = gsl_vector_view_array(start.data(), p);
  int status = gsl_multifit_nlinear_init(&x0.vector, &fdf, w.get());
  if (cb.error) std::rethrow_exception(cb.error);
  if (status != GSL_SUCCESS)
    throw SolverError(fmt::format("least squares: the model cannot be evaluated at the start ({})", gsl_strerror(status)));
  for (std::size_t i = 0; i < n; ++i)
    if (gsl_vector_get(gsl_multifit_nlinear_residual(w.get()), i) == kRejectedResidual)
      throw SolverError(fmt::format("least squares: the model is not finite at the start (point {})", i));
  int info = 0;
  // Stop when the step changes each coefficient by < 1e-10 relative, or the gradient vanishes.
  status = gsl_multifit_nlinear_driver(static_cast<std::size_t>(pr.max_iterations), 1e-10, 1e-12, 0.0, nullptr,
                                       nullptr, &info, w.get());
  if (cb.error) std::rethrow_exception(cb.error);
  if (status != GSL_SUCCESS)
    throw SolverError(fmt::format("least squares: no convergence after {} iterations ({})",
                                  gsl_multifit_nlinear_niter(w.get()), gsl_strerror(status)));
  // Where it stopped must be a minimum: a stationary point, not a collapsed step (info 1) at a
  // point where the trial steps kept failing. 1e-4: the cosine between the residual and each
  // column of the Jacobian (forward differences at a relative step of ~1e-8 are good to ~1e-7).
  double data2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double yw = pr.sigma.empty() ? pr.observed[i] : pr.observed[i] / pr.sigma[i];
    data2 += yw * yw;
  }
  if (!stationary(gsl_multifit_nlinear_jac(w.get()), gsl_multifit_nlinear_residual(w.get()), 1e-4, std::sqrt(data2)))
    throw SolverError(fmt::format("least squares: stopped after {} iterations ({}) at a point that is not a minimum "
                                  "of the weighted cost (its gradient is not zero)",
                                  gsl_multifit_nlinear_niter(w.get()), info == 1 ? "a small step" : "a small gradient"));

  LeastSquaresFit fit;
  fit.iterations = static_cast<int>(gsl_multifit_nlinear_niter(w.get()));
  const gsl_vector* x = gsl_multifit_nlinear_position(w.get());
  const gsl_vector* f = gsl_multifit_nlinear_residual(w.get());
  for (std::size_t j = 0; j < p; ++j) fit.value.push_back(gsl_vector_get(x, j));
  double sum2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = gsl_vector_get(f, i);
    fit.chi2 += r * r;
    const double raw = pr.observed[i] - pr.model(fit.value, i);
    fit.residual.push_back(raw);
    sum2 += raw * raw;
  }
  fit.dof = n - p;
  fit.rms = std::sqrt(sum2 / static_cast<double>(n));

  std::unique_ptr<gsl_matrix, decltype(&gsl_matrix_free)> cov(gsl_matrix_alloc(p, p), &gsl_matrix_free);
  // Columns of J below 1e-12 of the largest are treated as dependent (no error estimate).
  status = gsl_multifit_nlinear_covar(gsl_multifit_nlinear_jac(w.get()), 1e-12, cov.get());
  if (status != GSL_SUCCESS) throw SolverError(fmt::format("least squares: no covariance ({})", gsl_strerror(status)));
  const double scale = pr.sigma.empty() ? fit.chi2 / static_cast<double>(fit.dof) : 1.0;
  fit.covariance.assign(p, std::vector<double>(p, 0.0));
  for (std::size_t a = 0; a < p; ++a) {
    for (std::size_t b = 0; b < p; ++b) fit.covariance[a][b] = scale * gsl_matrix_get(cov.get(), a, b);
    const double var = fit.covariance[a][a];
    if (!(var > 0) || !std::isfinite(var))
      throw SolverError(fmt::format("least squares: the data do not determine {} (variance {})", pr.names[a], var));
    fit.standard_error.push_back(std::sqrt(var));
  }
  return fit;
}

HoldOutFit fit_with_hold_out(const LeastSquaresProblem& pr, const HoldOut& split, const std::vector<bool>& excluded) {
  check_problem(pr);
  if (!excluded.empty() && excluded.size() != pr.observed.size())
    throw InputError(fmt::format("least squares: {} exclusion flags for {} points", excluded.size(), pr.observed.size()));
  HoldOutFit out;
  for (std::size_t i = 0; i < pr.observed.size(); ++i) {
    if (!excluded.empty() && excluded[i]) continue;
    (split.held_out(i) ? out.held : out.kept).push_back(i);
  }
  const std::vector<std::size_t>& kept = out.kept;
  LeastSquaresProblem sub = pr;
  sub.observed.clear();
  sub.sigma.clear();
  sub.scale.clear(); // the sub-fit uses no scale: only the held-out points below read pr.scale
  for (std::size_t i : kept) {
    sub.observed.push_back(pr.observed[i]);
    if (!pr.sigma.empty()) sub.sigma.push_back(pr.sigma[i]);
  }
  sub.model = [&pr, &kept](const std::vector<double>& p, std::size_t i) { return pr.model(p, kept[i]); };
  out.fit = fit_least_squares(sub);
  double sum2 = 0;
  for (std::size_t i : out.held) {
    const double r = pr.observed[i] - pr.model(out.fit.value, i);
    out.held_residual.push_back(r);
    sum2 += r * r;
    const double scale = pr.scale.empty() ? std::abs(pr.observed[i]) : pr.scale[i];
    if (scale > 0 && std::abs(r) / scale >= out.held_max_relative) {
      out.held_max_relative = std::abs(r) / scale;
      out.held_worst = i;
    }
  }
  if (!out.held.empty()) out.held_rms = std::sqrt(sum2 / static_cast<double>(out.held.size()));
  return out;
}

} // namespace propdune::calib
