// The bank's share of the friction: exact laminar duct, Churchill's law per wall class, Einstein's
// equal-velocity partition (see include/propdune/closures/bed_shear.hpp, docs/design.md 2.2.1).
#include "propdune/closures/bed_shear.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

namespace propdune::closures {

namespace {

constexpr double kZeta3 = 1.2020569031595942;
constexpr double kZeta5 = 1.0369277551433699;
// Sums over odd n of 1/n^3 and 1/n^5: (1 - 2^-3) zeta(3) and (1 - 2^-5) zeta(5).
constexpr double kOddZeta3 = 7.0 / 8.0 * kZeta3;
constexpr double kOddZeta5 = 31.0 / 32.0 * kZeta5;

/// Below this channel Reynolds number (on D_h) the flow is laminar to rounding: Churchill's
/// turbulent term (37530/Re)^-24 is then < 1e-109 of the laminar one.
constexpr double kLaminarReynolds = 1.0;
/// Newton's last step in ln R_b, below which the iteration stops: the step is then applied to the
/// outputs to first order, which leaves an error of order its square (1e-14), below what CVODE's
/// difference-quotient Jacobian resolves. The cap is never reached in practice (4-9 iterations in
/// turbulent flow, 13 at most over the seed slot's range; 1 in laminar flow).
constexpr double kTolerance = 1e-7;
constexpr int kMaxIterations = 60;
/// Relative roughness at which the friction law saturates (project's bound, docs/design.md 2.2.1):
/// Churchill's and Colebrook's rough-wall term ln(1/(0.27 eps)) is a log law fitted to eps <= 1/30
/// (Nikuradse 1933) and changes sign at eps = 3.7; a bed of grains in a gap of a few grains has
/// eps ~ 0.5. eps_eff = eps / (1 + (eps / 1)^4)^(1/4): within 1 % of eps below 0.4, -> 1 above.
constexpr double kSaturationRoughness = 1.0;

struct BoundedRoughness {
  double eps, dln_deps; // eps_eff and d ln eps_eff / d ln eps
};
BoundedRoughness bounded_roughness(double eps) {
  const double r = eps / kSaturationRoughness, r4 = r * r * r * r;
  return {eps / std::sqrt(std::sqrt(1.0 + r4)), 1.0 / (1.0 + r4)};
}

} // namespace

// REF: the Poisson problem mu (u_yy + u_zz) = -G_p on -a < y < a, -b < z < b, u = 0 on the sides,
// solved by a Fourier series in y (e.g. White, F. M. 2006, "Viscous Fluid Flow", 3rd ed., sec.
// 3-3.3, Eqs. 3-48 and 3-49):
//   Q = (4 b a^3 G_p / (3 mu)) [1 - (192 a / (pi^5 b)) sum_odd tanh(n pi b / 2a) / n^5],
// and, by differentiating the same series, the mean shear on the sides z = +-b (length 2a)
//   tau_a = (16 a G_p / pi^3) sum_odd tanh(n pi b / 2a) / n^3,
// the sides y = +-a from the force balance 4 a b G_p = 4 a tau_a + 4 b tau_b. The series is summed
// with the short side as 2a, where tanh(n pi b / 2a) -> 1 like e^(-n pi): as the closed odd zeta
// sums less the exponentially small deficits 2 / (e^(2x) + 1) / n^k.
LaminarDuct laminar_duct_shear(double W, double G) {
  const double s = std::min(W, G), l = std::max(W, G);
  double deficit3 = 0, deficit5 = 0;
  for (int n = 1;; n += 2) {
    const double x = n * std::numbers::pi * l / (2.0 * s);
    if (x > 40.0) break; // 1 - tanh(x) < 4e-35: below rounding of the O(1) sums
    const double one_minus_tanh = 2.0 / (std::exp(2.0 * x) + 1.0);
    const double n3 = static_cast<double>(n) * n * n;
    deficit3 += one_minus_tanh / n3;
    deficit5 += one_minus_tanh / (n3 * n * n);
  }
  const double S3 = kOddZeta3 - deficit3, S5 = kOddZeta5 - deficit5;
  const double pi3 = std::numbers::pi * std::numbers::pi * std::numbers::pi;
  const double pi5 = pi3 * std::numbers::pi * std::numbers::pi;
  const double tau_short = 8.0 * s / pi3 * S3;         // on the two sides of length s
  const double tau_long = 0.5 * s - (s / l) * tau_short; // on the two of length l
  LaminarDuct d{};
  d.flow = s * s * s * l / 12.0 * (1.0 - 192.0 * s / (pi5 * l) * S5);
  d.shear_w_sides = (W <= G) ? tau_short : tau_long;
  d.shear_g_sides = (W <= G) ? tau_long : tau_short;
  return d;
}

double LaminarDuct::f_re(double W, double G) const {
  // f Re = 8 tau_mean D_h / (mu U), tau_mean = G_p D_h / 4, U = Q / (W G): 2 D_h^2 W G / (Q mu / G_p).
  const double Dh = 2.0 * W * G / (W + G);
  return 2.0 * Dh * Dh * W * G / flow;
}

// Einstein's equal-velocity partition, solved for x = ln R_b (the bank's hydraulic radius):
//   R_w = (A - P_b R_b) / P_w,  G_p = tau_w(R_w) / R_w,  tau_b = G_p R_b  (one pressure gradient),
//   residual ln tau_b - ln(U^2 f_b(4 U R_b / nu, k_b(theta_b) / 4 R_b) / 8) = 0.
// The residual goes from -inf (R_b -> 0) to +inf (R_w -> 0), and without the mobile roughness
// its slope in ln R_b exceeds 1 wherever |residual| < 2 (the bank's law falls with R_b: its
// Reynolds number rises, its relative roughness falls); the root is unique (scanned, see
// churchill_friction). A mobile roughness feeds back (k_b grows with tau_b) and
// can make the partition run away in a narrow gap (docs/design.md 2.2.1). Newton with the
// bracket kept, bisection where a step leaves it.
BedShear partition_bed_shear(double U, double G, const ChannelWalls& c, double bank_radius_guess) {
  const double W = c.aperture;
  const double A = W * G, Pb = W, Pw = 2.0 * G + W;
  const LaminarDuct lam = laminar_duct_shear(W, G);
  const double walls_lam = (2.0 * G * lam.shear_g_sides + W * lam.shear_w_sides) / Pw; // tau/G_p, faces + top
  BedShear out{};
  U = std::max(U, 0.0);
  const double Dh = 4.0 * A / (Pb + Pw);
  auto roughness = [&](double tau_b) { return c.grain_diameter * (c.grain_roughness + c.mobile_roughness * tau_b / c.shields_denominator); };
  const double Re_channel = U * Dh / c.nu;
  if (Re_channel < kLaminarReynolds) {
    const double Gp = c.nu * U * A / lam.flow; // G_p / rho from Q = U A
    out.tau_bank_over_rho = Gp * lam.shear_w_sides;
    out.tau_walls_over_rho = Gp * walls_lam;
    out.pressure_gradient_over_rho = Gp;
    out.bank_roughness = roughness(out.tau_bank_over_rho);
    out.bank_hydraulic_radius = lam.shear_w_sides;
    return out;
  }
  // Laminar constants of the two classes: tau_k^2 = C_k mu U G_p / 32 in laminar flow.
  const double C_b = 32.0 * lam.shear_w_sides * lam.shear_w_sides * A / lam.flow;
  const double C_w = 32.0 * walls_lam * walls_lam * A / lam.flow;
  const double q = 0.125 * U * U; // tau / rho = q f
  const double four_U_nu = 4.0 * U / c.nu;

  // From the caller's guess, else the laminar split (R_b = tau_b / G_p of the exact duct).
  double x = std::log(bank_radius_guess > 0 && bank_radius_guess < A / Pb ? bank_radius_guess : lam.shear_w_sides);
  double x_lo = -std::numeric_limits<double>::infinity(), x_hi = std::log(A / Pb);
  for (int it = 0; it < kMaxIterations; ++it) {
    const double Rb = std::exp(x), Rw = (A - Pb * Rb) / Pw;
    const BoundedRoughness ew = bounded_roughness(c.wall_roughness / (4.0 * Rw));
    FrictionWithSlopes fw = churchill_friction(four_U_nu * Rw, ew.eps, C_w, Re_channel);
    fw.dlnf_dlneps *= ew.dln_deps;
    const double Gp = q * fw.f / Rw;
    const double tau_b = Gp * Rb;
    const double kb = roughness(tau_b);
    const BoundedRoughness eb = bounded_roughness(kb / (4.0 * Rb));
    FrictionWithSlopes fb = churchill_friction(four_U_nu * Rb, eb.eps, C_b, Re_channel);
    fb.dlnf_dlneps *= eb.dln_deps;
    const double residual = std::log(tau_b) - std::log(q * fb.f);
    out = {tau_b, Gp * Rw, Gp, kb, Rb};
    const double beta = Pb * Rb / (Pw * Rw); // -d ln R_w / d ln R_b
    const double dln_tau_b = 1.0 + beta * (1.0 - fw.dlnf_dlnRe + fw.dlnf_dlneps);
    const double gamma = kb > 0 ? c.grain_diameter * c.mobile_roughness * tau_b / c.shields_denominator / kb : 0.0;
    const double slope = dln_tau_b - (fb.dlnf_dlnRe + fb.dlnf_dlneps * (gamma * dln_tau_b - 1.0));
    if (residual < 0) x_lo = x; else x_hi = x;
    const double step = residual / slope;
    if (residual == 0.0 || std::fabs(step) < kTolerance) {
      const double dln_Gp = beta * (1.0 - fw.dlnf_dlnRe + fw.dlnf_dlneps); // d ln G_p / d ln R_b
      const double tb = tau_b * (1.0 - dln_tau_b * step), gp = Gp * (1.0 - dln_Gp * step);
      out = {tb, gp * (A - Pb * Rb * (1.0 - step)) / Pw, gp, roughness(tb), Rb * (1.0 - step)};
      break;
    }
    double next = x - step;
    if (!(next > x_lo && next < x_hi)) next = std::isfinite(x_lo) ? 0.5 * (x_lo + x_hi) : x - 2.0;
    x = next;
  }
  return out; // converged: tau_b = G_p R_b is the bank's own law
}

namespace {

/// Grid of BedShearTable: uniform in ln G, and uniform in s(ln Re) = x + a atan((x - x_c) / w),
/// which packs the nodes five times closer (1 + a / w) across Churchill's transition, where the
/// laminar, transition (B) and rough (A) terms hand over within a few tenths of ln Re (Re 1500 to
/// 10^4 for smooth faces and a bank of grains). The error bound is tests/test_bed_shear.cpp's.
constexpr double kTableGapStep = 0.1;
constexpr int kTableEdgeNodes = 3;
constexpr double kTableReynoldsStep = 0.07; // in s
constexpr double kTransitionCentre = 8.3;   // ln 4000
constexpr double kTransitionWidth = 1.0;
constexpr double kTransitionPacking = 4.0;  // a

double reynolds_coordinate(double ln_re) {
  return ln_re + kTransitionPacking * std::atan((ln_re - kTransitionCentre) / kTransitionWidth);
}

/// ln Re at coordinate s: s(x) rises monotonically (s' >= 1), so Newton from x = s converges.
double reynolds_from_coordinate(double s) {
  double x = s - kTransitionPacking * std::atan((s - kTransitionCentre) / (kTransitionWidth + kTransitionPacking));
  for (int it = 0; it < 50; ++it) {
    const double z = (x - kTransitionCentre) / kTransitionWidth;
    const double step = (reynolds_coordinate(x) - s) / (1.0 + kTransitionPacking / (kTransitionWidth * (1.0 + z * z)));
    x -= step;
    if (std::fabs(step) < 1e-14) break;
  }
  return x;
}

/// The table holds chi = ln((tau_b / tau_b,laminar)^12 - 1), not psi = ln(tau_b / tau_b,laminar):
/// Churchill's blend is f^12 = f_laminar^12 + f_turbulent^12, so psi turns from 0 to the turbulent
/// branch within ~0.03 in ln Re, while chi runs nearly straight through the transition (about
/// 12 ln(f_turbulent / f_laminar)). chi is floored at ln(1e-12) (psi = 8e-14): below it psi is the
/// solve's rounding, whose logarithm would be noise for the interpolation.
constexpr double kBlendPower = 12.0;
constexpr double kTinyExcess = 1e-12;

/// Uniform cubic B-spline weights of the four coefficients around t in [0, 1): C2 across nodes
/// (BDF at order 5 sees no kink in the right-hand side's second derivative; Catmull-Rom, C1 only,
/// cost 60 % more CVODE steps on the seed slot).
struct CubicWeights {
  double w[4];
};
CubicWeights bspline(double t) {
  const double u = 1.0 - t, t2 = t * t, t3 = t2 * t;
  return {{u * u * u / 6.0, (3 * t3 - 6 * t2 + 4) / 6.0, (-3 * t3 + 3 * t2 + 3 * t + 1) / 6.0, t3 / 6.0}};
}

/// B-spline coefficients c that interpolate values f at n nodes spaced `stride` apart in `v`, in
/// place: (c_{i-1} + 4 c_i + c_{i+1}) / 6 = f_i inside, c = f at both ends (the spline continued
/// linearly beyond them). Thomas algorithm; `scratch` holds n values.
void interpolating_coefficients(double* v, int n, int stride, std::vector<double>& scratch) {
  if (n < 3) return;
  auto f = [&](int i) -> double& { return v[static_cast<std::ptrdiff_t>(i) * stride]; };
  // Unknowns c_1 .. c_{n-2} of [1 4 1] c = 6 f, with c_0 = f_0 and c_{n-1} = f_{n-1} moved right.
  const int m = n - 2;
  scratch.resize(2 * static_cast<std::size_t>(m));
  double* cp = scratch.data();     // modified super-diagonal
  double* dp = scratch.data() + m; // modified right-hand side
  for (int k = 0; k < m; ++k) {
    double d = 6.0 * f(k + 1);
    if (k == 0) d -= f(0);
    if (k == m - 1) d -= f(n - 1);
    const double denom = k == 0 ? 4.0 : 4.0 - cp[k - 1];
    cp[k] = 1.0 / denom;
    dp[k] = (k == 0 ? d : d - dp[k - 1]) / denom;
  }
  f(m) = dp[m - 1];
  for (int k = m - 2; k >= 0; --k) f(k + 1) = dp[k] - cp[k] * f(k + 2);
}

/// Node index i (the one at or below x / step) and the fraction t, with i clamped to [0, n - 2].
std::pair<int, double> locate(double x, int n) {
  const int i = std::clamp(static_cast<int>(std::floor(x)), 0, n - 2);
  return {i, x - i};
}

} // namespace

BedShearTable::BedShearTable(const ChannelWalls& walls, double gap_min, double gap_max, double reynolds_max)
    : walls_(walls), ln_gap_step_(kTableGapStep), ln_re_step_(kTableReynoldsStep) {
  // Three solved nodes beyond each end of the gap range and beyond the top of the Reynolds range:
  // the spline's natural end condition (c = f at the last node) then only bends the outermost
  // intervals, which no look-up in range uses (with one node, the first gap interval was 1e-4 off).
  // Below Re = 1 nothing is needed: the flow is laminar there and chi is at its floor.
  ln_gap0_ = std::log(gap_min) - kTableEdgeNodes * ln_gap_step_;
  n_gap_ = static_cast<int>(std::ceil(std::log(gap_max / gap_min) / ln_gap_step_)) + 1 + 2 * kTableEdgeNodes;
  ln_gap_min_ = std::log(gap_min);
  ln_gap_max_ = ln_gap0_ + (n_gap_ - 1 - kTableEdgeNodes) * ln_gap_step_;
  re_coord0_ = reynolds_coordinate(0.0) - ln_re_step_;
  const double span = reynolds_coordinate(std::log(std::max(reynolds_max, 1.0))) - re_coord0_;
  n_re_ = static_cast<int>(std::ceil(span / ln_re_step_)) + 1 + kTableEdgeNodes;
  ln_re_max_ = reynolds_from_coordinate(re_coord0_ + (n_re_ - 1 - kTableEdgeNodes) * ln_re_step_);
  ln_laminar_.resize(n_gap_);
  chi_.resize(static_cast<std::size_t>(n_gap_) * n_re_);
  const double W = walls_.aperture;
  for (int i = 0; i < n_gap_; ++i) {
    const double G = node_gap(i);
    const LaminarDuct lam = laminar_duct_shear(W, G);
    const double laminar = lam.shear_w_sides * W * G / lam.flow; // tau_b,lam / (nu U), 1/m
    ln_laminar_[i] = std::log(laminar);
    const double Dh = 2.0 * W * G / (W + G);
    double guess = 0; // each node's solve starts from its neighbour's root: 2-3 Newton steps, not 5
    for (int j = 0; j < n_re_; ++j) {
      const double U = node_reynolds(j) * walls_.nu / Dh;
      const BedShear b = partition_bed_shear(U, G, walls_, guess);
      guess = b.bank_hydraulic_radius;
      const double psi = std::log(b.tau_bank_over_rho / (walls_.nu * U * laminar));
      chi_[static_cast<std::size_t>(i) * n_re_ + j] = std::log(std::max(std::expm1(kBlendPower * psi), kTinyExcess));
    }
  }
  // Node values -> B-spline coefficients, one direction after the other (the tensor product).
  std::vector<double> scratch;
  interpolating_coefficients(ln_laminar_.data(), n_gap_, 1, scratch);
  for (int i = 0; i < n_gap_; ++i) interpolating_coefficients(&chi_[static_cast<std::size_t>(i) * n_re_], n_re_, 1, scratch);
  for (int j = 0; j < n_re_; ++j) interpolating_coefficients(&chi_[j], n_gap_, n_re_, scratch);
}

double BedShearTable::node_gap(int i) const { return std::exp(ln_gap0_ + i * ln_gap_step_); }
double BedShearTable::node_reynolds(int j) const {
  return std::exp(reynolds_from_coordinate(re_coord0_ + j * ln_re_step_));
}

double BedShearTable::tau_bank_over_rho(double U, double gap) const {
  const double W = walls_.aperture;
  const double Dh = 2.0 * W * gap / (W + gap);
  const double ln_gap = std::log(gap);
  U = std::max(U, 0.0);
  const double Re = U * Dh / walls_.nu;
  const double ln_re = std::log(std::max(Re, 1.0)); // psi = 0 below Re = 1 (laminar to rounding)
  if (!(ln_gap >= ln_gap_min_ && ln_gap <= ln_gap_max_ && ln_re <= ln_re_max_))
    return partition_bed_shear(U, gap, walls_).tau_bank_over_rho;
  const auto [i, s] = locate((ln_gap - ln_gap0_) / ln_gap_step_, n_gap_);
  const auto [j, t] = locate((reynolds_coordinate(ln_re) - re_coord0_) / ln_re_step_, n_re_);
  const CubicWeights wg = bspline(s), wr = bspline(t);
  double ln_laminar = 0, psi = 0;
  for (int a = 0; a < 4; ++a) {
    const int ia = std::clamp(i - 1 + a, 0, n_gap_ - 1);
    ln_laminar += wg.w[a] * ln_laminar_[ia];
    const double* row = &chi_[static_cast<std::size_t>(ia) * n_re_];
    double r = 0;
    for (int b = 0; b < 4; ++b) r += wr.w[b] * row[std::clamp(j - 1 + b, 0, n_re_ - 1)];
    psi += wg.w[a] * r;
  }
  return walls_.nu * U * std::exp(ln_laminar + std::log1p(std::exp(psi)) / kBlendPower);
}

} // namespace propdune::closures
