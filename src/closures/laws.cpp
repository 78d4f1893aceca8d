// Closure laws of the ROM (see include/propdune/closures/laws.hpp and docs/design.md section 2.3).
//
// Every law carries a REF: comment with its source. Where a form could not be checked against
// the original paper (only against secondary sources or not at all) the comment says so.
//
// Hot-path rule: everything except terminal_velocity runs in the ROM's right-hand side, so it
// allocates nothing and throws nothing; out-of-domain arguments are clamped (documented per law)
// or, for parameter sets that make no physical sense, answered with a quiet NaN so that the
// integrator fails loudly instead of silently integrating a wrong model.
#include "propdune/closures/laws.hpp"

#include "propdune/core/error.hpp"
#include "propdune/core/root_find.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>
#include <limits>

namespace propdune::closures {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Smallest Reynolds number the Re-laws evaluate at: keeps 24/Re, (12/Re)^12 in log form, etc.
/// finite. NaN passes through std::max unchanged (std::max(NaN, x) returns its first argument).
constexpr double kReFloor = 1e-100;

/// Below this Reynolds number churchill_friction is the laminar C / Re (its turbulent terms are
/// 1e-200 of the laminar one), and darcy_friction_slot leaves its fast path.
constexpr double kChurchillMinReynolds = 1e-3;

/// ln(e^a + e^b) without overflow; either argument may be -inf.
double log_add_exp(double a, double b) {
  const double hi = std::max(a, b);
  const double lo = std::min(a, b);
  if (lo == -kInf) {
    return hi;
  }
  return hi + std::log1p(std::exp(lo - hi));
}

} // namespace

// ---- smooth switches ---------------------------------------------------------------------

// REF: none needed (the softplus function, w ln(1 + e^{x/w})). Overflow-safe evaluation:
// for t = x/w > 30 the correction w ln(1 + e^{-t}) < w e^{-30} ~ 1e-13 w is dropped; for
// t < -700 the result w e^t is held at w e^{-700} ~ 1e-304 w (a constant there, but > 0 for any
// w > ~1e-19) so that the function stays strictly positive as documented.
double softplus(double x, double width) {
  if (!(width > 0.0)) {
    return std::max(x, 0.0); // the w -> 0 limit (also for a bad width: no exceptions here)
  }
  // Compare before dividing: x / width itself can overflow (x = 1e308, width = 1e-300).
  if (x > 30.0 * width) {
    return x;
  }
  if (x < -700.0 * width) {
    return width * std::exp(-700.0);
  }
  const double t = x / width; // in [-700, 30]
  if (t < -30.0) {
    return width * std::exp(t); // log1p(e^t) = e^t to rounding
  }
  return width * std::log1p(std::exp(t));
}

// REF: none needed (a C2 piecewise polynomial: value, slope and curvature match at e = 0, where
// all three vanish, and at e = 2w, where they are w, 1 and 0).
double avalanche_ramp(double excess, double width) {
  if (!(excess > 0.0)) return 0.0; // also NaN: no flux
  if (!(width > 0.0)) return excess;
  const double t = excess / (2.0 * width);
  if (t >= 1.0) return excess - width;
  return 2.0 * width * t * t * t * (1.0 - 0.5 * t);
}

// ---- settling ----------------------------------------------------------------------------

