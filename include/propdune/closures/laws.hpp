#pragma once
// The closure laws of the ROM as free functions of SI quantities (no state, no allocation):
// they sit in the ROM's right-hand side, which is a hot path. Each law has a REF: in laws.cpp.
//
// Conventions: fluxes are volume fluxes of grains per unit aperture (m^2/s) along +x;
// Shields number theta = tau_b / ((rho_s - rho_f) g d); R = rho_s / rho_f - 1.

namespace propdune::closures {

// ---- smooth switches (so CVODE's Newton iteration sees a continuous Jacobian) --------------

/// softplus_w(x) = w ln(1 + exp(x / w)): -> max(x, 0) as w -> 0, C-infinity, overflow-safe.
double softplus(double x, double width);

/// The excess of a bank face over repose that drives its avalanche flux: exactly 0 for
/// excess e <= 0 (a granular face at or below its static angle does not flow), rising as a C2
/// ramp over 0 < e < 2w (2w (t^3 - t^4 / 2), t = e / 2w), then e - w. A face fed at flux q stands
/// where K ramp(e) = q: at least at repose, and w + q / K above it once fed faster than K w.
/// (A softplus, C-infinity but positive everywhere, let an unfed face creep below repose: at
/// w = 0.05 it carries K w ln 2 at repose itself; docs/design.md 2.3.5.)
double avalanche_ramp(double excess, double width);

// ---- settling ------------------------------------------------------------------------------

enum class DragCurve {
  schiller_naumann, // C_D = 24/Re (1 + 0.15 Re^0.687), Re < 1000; 0.44 above (seed Eq. 26)
  brown_lawler,     // C_D = 24/Re (1 + 0.150 Re^0.681) + 0.407 / (1 + 8710/Re), Re < 2e5
  clift_grace_weber // the piecewise "standard drag curve" of Clift, Grace & Weber (1978) Table 5.2
};

/// Drag coefficient of a sphere at particle Reynolds number Re (> 0).
double drag_coefficient(double Re, DragCurve curve);

/// Terminal velocity (m/s) of a sphere of diameter d (m), density rho_s, in a fluid (rho_f,
/// dynamic viscosity mu) under gravity g: solves C_D(Re) Re^2 = (4/3) Ar with the bracketing
/// root finder brent_root (core/root_find.hpp), Ar = R g d^3 / nu^2 (Archimedes number). Throws outside
/// Re_p 1e-9 .. 2e5 (Brown-Lawler's range, below the drag crisis).
double terminal_velocity(double d, double rho_s, double rho_f, double mu, double g,
                         DragCurve curve);

/// Richardson-Zaki exponent n(Re_t) as the smooth fit of Rowe (1987):
/// n = (4.7 + 0.41 Re^0.75) / (1 + 0.175 Re^0.75); limits 4.7 (Re->0) and 2.34 (Re->inf).
double richardson_zaki_exponent(double Re_t);

/// Hindered settling factor F(c) = (1 - c)^n (Richardson & Zaki 1954), c clamped to [0, 1).
double hindered_settling_factor(double c, double n);

/// Wall factor f_w = v / v_t for a sphere of diameter d settling midway between parallel walls
/// a distance W apart (lambda = d / W < 1). Stokes limit: Faxen series; at finite Re_t the
/// retardation weakens (see laws.cpp for the form and reference).
double wall_factor(double d_over_W, double Re_t);

// ---- friction and bed shear ---------------------------------------------------------------

/// Darcy friction factor for flow between parallel walls, all regimes, smooth in Re:
/// Churchill (1977) with its laminar term rescaled to the slot's 96/Re. Re on the hydraulic
/// diameter D_h, rel_roughness = k_s / D_h.
double darcy_friction_slot(double Re, double rel_roughness);
/// The turbulent share of darcy_friction_slot's blend, T / (L + T) with L = (12/Re)^12 its laminar
/// and T = (A + B)^-1.5 its turbulent term: ~0 below Re ~ 2000, ~1 above ~ 4000 (Churchill's
/// transition). The bedload cell weights its eddy viscosity by it (cfd/column_flow.hpp).
double slot_turbulent_share(double Re, double rel_roughness);
/// Churchill's (1977) law with the laminar constant C (f -> C / Re: 64 in a round pipe as
/// Churchill wrote it, 96 between parallel plates), its transition term at the Reynolds number
/// Re_transition (= Re for Churchill's own law; the bank's friction partition passes the
/// channel's, closures/bed_shear.hpp), and its logarithmic derivatives at fixed Re_transition.
/// For 1e-3 <= Re <= 1e15 (below: the laminar C / Re; above: clamped); the one evaluation of
/// Churchill's algebra in propdune (darcy_friction_slot's fast path is C = 96).
struct FrictionWithSlopes {
  double f;
  double dlnf_dlnRe;
  double dlnf_dlneps; // 0 at eps = 0
};
FrictionWithSlopes churchill_friction(double Re, double rel_roughness, double laminar_constant,
                                      double Re_transition);
/// Laminar slot flow: 96 / Re.
double darcy_laminar_slot(double Re);
/// Blasius, smooth turbulent: 0.316 Re^-0.25 (4e3 < Re < 1e5).
double darcy_blasius(double Re);
/// Haaland (1983), turbulent with roughness: 1/sqrt(f) = -1.8 log10[(eps/3.7)^1.11 + 6.9/Re].
double darcy_haaland(double Re, double rel_roughness);

// ---- thresholds ---------------------------------------------------------------------------

/// Dimensionless grain diameter D* = d (R g / nu^2)^(1/3).
double dimensionless_diameter(double d, double R, double g, double nu);
/// Critical Shields number on a flat bed, Soulsby & Whitehouse (1997):
/// 0.30 / (1 + 1.2 D*) + 0.055 (1 - exp(-0.020 D*)).
double critical_shields_soulsby(double Dstar);
/// Slope correction of the threshold for flow along x over a bed of slope dh/dx = slope,
/// friction angle phi (tan_phi = tan(phi)): theta_c(beta)/theta_c0 = sin(phi + beta) / sin(phi),
/// beta = atan(slope) (upslope flow, slope > 0, raises it; it vanishes on a downslope at the
/// friction angle). Clamped at 0 below.
double slope_factor(double slope, double tan_phi);

/// Superficial velocity (m/s) of a horizontal seepage that a packed bank's face withstands: where
/// Ergun's pressure gradient (Ergun 1952, Chem. Eng. Prog. 48(2) 89)
///   150 mu phi^2 U / ((1 - phi)^3 d^2) + 1.75 rho_f phi U^2 / ((1 - phi)^3 d)
/// equals the friction-held submerged weight tan(phi_r) phi (rho_s - rho_f) g of the bank (solid
/// fraction phi). A velocity inlet (a choked perforation, a vertical well's line source) that must
/// pass faster than this through a bank piled against it pushes the bank away: the bank cannot
/// block it (docs/design.md section 2.3.9). NaN for non-physical input.
double face_holding_velocity(double d, double phi, double rho_s, double rho_f, double mu, double g, double tan_phi);

// ---- bedload ------------------------------------------------------------------------------

/// Saltation (Meyer-Peter & Mueller form): q = K sqrt(R g d^3) s^1.5 with the smooth ramp
/// s = softplus(theta - theta_c) - softplus(-theta_c) (so that q = 0 at theta = 0).
/// `width` is the softplus width in Shields units.
double saltation_flux(double theta, double theta_c, double R, double g, double d, double K,
                      double width);

/// Creep-layer flux of the seed's Eq. 27 as a volume flux (m^2/s):
///   q = K_c rho_f^2 / (2 rho_w^2 eps g mu_m^2) sqrt((mu_m - mu_d)/(c d g)) u*^4
/// where rho_w is the density that weighs the layer: rho_s in the paper (aeolian form),
/// rho_s - rho_f for a submerged layer. mu_m > mu_d required (else 0).
struct CreepParams {
  double K_c;     // prefactor (1 in the paper)
  double rho_f;   // kg/m^3
  double rho_w;   // kg/m^3, weighing density (rho_s or rho_s - rho_f)
  double eps;     // solid fraction of the creep layer
  double mu_m;    // quasi-static friction of the layer
  double mu_d;    // dynamic friction of the layer
  double c;       // rheology constant, 1.5
  double d;       // m
  double g;       // m/s^2
};
/// The u*-independent part of Eq. 27: q = creep_coefficient(p) * u*^4 (units s^3/m^2).
double creep_coefficient(const CreepParams& p);
double creep_flux(double u_star, const CreepParams& p);

// ---- resuspension -------------------------------------------------------------------------

/// von Karman constant kappa of the logarithmic velocity profile, 0.41 (the value of Garcia &
/// Parker 1991 and of Soulsby 1997, "Dynamics of Marine Sands", sec. 3); enters the Rouse number
/// P = w_s / (kappa u*). The one kappa of propdune.
inline constexpr double von_karman = 0.41;

/// Garcia & Parker (1991) dimensionless entrainment E_s = A Z^5 / (1 + (A/0.3) Z^5),
/// A = 1.3e-7, Z = (u*/w_s) Re_p^0.6, Re_p = sqrt(R g d) d / nu. The entrainment volume flux
/// per bed area is w_s E_s.
double garcia_parker_entrainment(double Z);
/// Same with the coefficient A given (a closure-set value).
double garcia_parker_entrainment(double Z, double A);

/// Rouse profile: ratio r0 = c_b / c_mean of the near-bed (reference level b = 0.05 depth) to
/// the depth-averaged concentration of an equilibrium suspension of Rouse number
/// P = w_s / (kappa u*). r0(0) = 1/(1 - b); grows without bound with P (Rouse 1937).
double rouse_profile_factor(double P);
/// The integral behind it, I(P, b) = 1 / r0, by Simpson's rule (for tests and tables).
double rouse_integral(double P, double b);

} // namespace propdune::closures
