#pragma once
// Nonlinear least squares for the closures fitted from the DEM (docs/design.md section 6): GSL's
// trust-region Levenberg-Marquardt (gsl_multifit_nlinear, Jacobian by forward differences) with
// the coefficients' standard errors from the covariance (J^T W J)^-1, and a hold-out split that
// reports the model's error on runs the fit did not see.
//
// Weights. With the data's standard errors sigma_i given, the residuals are (y_i - f_i)/sigma_i
// and the covariance is (J^T W J)^-1 as it stands; without them it is scaled by the residual
// variance chi^2 / (n - p), the usual estimate when the scatter is not known beforehand.
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace propdune::calib {

struct LeastSquaresProblem {
  std::vector<std::string> names;  // one per coefficient, for messages and output
  std::vector<double> initial;     // starting values
  /// The model at point i for coefficients p.
  std::function<double(const std::vector<double>& p, std::size_t i)> model;
  std::vector<double> observed;    // y_i
  std::vector<double> sigma{};     // standard errors of y_i (> 0); empty: unknown, equal
  /// What a held-out point's relative error is measured against (> 0): a floor under |y_i| where
  /// y_i may be zero or noise (a cell without transport); empty: |y_i|, zeros skipped.
  std::vector<double> scale{};
  int max_iterations = 200;
};

struct LeastSquaresFit {
  std::vector<double> value;          // fitted coefficients
  std::vector<double> standard_error; // from the covariance (see the header)
  std::vector<std::vector<double>> covariance;
  std::vector<double> residual;       // y_i - f_i at the fit (unweighted)
  double chi2 = 0;                    // sum of squared weighted residuals
  std::size_t dof = 0;                // n - p
  double rms = 0;                     // root mean square of the unweighted residuals
  int iterations = 0;
};

/// Fits `problem`; throws InputError for an ill-posed problem (fewer points than coefficients,
/// sizes that disagree, a non-finite start or datum) and SolverError when the iteration fails or
/// the coefficients are not determined by the data (a singular covariance).
LeastSquaresFit fit_least_squares(const LeastSquaresProblem& problem);

/// Which points a hold-out split keeps out of the fit: every k-th point, starting at `offset`
/// (a rule stated in advance, not a choice after seeing the residuals).
struct HoldOut {
  std::size_t every = 5;
  std::size_t offset = 0;
  bool held_out(std::size_t i) const { return every > 0 && i % every == offset % every; }
};

struct HoldOutFit {
  LeastSquaresFit fit;                 // on the points kept (its residuals in the order of `kept`)
  std::vector<std::size_t> kept;       // indices fitted
  std::vector<std::size_t> held;       // indices held out
  std::vector<double> held_residual;   // y_i - f_i on them
  double held_rms = 0;                 // their root mean square
  double held_max_relative = 0;        // max |y_i - f_i| / scale_i on them (scale_i = |y_i| by default, y_i != 0)
  std::size_t held_worst = 0;          // the index (into the problem's points) of that largest error; 0 if none
};

/// Fits on the points `split` keeps and evaluates the model on the ones it holds out. Points with
/// `excluded[i]` true (an empty mask: none) are neither fitted nor held out: outside what the
/// model describes, by a rule stated before the fit.
HoldOutFit fit_with_hold_out(const LeastSquaresProblem& problem, const HoldOut& split,
                             const std::vector<bool>& excluded = {});

} // namespace propdune::calib