namespace {

// REF: Schiller, L. & Naumann, A. (1933), "Ueber die grundlegenden Berechnungen bei der
// Schwerkraftaufbereitung", Z. Ver. Dtsch. Ing. 77, 318-320: C_D = 24/Re (1 + 0.15 Re^0.687)
// for Re < 1000, and the Newton-regime constant 0.44 above (the seed's Eq. 26). The two branches
// meet within 0.2% at Re = 1000 (0.4391 vs 0.44), an upward step, so C_D Re^2 stays monotone.
double cd_schiller_naumann(double Re) {
  if (Re < 1000.0) {
    return 24.0 / Re * (1.0 + 0.15 * std::pow(Re, 0.687));
  }
  return 0.44;
}

// REF: Brown, P. P. & Lawler, D. F. (2003), "Sphere drag and settling velocity revisited",
// J. Environ. Eng. (ASCE) 129(3), 222-231, their recommended Eq. 19 (fit to 480 wall-corrected
// data points; equation number from memory):
// C_D = 24/Re (1 + 0.150 Re^0.681) + 0.407 / (1 + 8710/Re), Re < 2e5. Checked against a second
// transcription (Fluidity test suite, "correlation to lab data from Brown and Lawler (2003)").
// Above 2e5 (drag crisis) it is evaluated as is (it tends to 0.407); the ROM never goes there.
double cd_brown_lawler(double Re) {
  return 24.0 / Re * (1.0 + 0.150 * std::pow(Re, 0.681)) + 0.407 / (1.0 + 8710.0 / Re);
}

// REF: Clift, R., Grace, J. R. & Weber, M. E. (1978), "Bubbles, Drops, and Particles",
// Academic Press, New York, Table 5.2 (p. 112), "recommended drag correlations", w = log10 Re:
//   (A) Re <= 0.01            C_D = 24/Re (1 + 3 Re/16)            (Oseen)
//   (B) 0.01 < Re <= 20       C_D = 24/Re (1 + 0.1315 Re^(0.82 - 0.05 w))
//                             [i.e. log10(C_D Re/24 - 1) = -0.881 + 0.82 w - 0.05 w^2]
//   (C) 20 < Re <= 260        C_D = 24/Re (1 + 0.1935 Re^0.6305)
//                             [i.e. log10(C_D Re/24 - 1) = -0.7133 + 0.6305 w]
//   (D) 260 < Re <= 1.5e3     log10 C_D = 1.6435 - 1.1242 w + 0.1558 w^2
//   (E) 1.5e3 < Re <= 1.2e4   log10 C_D = -2.4571 + 2.5558 w - 0.9295 w^2 + 0.1049 w^3
//   (F) 1.2e4 < Re <= 4.4e4   log10 C_D = -1.9181 + 0.6370 w - 0.0636 w^2
//   (G) 4.4e4 < Re <= 3.38e5  log10 C_D = -4.3390 + 1.5809 w - 0.1546 w^2
//   (H) 3.38e5 < Re <= 4e5    C_D = 29.78 - 5.3 w
//   (I) 4e5 < Re <= 1e6       C_D = 0.1 w - 0.49
//   (J) Re > 1e6              C_D = 0.19 - 8e4/Re
// Checked against three independent transcriptions (the `fluids` library by C. Bell, pychemqt,
// and a drag-coefficient module citing Clift et al.); they agree on (B)-(J). Note: the form
// "-0.881 + 0.82 w - 0.05 w^2" belongs to range (B), 0.01 < Re <= 20, not to 20 < Re <= 260.
// Range (A): the transcriptions print "3/16 + 24/Re", which is not Oseen's law and leaves a
// 0.2% step at Re = 0.01; Oseen's C_D = 24/Re (1 + 3Re/16) joins (B) to 3e-5 relative there,
// so that is what is coded. The pieces join to < 1% elsewhere (largest: +0.7% at Re = 20).
double cd_clift(double Re) {
  const double w = std::log10(Re);
  if (Re <= 0.01) {
    return 24.0 / Re * (1.0 + 3.0 / 16.0 * Re);
  }
  if (Re <= 20.0) {
    return 24.0 / Re * (1.0 + 0.1315 * std::pow(Re, 0.82 - 0.05 * w));
  }
  if (Re <= 260.0) {
    return 24.0 / Re * (1.0 + 0.1935 * std::pow(Re, 0.6305));
  }
  if (Re <= 1.5e3) {
    return std::pow(10.0, 1.6435 - 1.1242 * w + 0.1558 * w * w);
  }
  if (Re <= 1.2e4) {
    return std::pow(10.0, -2.4571 + 2.5558 * w - 0.9295 * w * w + 0.1049 * w * w * w);
  }
  if (Re <= 4.4e4) {
    return std::pow(10.0, -1.9181 + 0.6370 * w - 0.0636 * w * w);
  }
  if (Re <= 3.38e5) {
    return std::pow(10.0, -4.3390 + 1.5809 * w - 0.1546 * w * w);
  }
  if (Re <= 4e5) {
    return 29.78 - 5.3 * w;
  }
  if (Re <= 1e6) {
    return 0.1 * w - 0.49;
  }
  return 0.19 - 8e4 / Re;
}

} // namespace

double drag_coefficient(double Re, DragCurve curve) {
  // Re <= 0 is outside every law; clamp to a tiny positive value (C_D huge but finite).
  Re = std::max(Re, kReFloor);
  switch (curve) {
  case DragCurve::schiller_naumann:
    return cd_schiller_naumann(Re);
  case DragCurve::brown_lawler:
    return cd_brown_lawler(Re);
  case DragCurve::clift_grace_weber:
    return cd_clift(Re);
  }
  return kNaN; // unreachable for a valid enumerator
}

namespace {

struct ForceBalance {
  DragCurve curve;
  double ln_target; // ln((4/3) Ar)
};

// g(x) = ln(C_D(Re) Re^2) - ln((4/3) Ar), x = ln Re: increasing in x for every curve on the
// bracket below (C_D Re^2 grows with Re away from the drag crisis), finite for finite x.
double force_balance_residual(double x, void* params) {
  const auto* p = static_cast<const ForceBalance*>(params);
  const double Re = std::exp(x);
  return std::log(drag_coefficient(Re, p->curve)) + 2.0 * x - p->ln_target;
}

} // namespace

