// The suspended cloud's profile family and its inversion from the mean height (see the header).
// The inversion is a safeguarded Newton iteration with the derivative carried by forward-mode dual
// numbers: it runs once per cell in the ROM's right-hand side (a hot path), so it converges in a
// few steps from the ballistic guess a = 2 zeta, and it never leaves its bracket.
#include "propdune/closures/suspension_profile.hpp"

#include <algorithm>
#include <cmath>

namespace propdune::closures {
namespace {

constexpr double kMinMeanHeight = 1e-4;     // gap units: a cloud thinner than this has landed
constexpr double kMinInversePeclet = 1e-12; // below: no mixing (the exponential tail is gone)
constexpr double kBallistic = 1e-9;         // below: no mixing, the top-hat in closed form
constexpr double kTolerance = 1e-14;        // on a or l, gap units
constexpr int kMaxIterations = 60;

/// A value and its derivative (forward-mode automatic differentiation, one direction).
struct Dual {
  double v, d;
};
Dual operator+(Dual a, Dual b) { return {a.v + b.v, a.d + b.d}; }
Dual operator-(Dual a, Dual b) { return {a.v - b.v, a.d - b.d}; }
Dual operator*(Dual a, Dual b) { return {a.v * b.v, a.d * b.v + a.v * b.d}; }
Dual operator/(Dual a, Dual b) { return {a.v / b.v, (a.d * b.v - a.v * b.d) / (b.v * b.v)}; }
Dual constant(double c) { return {c, 0.0}; }
Dual expm1(Dual a) { const double e = std::expm1(a.v); return {e, (e + 1.0) * a.d}; } // one libm call

/// Zeroth and first moments of the family (c_0 = 1) over [0, 1], and the top value e^(-b / l).
struct Moments {
  Dual mass, first, top;
};
Moments moments(Dual a, Dual l) {
  const Dual b = constant(1.0) - a;                  // the tail's length in the gap
  const Dual one_minus_top = constant(0.0) - expm1(constant(0.0) - b / l); // 1 - e^(-b/l), no cancellation
  const Dual top = constant(1.0) - one_minus_top;
  // int_0^b (a + u) e^(-u/l) du = a l (1 - E) + l^2 (1 - E) - l b E
  const Dual mass = a + l * one_minus_top;
  const Dual first = constant(0.5) * a * a + a * l * one_minus_top + l * l * one_minus_top - l * b * top;
  return {mass, first, top};
}

/// The tail length of a cloud of uniform height a (see the header): l^2 = lambda^2 + 2 lambda (1 - a) g,
/// g = a / (a + l_e), l_e = sqrt(lambda^2 + 2 lambda (1 - a)) - lambda the matched edge's length (the
/// root of l_e^2 + 2 lambda l_e = 2 lambda (1 - a)). Written out with its derivative, not in Dual
/// operations: it runs in every step of the inversion, and this form needs three divisions, not six.
Dual tail_length(Dual a, double lambda) {
  const double edge = 2.0 * lambda * (1.0 - a.v), d_edge = -2.0 * lambda * a.d; // 2 lambda (1 - a)
  const double root = std::sqrt(lambda * lambda + edge);
  // S - lambda cancels where the edge term is small against lambda^2: there E / (lambda + S).
  const double l_edge = edge > 0.25 * lambda * lambda ? root - lambda : edge / (lambda + root);
  const double d_root = 0.5 * d_edge / root; // = d l_edge
  const double inv = 1.0 / (a.v + l_edge), g = a.v * inv, d_g = (a.d * l_edge - a.v * d_root) * inv * inv;
  const double l = std::sqrt(lambda * lambda + edge * g);
  return {l, 0.5 * (d_edge * g + edge * d_g) / l};
}

/// Solve g(x) = target for x in [lo, hi], g increasing, from x0 (safeguarded Newton).
template <class G>
double solve_increasing(const G& g, double target, double lo, double hi, double x0) {
  double x = std::clamp(x0, lo, hi);
  for (int it = 0; it < kMaxIterations; ++it) {
    const Dual r = g(Dual{x, 1.0});
    const double f = r.v - target;
    // Converged: the Newton step is below the tolerance (or x is a root). Tested before the bracket,
    // which a step smaller than x's last bit would fail, sending a found root to the midpoint.
    // Clamped: at a bracket's end (a root at 0 found from a g(lo) a rounding above the target) the
    // last step must not leave it.
    if (f == 0 || (r.d > 0 && std::abs(f / r.d) < kTolerance))
      return std::clamp(x - (r.d > 0 ? f / r.d : 0.0), lo, hi);
    if (f > 0) hi = x; else lo = x;
    double next = r.d > 0 ? x - f / r.d : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi); // Newton left the bracket: bisect
    if (std::abs(next - x) < kTolerance || hi - lo < kTolerance) return next;
    x = next;
  }
  return x;
}

} // namespace

CloudProfile cloud_profile(double mean_height, double inverse_peclet, double uniform_height_guess) {
  const double lambda = std::max(inverse_peclet, kMinInversePeclet);
  if (mean_height >= 0.5) {
    // Higher than a uniform cloud (grains put in near the top): the bank ratio continues on the
    // slope it has at 1/2 in every member of the family (c_b / c = 1 + 2 (1/2 - zeta) + ...), so it
    // is C1 there, and falls to 0 for a cloud at the top; the top ratio mirrors it.
    const double z = std::min(mean_height, 1.0);
    return {2.0 - 2.0 * z, 2.0 * z, 1.0, lambda};
  }
  const double zeta = std::max(mean_height, kMinMeanHeight);
  if (inverse_peclet < kBallistic) return {0.5 / zeta, 0.0, 2.0 * zeta, 0.0}; // a top-hat of height 2 zeta
  auto centroid = [&](Dual a) {
    const Moments m = moments(a, tail_length(a, lambda));
    return m.first / m.mass;
  };
  // The equilibrium (a = 0, l = lambda: the edge term is gone) is the lowest cloud with a uniform part.
  const double l0 = lambda, zeta0 = exponential_mean_height(lambda);
  double a = 0.0, l = l0;
  if (zeta > zeta0) {
    const double guess = uniform_height_guess >= 0 ? uniform_height_guess : 2.0 * zeta - 2.0 * l0;
    a = solve_increasing(centroid, zeta, 0.0, 1.0, guess);
    l = tail_length(constant(a), lambda).v;
  } else {
    // Lower than the equilibrium: a pure exponential of length l' <= l(0) = lambda, whose centroid
    // l' - E / (1 - E) rises monotonically from 0 (l' -> 0) to zeta0.
    auto exp_centroid = [&](Dual ll) {
      const Moments m = moments(constant(0.0), ll);
      return m.first / m.mass;
    };
    l = solve_increasing(exp_centroid, zeta, kMinInversePeclet, l0, zeta);
  }
  const Moments m = moments(constant(a), constant(l));
  return {1.0 / m.mass.v, m.top.v / m.mass.v, a, l};
}

double exponential_bed_ratio(double lambda) {
  if (!(lambda > 0)) return INFINITY;
  return 1.0 / (lambda * -std::expm1(-1.0 / lambda));
}

double exponential_mean_height(double lambda) {
  if (!(lambda > 0)) return 0.0;
  const double e = std::exp(-1.0 / lambda);
  return lambda - e / -std::expm1(-1.0 / lambda);
}

} // namespace propdune::closures
