// Dune metrics of a bed profile (definitions in core/dune_metrics.hpp).
#include "propdune/core/dune_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace propdune {
namespace {

/// Least-squares slope of the points of [lo, hi) whose h is within [band_lo, band_hi].
std::optional<double> face_slope(std::span<const double> x, std::span<const double> h, std::size_t lo,
                                 std::size_t hi, double band_lo, double band_hi) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = lo; i < hi; ++i) {
    if (h[i] < band_lo || h[i] > band_hi) continue;
    n += 1;
    sx += x[i];
    sy += h[i];
    sxx += x[i] * x[i];
    sxy += x[i] * h[i];
  }
  const double den = n * sxx - sx * sx;
  if (n < 3 || den <= 0) return std::nullopt;
  return (n * sxy - sx * sy) / den;
}

double to_deg(double slope) { return std::atan(slope) * 180.0 / std::numbers::pi; }

} // namespace

DuneMetrics dune_metrics(std::span<const double> x, std::span<const double> h, double H, double packing,
                         double W, double rho_s) {
  if (x.size() != h.size() || x.size() < 2) throw std::invalid_argument("dune_metrics: need >= 2 points");
  const std::size_t n = h.size();
  DuneMetrics m{};
  const auto imax = static_cast<std::size_t>(std::max_element(h.begin(), h.end()) - h.begin());
  m.crest_height = std::max(h[imax], 0.0);
  m.crest_fraction = m.crest_height / H;

  double placed = 0;
  for (std::size_t i = 0; i + 1 < n; ++i) placed += 0.5 * (h[i] + h[i + 1]) * (x[i + 1] - x[i]);
  // The first and last half cells (profiles are cell centres of a slot starting at x = 0).
  placed += h[0] * x[0] + h[n - 1] * (x[n - 1] - x[n - 2]) * 0.5;
  m.placed_volume = packing * W * std::max(placed, 0.0);
  m.placed_mass = m.placed_volume * rho_s;
  if (m.crest_height <= 0) return m;

  std::size_t up = imax, down = imax;
  while (up > 0 && h[up - 1] >= 0.99 * m.crest_height) --up;
  while (down + 1 < n && h[down + 1] >= 0.99 * m.crest_height) ++down;
  m.crest_x_up = x[up];
  m.crest_x_down = x[down];

  // Upstream face.
  const double h_in = *std::min_element(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(up) + 1);
  if (up > 0 && m.crest_height - h_in > 1e-12) {
    const double dh = m.crest_height - h_in;
    if (auto s = face_slope(x, h, 0, up + 1, h_in + 0.2 * dh, h_in + 0.8 * dh)) m.build_angle_deg = to_deg(*s);
  }
  // Downstream face.
  const double h_toe = *std::min_element(h.begin() + static_cast<std::ptrdiff_t>(down), h.end());
  if (down + 1 < n && m.crest_height - h_toe > 1e-12) {
    const double dh = m.crest_height - h_toe;
    if (auto s = face_slope(x, h, down, n, h_toe + 0.2 * dh, h_toe + 0.8 * dh)) m.drawdown_angle_deg = -to_deg(*s);
  }
  // Unfilled area between the crest level and the bank, from the inlet (x = 0) to x_up.
  double area = (m.crest_height - h[0]) * x[0];
  for (std::size_t i = 0; i < up; ++i)
    area += 0.5 * ((m.crest_height - h[i]) + (m.crest_height - h[i + 1])) * (x[i + 1] - x[i]);
  m.unfilled_area = std::max(area, 0.0);
  m.unfilled_fraction = m.crest_x_up > 0 ? m.unfilled_area / (m.crest_height * m.crest_x_up) : 0.0;

  std::size_t first = 0, last = n - 1;
  while (first < n && h[first] < 0.1 * m.crest_height) ++first;
  while (last > first && h[last] < 0.1 * m.crest_height) --last;
  m.dune_length = x[last] - x[first];
  return m;
}

} // namespace propdune