// Terminal velocity from the steady force balance on a sphere,
//   (pi/6) d^3 (rho_s - rho_f) g = C_D (pi/8) d^2 rho_f v^2   <=>   C_D(Re) Re^2 = (4/3) Ar,
// Re = v d / nu, Ar = R g d^3 / nu^2 (e.g. Clift, Grace & Weber 1978, ch. 5, "best number"
// N_D = C_D Re^2 = (4/3) Ar). Solved for ln Re by brent_root (core/root_find.hpp) on [ln 1e-9, ln 2e5]: the upper end is
// Brown-Lawler's validity limit and stays below the drag crisis, where C_D Re^2 would stop being
// monotone and the root would no longer be unique.
double terminal_velocity(double d, double rho_s, double rho_f, double mu, double g,
                         DragCurve curve) {
  if (!(std::isfinite(d) && d > 0.0)) {
    throw InputError(fmt::format("terminal_velocity: grain diameter d = {} m; must be > 0", d));
  }
  if (!(std::isfinite(rho_f) && rho_f > 0.0)) {
    throw InputError(fmt::format("terminal_velocity: fluid density rho_f = {} kg/m^3; must be > 0",
                                 rho_f));
  }
  if (!(std::isfinite(rho_s) && rho_s > rho_f)) {
    throw InputError(fmt::format(
        "terminal_velocity: grain density rho_s = {} kg/m^3; must exceed rho_f = {} kg/m^3",
        rho_s, rho_f));
  }
  if (!(std::isfinite(mu) && mu > 0.0)) {
    throw InputError(fmt::format("terminal_velocity: viscosity mu = {} Pa s; must be > 0", mu));
  }
  if (!(std::isfinite(g) && g > 0.0)) {
    throw InputError(fmt::format("terminal_velocity: gravity g = {} m/s^2; must be > 0", g));
  }
  if (curve != DragCurve::schiller_naumann && curve != DragCurve::brown_lawler &&
      curve != DragCurve::clift_grace_weber) {
    throw InputError("terminal_velocity: unknown drag curve");
  }

  const double nu = mu / rho_f;
  const double R = rho_s / rho_f - 1.0;
  const double Ar = R * g * d * d * d / (nu * nu);
  ForceBalance fb{curve, std::log(4.0 / 3.0 * Ar)};

  constexpr double Re_lo = 1e-9;
  constexpr double Re_hi = 2e5;
  const double x_lo = std::log(Re_lo);
  const double x_hi = std::log(Re_hi);
  const double g_lo = force_balance_residual(x_lo, &fb);
  const double g_hi = force_balance_residual(x_hi, &fb);
  if (!(std::isfinite(g_lo) && std::isfinite(g_hi))) {
    throw SolverError(fmt::format("terminal_velocity: force balance not finite (Ar = {})", Ar));
  }
  // Checked here (brent_root would refuse the bracket too) to name the input that puts it out.
  if (g_lo > 0.0 || g_hi < 0.0) {
    throw InputError(fmt::format(
        "the grain's settling: proppant.diameter = {} m, proppant.density = {} kg/m3, fluid.density = {} kg/m3 "
        "and fluid.viscosity = {} Pa s give the Archimedes number {:.4g}, whose settling Reynolds number lies "
        "outside {:g} .. {:g} (the drag curve's range): change one of them",
        d, rho_s, rho_f, mu, Ar, Re_lo, Re_hi));
  }
  if (g_lo == 0.0) {
    return Re_lo * nu / d;
  }
  if (g_hi == 0.0) {
    return Re_hi * nu / d;
  }

  // x = ln Re: an absolute tolerance of 1e-13 in x is a relative one of 1e-13 in Re.
  const double x = brent_root([&fb](double ln_Re) { return force_balance_residual(ln_Re, &fb); }, x_lo, x_hi,
                              RootTolerances{1e-13, 0.0, 200},
                              fmt::format("terminal_velocity: the force balance C_D Re^2 = (4/3) Ar, Ar = {:.6g}", Ar));
  const double Re_t = std::exp(x);
  return Re_t * nu / d;
}

// REF: Rowe, P. N. (1987), "A convenient empirical equation for estimation of the
// Richardson-Zaki exponent", Chem. Eng. Sci. 42(11), 2795-2796:
//   n = (4.7 + 0.41 Re^0.75) / (1 + 0.175 Re^0.75), Re = v_t d / nu of the single grain,
// a smooth fit to Richardson & Zaki's (1954) piecewise exponents, stated for 0.001 < Re < 3e4
// and 0.04 < c < 0.55. Limits 4.7 (Re -> 0) and 0.41/0.175 = 2.343 (Re -> inf). Checked against
// two independent codes (XBeach manual Eq. 2.86 writes it as 2.35 (2 + 0.175 R^0.75)/(1 + ...)).
// Re_t < 0 is clamped to 0.
double richardson_zaki_exponent(double Re_t) {
  const double r = std::pow(std::max(Re_t, 0.0), 0.75);
  return (4.7 + 0.41 * r) / (1.0 + 0.175 * r);
}

