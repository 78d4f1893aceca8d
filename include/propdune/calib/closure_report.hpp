#pragma once
// What a fitted closure set says about given cases, with the fit's uncertainty (docs/design.md
// section 6): the ROM's equilibrium height of each case (rom::estimate_equilibrium) at the fitted
// set and at the base (literature) set, and each case's difference from the first, with standard
// errors by the delta method: the gradient of the result in the fitted coefficients by central
// differences (steps of a tenth of each standard error, and of the value of a positive coefficient
// near zero), contracted with the fit's covariance, which closure_fit scales by chi2/dof when above
// 1 (the cells scatter about the ROM's law more than their stated errors).
// The matrix's [report] cases name them (validation/bedload/matrix.toml: seed Table 8 cases 1-3,
// whose difference 3 - 1 is the seed's friction effect).
#include <functional>
#include <string>
#include <vector>

#include "propdune/calib/closure_fit.hpp"
#include "propdune/closures/closure_set.hpp"
#include "propdune/core/case.hpp"

namespace propdune::calib {

/// A scalar at the fitted set and its standard error from the fit.
struct Propagated {
  double value = 0, standard_error = 0;
};
/// f(fit.set) and its delta-method standard error (see the header).
Propagated propagate(const ClosureFit& fit, const std::function<double(const closures::ClosureSet&)>& f);

struct CaseHeight {
  std::string name;               // the case's name
  Propagated fitted;              // m, equilibrium height at the fitted set
  Propagated difference;          // m, fitted height minus the first case's (0 for the first)
  double base = 0;                // m, at the base set
  double base_difference = 0;     // m
  double slot_height = 0;         // m
};

/// The equilibrium heights of `cases` at the fitted set (with errors) and at `base`.
std::vector<CaseHeight> report_equilibrium(const ClosureFit& fit, const closures::ClosureSet& base,
                                           const std::vector<Case>& cases);

} // namespace propdune::calib
