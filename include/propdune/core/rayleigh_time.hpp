#pragma once
// The Rayleigh time of a grain, the scale of the DEM time step: a pure formula of the grain's
// material, here so that the case file's derived dem.time_step (core/params.cpp) and the DEM
// engine (dem::rayleigh_time, dem/system.hpp) compute it the same way without core depending on
// the DEM.
#include <cmath>
#include <numbers>

namespace propdune {

/// T_R = pi R sqrt(rho / G) / (0.1631 nu + 0.8766), G = E / (2 (1 + nu)), of a sphere of radius R.
// REF: Li, Xu & Thornton (2005) Powder Technol. 160, 219 (Rayleigh wave speed approximation).
inline double rayleigh_time(double density, double young_modulus, double poisson_ratio, double radius) {
  const double shear_modulus = young_modulus / (2.0 * (1.0 + poisson_ratio));
  return std::numbers::pi * radius * std::sqrt(density / shear_modulus) / (0.1631 * poisson_ratio + 0.8766);
}

} // namespace propdune