// REF: Richardson, J. F. & Zaki, W. N. (1954), "Sedimentation and fluidisation: Part I",
// Trans. Instn Chem. Engrs 32, 35-53: v/v_t = (1 - c)^n. c < 0 is clamped to 0 and c >= 1 gives 0
// (a packed bed does not settle).
double hindered_settling_factor(double c, double n) {
  c = std::clamp(c, 0.0, 1.0);
  return std::pow(1.0 - c, n);
}

namespace {

// REF: Faxen, H. (1923), thesis, Uppsala; as given by Happel, J. & Brenner, H. (1965),
// "Low Reynolds Number Hydrodynamics", Prentice-Hall, sec. 7-4 (Eq. 7-4.39 in the 1983
// Martinus Nijhoff edition): a sphere of radius a translating parallel to, and midway between,
// two plane walls a distance l from its centre feels the drag 6 pi mu a U / K with
//   K(lambda) = 1 - 1.004 lambda + 0.418 lambda^3 + 0.21 lambda^4 - 0.169 lambda^5,
// lambda = a / l = d / W. In Stokes flow the settling velocity is reduced by the same K.
// NOT verified against the original in this session (taken from the project's literature
// sheet and memory of Happel & Brenner).
// The series is a small-lambda expansion, quoted as usable to lambda ~ 0.5; its derivative turns
// positive near lambda = 0.86 and K(1) = 0.455 instead of 0. So beyond lambda_s = 0.6 it is
// continued (project's own choice, not from the literature) by
//   K = K_s ((1 - lambda)/(1 - lambda_s))^k,  k = -K'(lambda_s)(1 - lambda_s)/K_s,
// which is C^1 at lambda_s, decreasing, and 0 when the grain spans the slot.
constexpr double kFaxenSwitch = 0.6;

double faxen_series(double l) {
  const double l2 = l * l;
  const double l3 = l2 * l;
  return 1.0 - 1.004 * l + 0.418 * l3 + 0.21 * l3 * l - 0.169 * l3 * l2;
}

double faxen_series_derivative(double l) {
  const double l2 = l * l;
  return -1.004 + 3.0 * 0.418 * l2 + 4.0 * 0.21 * l2 * l - 5.0 * 0.169 * l2 * l2;
}

double faxen_parallel_walls(double l) {
  if (l <= kFaxenSwitch) {
    return faxen_series(l);
  }
  const double Ks = faxen_series(kFaxenSwitch);
  const double k = -faxen_series_derivative(kFaxenSwitch) * (1.0 - kFaxenSwitch) / Ks;
  return Ks * std::pow((1.0 - l) / (1.0 - kFaxenSwitch), k);
}

} // namespace

// Finite-Re wall factor. ASSUMPTION, not a published parallel-wall law: no finite-Re correlation
// for a sphere between parallel walls (Miyamura, Iwasaki & Ishii 1981, Int. J. Multiphase Flow
// 7, 41-46; Liu & Sharma 2005, SPE 96208) could be read and checked in this session. We keep
// Faxen's Stokes factor K(lambda) and weaken it with Re as
//   f_w = K(lambda)^m(Re),   m(Re) = alpha(Re) / 3.3,   alpha(Re) = (3.3 + 0.085 Re)/(1 + 0.1 Re),
// i.e. borrowing only the Re-dependence of the exponent of Di Felice's wall factor for a sphere
// in a cylindrical tube, f = ((1 - lambda)/(1 - 0.33 lambda))^alpha with
// (3.3 - alpha)/(alpha - 0.85) = 0.1 Re (Di Felice, R. 1996, "A relationship for the wall effect
// on the settling velocity of a sphere at any flow regime", Int. J. Multiphase Flow 22(3),
// 527-533; form from memory, not verified here). So m = 1 at Re -> 0 (Faxen exactly) and
// m -> 0.085/0.33 = 0.258 at Re -> inf: the retardation weakens with Re as the wake, not the
// viscous far field, carries the drag, but does not vanish. Replace it with a measured law
// (or the DEM) when one is available. lambda is clamped to [0, 1] (0 or less: no wall effect;
// 1 or more: the grain spans the slot, f_w = 0); Re_t < 0 is clamped to 0.
double wall_factor(double d_over_W, double Re_t) {
  const double l = std::clamp(d_over_W, 0.0, 1.0);
  if (l >= 1.0) {
    return 0.0;
  }
  const double K = faxen_parallel_walls(l);
  const double Re = std::max(Re_t, 0.0);
  const double m = (1.0 + (0.085 / 3.3) * Re) / (1.0 + 0.1 * Re);
  return std::pow(K, m);
}

