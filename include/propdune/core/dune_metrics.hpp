#pragma once
// Dune metrics: one definition, a bed profile h(x) in, numbers out; used for ROM profiles and
// for bed profiles taken from CFD-DEM particles, so both are measured the same way (in core, below
// both levels, so that neither depends on the other).
//
// Definitions (x from the inlet, h the bank height):
//  - crest: h_c = max h. The crest plateau is the set of points with h >= 0.99 h_c; x_up and
//    x_down are its first and last points.
//  - equilibrium height: the crest height of a profile whose crest has stopped growing; for one
//    profile this function reports h_c (the time series tells whether it still grows).
//  - build angle: upstream face, from the lowest point upstream of the crest (h_in, the scoured
//    inlet region) to x_up; least-squares line through the points whose h lies in the band
//    h_in + [0.2, 0.8] (h_c - h_in); angle = atan(slope), degrees.
//  - drawdown angle: downstream face, from x_down to the toe (lowest point downstream, h_toe);
//    same 20-80 % band; reported as a positive angle.
//  - unfilled area near the inlet: integral over [0, x_up] of (h_c - h) dx (m^2 per unit
//    aperture, trapezoid rule), and as a fraction of h_c x_up.
//  - dune length: distance between the first and last points with h >= 0.1 h_c.
//  - proppant placed: phi_b W integral of h dx (m^3 of grains) and times rho_s (kg).
// A face with fewer than 3 points in its band has no angle (std::nullopt, "not resolved").
#include <optional>
#include <span>

namespace propdune {

struct DuneMetrics {
  double crest_height;   // m
  double crest_fraction; // h_c / H
  double crest_x_up;     // m, upstream end of the crest plateau
  double crest_x_down;   // m, downstream end of the crest plateau
  std::optional<double> build_angle_deg;
  std::optional<double> drawdown_angle_deg;
  double unfilled_area;     // m^2 per unit aperture
  double unfilled_fraction; // of h_c x_up (0 when x_up = 0)
  double dune_length;       // m
  double placed_volume;     // m^3 of grains
  double placed_mass;       // kg
};

/// x: cell centres (increasing), h: bank height at x (same size, >= 2 points).
DuneMetrics dune_metrics(std::span<const double> x, std::span<const double> h, double slot_height,
                         double packing, double aperture, double grain_density);

} // namespace propdune
