// A fitted closure set's equilibrium heights with the fit's uncertainty (see
// include/propdune/calib/closure_report.hpp).
#include "propdune/calib/closure_report.hpp"

#include <cmath>

#include "propdune/rom/equilibrium.hpp"
#include "propdune/rom/model.hpp"

namespace propdune::calib {

namespace {
constexpr double step_in_errors = 0.1; // central-difference step, in standard errors
}

Propagated propagate(const ClosureFit& fit, const std::function<double(const closures::ClosureSet&)>& f) {
  Propagated out;
  out.value = f(fit.set);
  const std::size_t n = fit.coefficients.size();
  std::vector<double> grad(n, 0.0);
  for (std::size_t j = 0; j < n; ++j) {
    const auto& c = fit.coefficients[j];
    // A tenth of the error, and of the value itself for a positive coefficient near zero (a creep
    // K the data drive to 0 has an error far above its value: the step keeps it positive).
    double h = step_in_errors * c.standard_error;
    if (c.value > 0) h = std::min(h, step_in_errors * c.value);
    if (!(h > 0)) continue;
    closures::ClosureSet up = fit.set, down = fit.set;
    set_coefficient(up, c.name, c.value + h);
    set_coefficient(down, c.name, c.value - h);
    grad[j] = (f(up) - f(down)) / (2 * h);
  }
  double var = 0;
  for (std::size_t j = 0; j < n; ++j)
    for (std::size_t k = 0; k < n; ++k)
      if (j < fit.covariance.size() && k < fit.covariance[j].size()) var += grad[j] * fit.covariance[j][k] * grad[k];
  out.standard_error = std::sqrt(std::max(var, 0.0)); // the covariance is already scaled by chi2/dof (closure_fit.hpp)
  return out;
}

std::vector<CaseHeight> report_equilibrium(const ClosureFit& fit, const closures::ClosureSet& base,
                                           const std::vector<Case>& cases) {
  auto height = [](const Case& c, const closures::ClosureSet& s) {
    return rom::estimate_equilibrium(rom::SlotModel(c, s), c).height;
  };
  std::vector<CaseHeight> out;
  for (const auto& c : cases) {
    CaseHeight h;
    h.name = c.name;
    h.slot_height = c.slot.height;
    h.fitted = propagate(fit, [&](const closures::ClosureSet& s) { return height(c, s); });
    h.base = height(c, base);
    if (!cases.empty()) {
      const Case& first = cases.front();
      h.difference = propagate(fit, [&](const closures::ClosureSet& s) { return height(c, s) - height(first, s); });
      h.base_difference = h.base - height(first, base);
    }
    out.push_back(h);
  }
  return out;
}

} // namespace propdune::calib