// ---- friction and bed shear ----------------------------------------------------------------

// REF: Churchill, S. W. (1977), "Friction-factor equation spans all fluid-flow regimes",
// Chem. Eng. 84(24), 91-92 (Darcy form):
//   f = 8 [ (8/Re)^12 + (A + B)^-1.5 ]^(1/12),
//   A = [2.457 ln(1 / ((7/Re)^0.9 + 0.27 eps))]^16,  B = (37530/Re)^16.
// Checked against the MOOSE thermal-hydraulics implementation (Fanning form, 1/4 of this).
// Slot adaptation (project choice, docs/design.md sec. 2.2): the laminar term 8/Re is replaced by
// 12/Re so the laminar limit is 8 * 12/Re = 96/Re, the parallel-plate value on D_h = 2 W.
// Evaluated in logarithms: (12/Re)^12 and B overflow a double for Re below ~1e-25, so
//   ln f = ln 8 + (1/12) ln[ e^{12 ln(12/Re)} + e^{-1.5 ln(A + B)} ]
// is finite for any Re >= 1e-100 (smaller Re, and Re <= 0, are clamped there: f = 96/Re huge but
// finite). eps < 0 is clamped to 0.
namespace {
/// Churchill's two terms in logarithms (they span hundreds of decades): ln (12/Re)^12, the slot's
/// laminar term, and ln (A + B)^-1.5, the turbulent one.
std::pair<double, double> churchill_log_terms(double Re, double eps) {
  const double ln_Re = std::log(Re);
  const double ln_lam = 12.0 * (std::log(12.0) - ln_Re);
  const double a = 2.457 * std::log(1.0 / (std::pow(7.0 / Re, 0.9) + 0.27 * eps));
  const double ln_A = (a == 0.0) ? -kInf : 16.0 * std::log(std::fabs(a)); // even power
  const double ln_B = 16.0 * (std::log(37530.0) - ln_Re);
  return {ln_lam, -1.5 * log_add_exp(ln_A, ln_B)};
}
} // namespace

double slot_turbulent_share(double Re, double rel_roughness) {
  const auto [ln_lam, ln_turb] = churchill_log_terms(std::max(Re, kReFloor), std::max(rel_roughness, 0.0));
  return std::exp(ln_turb - log_add_exp(ln_lam, ln_turb));
}

double darcy_friction_slot(double Re, double rel_roughness) {
  Re = std::max(Re, kReFloor);
  const double eps = std::max(rel_roughness, 0.0);
  if (Re >= kChurchillMinReynolds && Re <= 1e15) {
    // Fast path (the ROM's right-hand side calls this per cell): integer powers by multiplication
    // in churchill_friction, where no term can overflow; same value to rounding.
    return churchill_friction(Re, eps, 96.0, Re).f;
  }
  const auto [ln_lam, ln_turb] = churchill_log_terms(Re, eps);
  return 8.0 * std::exp(log_add_exp(ln_lam, ln_turb) / 12.0);
}

// REF: Churchill, S. W. (1977), Chem. Eng. 84(24), 91-92, as in darcy_friction_slot above,
// with the laminar term (C / (8 Re))^12 so that f -> C / Re, and its derivatives in logarithms:
//   f = 8 S^(1/12), S = L + T, L = (C / 8 Re)^12, T = (A + B)^-1.5,
//   A = a^16, a = -2.457 ln u, u = (7/Re)^0.9 + 0.27 eps, B = (37530/Re_t)^16.
// Project's choice: Churchill's transition term B takes the Reynolds number Re_t of the whole
// channel, not the wall class's own: the transition is a state of the channel's flow, which the
// wall classes share. With B at each class's own Re, f rises with Re across 2100 < Re < 4000 and
// the partition has three roots there (found for 5 % of the (U, G) plane of the seed slot); with
// the channel's B a class's law falls with its Re wherever that Re exceeds ~10 (below, where
// Churchill's A vanishes at u = 1, it can rise, but the residual is far from 0 there: about -17)
// and rises with its roughness, and a scan found one root everywhere (G 1e-5..2 m, Re 1..1e8,
// six wall configurations; review). Equal classes (R_k = R) give Churchill's law unchanged.
// No term overflows for 1e-3 <= Re <= 1e15 and C <= 1e3 (largest: B ~ 1e121).
FrictionWithSlopes churchill_friction(double Re, double eps, double C, double Re_transition) {
  eps = std::max(eps, 0.0);
  if (Re < kChurchillMinReynolds) return {C / std::max(Re, 1e-300), -1.0, 0.0};
  Re = std::min(Re, 1e15);
  Re_transition = std::clamp(Re_transition, kChurchillMinReynolds, 1e15);
  const double r = C / (8.0 * Re), r2 = r * r, r4 = r2 * r2, L = r4 * r4 * r4;
  const double seven = std::exp(0.9 * (std::log(7.0) - std::log(Re))); // (7/Re)^0.9
  const double u = seven + 0.27 * eps;
  const double a = -2.457 * std::log(u);
  const double a2 = a * a, a4 = a2 * a2, a8 = a4 * a4, A = a8 * a8;
  const double b = 37530.0 / Re_transition, b2 = b * b, b4 = b2 * b2, b8 = b4 * b4, B = b8 * b8;
  const double AB = A + B;
  const double T = 1.0 / (AB * std::sqrt(AB));
  const double S = L + T;
  // dA/d ln u = 16 a^15 (-2.457); d ln u / d ln Re = -0.9 (7/Re)^0.9 / u, d ln u / d ln eps = 0.27 eps / u.
  const double dA_dlnu = -16.0 * 2.457 * (a8 * a4 * a2 * a);
  const double dAB_dlnRe = dA_dlnu * (-0.9 * seven / u); // B is held: it is the channel's
  const double dAB_dlneps = dA_dlnu * (0.27 * eps / u);
  const double dT = -1.5 * T / AB; // dT = dT * d(A + B)
  FrictionWithSlopes out{};
  out.f = 8.0 * std::exp(std::log(S) / 12.0);
  out.dlnf_dlnRe = (-12.0 * L + dT * dAB_dlnRe) / (12.0 * S);
  out.dlnf_dlneps = dT * dAB_dlneps / (12.0 * S);
  return out;
}

// REF: plane Poiseuille flow between parallel plates, f = 96/Re on D_h = 2W (e.g. White, F. M.,
// "Fluid Mechanics", McGraw-Hill, sec. 6.8, non-circular ducts). Re clamped at 1e-100.
double darcy_laminar_slot(double Re) { return 96.0 / std::max(Re, kReFloor); }

// REF: Blasius, H. (1913), "Das Aehnlichkeitsgesetz bei Reibungsvorgaengen in Fluessigkeiten",
// Forschungsheft 131, VDI: f = 0.316 Re^-0.25, smooth pipes, 4e3 < Re < 1e5. Re clamped at 1e-100.
double darcy_blasius(double Re) { return 0.316 * std::pow(std::max(Re, kReFloor), -0.25); }

// REF: Haaland, S. E. (1983), "Simple and explicit formulas for the friction factor in turbulent
// pipe flow", J. Fluids Eng. 105(1), 89-90: 1/sqrt(f) = -1.8 log10[(eps/3.7)^1.11 + 6.9/Re].
// Checked against an independent transcription. Turbulent only (Re > ~4e3); Re clamped at 1e-100,
// eps < 0 at 0.
double darcy_haaland(double Re, double rel_roughness) {
  Re = std::max(Re, kReFloor);
  const double eps = std::max(rel_roughness, 0.0);
  const double inv_sqrt_f = -1.8 * std::log10(std::pow(eps / 3.7, 1.11) + 6.9 / Re);
  return 1.0 / (inv_sqrt_f * inv_sqrt_f);
}

// ---- thresholds --------------------------------------------------------------------------

// REF: Ergun, S. (1952), "Fluid flow through packed columns", Chem. Eng. Prog. 48(2), 89-94.
// The seepage a friction-held packed face withstands (laws.hpp). Non-physical input gives NaN.
double face_holding_velocity(double d, double phi, double rho_s, double rho_f, double mu, double g, double tan_phi) {
  if (!(d > 0.0) || !(phi > 0.0 && phi < 1.0) || !(rho_s > rho_f) || !(rho_f > 0.0) || !(mu > 0.0) || !(g > 0.0) ||
      !(tan_phi > 0.0))
    return kNaN;
  // a U^2 + b U = P, the positive root in the cancellation-free form 2 P / (b + sqrt(b^2 + 4 a P)).
  const double porosity3 = std::pow(1.0 - phi, 3);
  const double a = 1.75 * rho_f * phi / (porosity3 * d);
  const double b = 150.0 * mu * phi * phi / (porosity3 * d * d);
  const double P = tan_phi * phi * (rho_s - rho_f) * g;
  return 2.0 * P / (b + std::sqrt(b * b + 4.0 * a * P));
}

// REF: Soulsby, R. L. (1997), "Dynamics of Marine Sands", Thomas Telford, London, sec. 4.
// D* = d (R g / nu^2)^(1/3). Non-physical input (nu <= 0, R < 0) gives NaN.
double dimensionless_diameter(double d, double R, double g, double nu) {
  if (!(nu > 0.0) || R < 0.0 || g < 0.0) {
    return kNaN;
  }
  return d * std::cbrt(R * g / (nu * nu));
}

// REF: Soulsby, R. L. & Whitehouse, R. J. S. (1997), "Threshold of sediment motion in coastal
// environments", Proc. Pacific Coasts and Ports '97, Christchurch, vol. 1, 149-154; also
// Soulsby (1997) "Dynamics of Marine Sands", Eq. 77:
//   theta_c = 0.30 / (1 + 1.2 D*) + 0.055 (1 - exp(-0.020 D*)).
// Checked against two codes citing Soulsby 1997 Eq. 77. (One of them, sedExnerFoam's
// Soulsby.C, has exp(+0.02 D*): a sign slip; the published form has the minus.) D* < 0 -> 0.
double critical_shields_soulsby(double Dstar) {
  const double D = std::max(Dstar, 0.0);
  return 0.30 / (1.0 + 1.2 * D) + 0.055 * (1.0 - std::exp(-0.020 * D));
}

// REF: the slope correction for flow along the line of greatest slope, theta_c(beta)/theta_c0 =
// sin(phi + beta)/sin(phi) (upslope positive): the force balance on a grain resting on a bed
// inclined along the flow; Soulsby (1997) "Dynamics of Marine Sands", Eq. 80 with psi = 0 (flow
// straight upslope), theta_c(beta)/theta_c0 = (sin beta + cos beta tan phi)/tan phi, which is the
// same expression (Eq. number from memory, not re-read in this session).
// Evaluated as cos(beta) (1 + tan(beta)/tan(phi)) = (1 + s/tan_phi)/sqrt(1 + s^2), s = tan(beta):
// exact 0 at s = -tan_phi, cheaper than the trigonometric form. Clamped at 0 below (a face
// steeper than phi downslope). Note: for beta + phi > 90 deg the factor decreases again with
// slope; that is what the formula says and it is kept. tan_phi <= 0 is invalid -> NaN.
double slope_factor(double slope, double tan_phi) {
  if (!(tan_phi > 0.0)) {
    return kNaN;
  }
  const double f = (1.0 + slope / tan_phi) / std::sqrt(1.0 + slope * slope);
  return std::max(f, 0.0);
}

// ---- bedload -----------------------------------------------------------------------------

// REF: Meyer-Peter, E. & Mueller, R. (1948), "Formulas for bed-load transport", Proc. 2nd
// Meeting IAHR, Stockholm, 39-64: q* = 8 (theta - 0.047)^1.5 with q* = q / sqrt(R g d^3); here
// with a free prefactor K and threshold theta_c, and the ramp (theta - theta_c)_+ replaced by
// softplus(theta - theta_c, width) so the Jacobian is continuous (docs/design.md sec. 2.3).
// Wong & Parker (2006, J. Hydraul. Eng. 132(11), 1159-1168) refit K = 3.97, theta_c = 0.0495.
double saltation_flux(double theta, double theta_c, double R, double g, double d, double K,
                      double width) {
  // The ramp's offset at theta = 0 is removed so that no flow moves no grains.
  const double s = std::max(softplus(theta - theta_c, width) - softplus(-theta_c, width), 0.0);
  return K * std::sqrt(R * g * d * d * d) * s * std::sqrt(s);
}

// REF: the seed paper's Eq. 27 (docs/design.md sec. 2.3.4, with the derivation):
// mass flux Q = rho_f^2/(2 rho_w eps g mu_m^2) sqrt((mu_m - mu_d)/(c d g))
// u*^4 of a sheared surface layer of thickness delta = rho_f u*^2/(mu_m rho_w eps g) with uniform
// shear rate sqrt((mu_m - mu_d) g/(c d)) (Bagnold-type rheology mu = mu_d + c gamma_dot^2 d/g),
// Q = rho_w eps gamma_dot delta^2 / 2; divided by rho_w for a volume flux, times K_c.
// mu_m <= mu_d gives 0 (no yielding layer). Non-physical parameters give NaN.
double creep_coefficient(const CreepParams& p) {
  if (!(p.mu_m > p.mu_d)) {
    return 0.0;
  }
  if (!(p.rho_f > 0.0 && p.rho_w > 0.0 && p.eps > 0.0 && p.g > 0.0 && p.mu_m > 0.0 &&
        p.c > 0.0 && p.d > 0.0 && p.K_c >= 0.0)) {
    return kNaN;
  }
  const double ratio = p.rho_f / p.rho_w;
  return p.K_c * ratio * ratio / (2.0 * p.eps * p.g * p.mu_m * p.mu_m) *
         std::sqrt((p.mu_m - p.mu_d) / (p.c * p.d * p.g));
}

double creep_flux(double u_star, const CreepParams& p) {
  const double u2 = u_star * u_star;
  return creep_coefficient(p) * u2 * u2;
}

// ---- resuspension ------------------------------------------------------------------------

// REF: Garcia, M. & Parker, G. (1991), "Entrainment of bed sediment into suspension",
// J. Hydraul. Eng. 117(4), 414-435, their proposed entrainment relation (equation number not
// re-checked in this session):
//   E_s = A Z^5 / (1 + (A/0.3) Z^5), A = 1.3e-7, Z = (u*/w_s) Re_p^0.6 (for Re_p > 2.36; the paper
// uses Z = 0.586 (u*/w_s) Re_p^1.23 below that, which the caller forms if needed).
// Checked against an independent implementation (turbidity-current code citing GP1991).
// Evaluated as 0.3 s/(1 + s), s = (A/0.3) Z^5, with s capped so Z^5 cannot overflow to inf/inf.
// Z <= 0 gives 0.
double garcia_parker_entrainment(double Z) { return garcia_parker_entrainment(Z, 1.3e-7); }

double garcia_parker_entrainment(double Z, double A) {
  if (!(Z > 0.0)) {
    return (Z <= 0.0) ? 0.0 : Z; // NaN propagates
  }
  if (Z > 1e40) { // s > 1e193: E_s = 0.3 to machine precision
    return 0.3;
  }
  const double Z2 = Z * Z;
  const double s = (A / 0.3) * Z2 * Z2 * Z;
  return 0.3 * s / (1.0 + s);
}

// REF: Rouse, H. (1937), "Modern conceptions of the mechanics of fluid turbulence", Trans. ASCE
// 102, 463-543: equilibrium suspension profile c(z)/c_b = [((1 - zeta)/zeta) (b/(1 - b))]^P,
// zeta = z / depth, reference level b, Rouse number P = w_s / (kappa u*). The ratio of the
// reference (near-bed) concentration to the depth average over [b, 1] is
//   r0(P) = 1 / I(P),  I(P) = integral_b^1 [((1 - zeta)/zeta) (b/(1 - b))]^P dzeta,
// the factor Garcia & Parker (1991) and Parker (1982) use to relate depth-averaged suspension to
// entrainment at the bed. b = 0.05 as in Garcia & Parker. Limits: r0(0) = 1/(1 - b);
// r0(1) = (1 - b) / (b (ln(1/b) - 1 + b)) (closed form, used in the tests).
double rouse_integral(double P, double b) {
  // zeta = b^(1 - s), s in [0, 1] (log-spaced: the integrand varies fastest near b); Simpson.
  constexpr int n = 200; // even
  const double lnb = std::log(b), k = b / (1.0 - b);
  auto f = [&](double s) {
    const double zeta = std::exp(lnb * (1.0 - s));
    const double base = (1.0 - zeta) / zeta * k;
    const double val = base > 0.0 ? std::exp(P * std::log(base)) : (P == 0.0 ? 1.0 : 0.0);
    return val * zeta * (-lnb); // d zeta = zeta (-ln b) ds
  };
  double sum = f(0.0) + f(1.0);
  for (int i = 1; i < n; ++i) sum += (i % 2 ? 4.0 : 2.0) * f(static_cast<double>(i) / n);
  return sum / (3.0 * n);
}

double rouse_profile_factor(double P) {
  // Tabulated once (ln r0 on a uniform grid in P): the RHS calls this per
  // cell. Beyond P_max the grains stay at the bed; r0 is held there (entrainment is ~0 anyway).
  constexpr double b = 0.05, dP = 0.05, P_max = 15.0;
  constexpr int nodes = static_cast<int>(P_max / dP) + 1;
  static const std::vector<double> ln_r0 = [] {
    std::vector<double> t(nodes);
    for (int i = 0; i < nodes; ++i) t[i] = -std::log(rouse_integral(i * dP, b));
    return t;
  }();
  if (std::isnan(P)) return P; // a NaN must not become a table index
  // Catmull-Rom cubic in ln r0: C1 in P, so the Jacobian CVODE sees has no jumps.
  const double x = std::clamp(P, 0.0, P_max) / dP;
  const int i = std::min(static_cast<int>(x), nodes - 2);
  const double w = x - i;
  const double p0 = ln_r0[std::max(i - 1, 0)], p1 = ln_r0[i], p2 = ln_r0[i + 1];
  const double p3 = ln_r0[std::min(i + 2, nodes - 1)];
  const double m1 = 0.5 * (p2 - p0), m2 = 0.5 * (p3 - p1);
  const double w2 = w * w, w3 = w2 * w;
  return std::exp((2 * w3 - 3 * w2 + 1) * p1 + (w3 - 2 * w2 + w) * m1 + (-2 * w3 + 3 * w2) * p2 + (w3 - w2) * m2);
}

} // namespace propdune::closures
