#pragma once
// Hertz-Mindlin (no-slip) contact law with restitution damping, a Coulomb-limited tangential
// spring and rolling resistance; the corrected forms of the seed's Eqs 12-23 (Energies 2020, 13,
// 2099), see docs/design.md section 3.1.
//
//   normal      F_n = (4/3) E* sqrt(R*) d^{3/2} - eta_n v_n,   1/R* = 1/R1 + 1/R2 (Eq. 14 corrected)
//               S_n = 2 E* sqrt(R* d),  eta_n = 2 sqrt(5/6) |beta| sqrt(S_n m*)       (Eqs 15-18)
//               beta = ln e / sqrt(ln^2 e + pi^2)                                     (Eq. 17)
//               The damping opposes the relative normal motion (the printed sign of Eq. 15 with
//               beta < 0 would pull approaching grains together). With eta_n ~ d^{1/4} the
//               restitution is independent of the impact speed and equals e (tests/test_dem_engine.cpp,
//               "binary head-on collision returns the restitution coefficient").
//   tangential  S_t = 8 G* sqrt(R* d), 1/G* = (2 - nu1)/G1 + (2 - nu2)/G2 (Eq. 21 corrected: nu,
//               not nu^2), F_t = -S_t xi - eta_t v_t, eta_t = 2 sqrt(5/6)|beta| sqrt(S_t m*)
//               (Eq. 22 corrected: S_t, not S_n); |F_t| <= mu_s F_n, the spring xi truncated to
//               -F_t / S_t while sliding. xi is kept per contact across steps and rotated into the
//               current tangent plane each step (magnitude preserved).
//   rolling     constant directional torque (Eq. 23): M_r = -mu_r F_n R_r w_r / |w_r|, w_r the
//               relative angular velocity with its twist (normal) part removed; R_r = 2 R* for a
//               grain pair (= R for equal grains, the seed's "distance from the centre to the contact
//               point", and equal and opposite on both grains so angular momentum is conserved) and
//               R for a grain on a wall. At rest it is a static torque, as the tangential spring
//               holds a static force: each step the contact's torque of the last step (kept in the
//               rolling history, from body 1's side) is corrected by kCdtRestGain times the torque
//               that stops w_r within the step, -w_r / (dt inv_I); while that stays within
//               mu_r F_n R_r the contact holds, beyond it the grain rolls under Eq. 23 exactly.
//               (A per-contact cap min(mu_r F_n R_r, |w_r| / (dt inv_I)) without the kept torque,
//               the previous form, is a viscous torque at rest: it carries a load T only at
//               w_r = T dt inv_I, and a settled bed crept at 1.4e-5 m/s; the uncapped law chatters
//               at rest: Ai et al. 2011 on model A, and LIGGGHTS' cdt.) The rolling history
//               costs 24 B per list pair. Alternative: elastic-plastic spring-dashpot (Ai et al.
//               2011, model C): k_r = 2.25 S_n mu_r^2 R_r^2, M_k -= k_r w_r dt limited to mu_r F_n R_r,
//               viscous part -C_r w_r (C_r = 2 eta_r sqrt(I_r k_r)) only while the spring is elastic.
//   twisting    none: a grain spinning about the contact normal keeps spinning (nothing in the
//               seed's model resists it). "At rest" is therefore judged on translational motion and
//               rolling, never on the total kinetic energy (see dem/system.hpp, rest_state()).
//
// REF: Tsuji, Tanaka & Ishida (1992) Powder Technol. 71, 239 (damping of the Hertz contact).
// REF: Mindlin & Deresiewicz (1953) J. Appl. Mech. 20, 327 (no-slip tangential stiffness).
// REF: Ai, Chen, Rotter & Ooi (2011) Powder Technol. 206, 269 (rolling resistance models; the
//      constant directional torque oscillates at rest).
// REF: Wensrich & Katterfeld (2012) Powder Technol. 217, 409 (rolling friction as particle shape).
#include <algorithm>
#include <numbers>
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry> // cross products

namespace propdune::dem {

using Vec3 = Eigen::Vector3d;

enum class RollingModel { none, constant_torque, epsd };

/// Coefficients of one pair of materials (grain-grain or grain-wall), derived once.
struct PairCoefficients {
  double E_star = 0;       // effective Young's modulus, Pa (Eq. 13)
  double G_star = 0;       // effective shear modulus, Pa (Eq. 21 corrected)
  double damping = 0;      // 2 sqrt(5/6) |beta|, beta from the restitution (Eq. 17)
  double tangential_damping = 0; // damping sqrt(S_t / S_n) = damping sqrt(4 G* / E*): eta_t over sqrt(S_n m*)
  double mu_s = 0;         // static (Coulomb) friction
  double mu_r = 0;         // rolling friction
  double rolling_viscous = 0.3; // eta_r of the EPSD model (Ai et al. 2011)
};

/// The two bodies of one contact, as the kernel sees them (body 2 may be a wall: inv_m2 = 0).
struct ContactGeometry {
  Vec3 n;          // unit normal from body 2 to body 1
  double overlap;  // d > 0
  double R_eff;    // R*, m
  double m_eff;    // m*, kg
  double arm1;     // distance from the centre of body 1 to the contact point, m
  double arm2;     // same for body 2 (0 for a wall)
  double R_roll;   // lever of the rolling torque, m
  double inv_I;    // 1/I1 + 1/I2 (rolling cap), 1/(kg m^2)
  double I_roll;   // equivalent rolling inertia of the pair (EPSD damping), kg m^2; set for EPSD only
};

/// Result of one contact evaluation, on body 1 (body 2 receives -force, torque2).
struct ContactResult {
  Vec3 force;
  Vec3 torque1;
  Vec3 torque2;
  double normal_force; // F_n >= 0 (for diagnostics and the rolling law)
};

/// Hertz normal force constant: F = k d^{3/2}, k = (4/3) E* sqrt(R*).
inline double hertz_k(double E_star, double R_eff) { return 4.0 / 3.0 * E_star * std::sqrt(R_eff); }

/// beta of Eq. 17, < 0 for e < 1 (0 for e = 1).
inline double restitution_beta(double e) {
  const double l = std::log(e);
  return l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}

/// The factor of the EPSD model's rolling stiffness, k_r = 2.25 S_n mu_r^2 R_r^2 (Ai et al. 2011,
/// model C, as they give it).
inline constexpr double kEpsdRollingStiffnessFactor = 2.25;

/// Relative motion at a contact: of body 1's contact point with respect to body 2's, and
/// w1 - w2. Two estimates: `mid` from the half-step velocities of velocity Verlet (exactly the
/// displacement over the step / dt: it increments the springs and feeds the tangential damping)
/// and `end` predicted at the end of the step (v_half + a dt/2: it feeds the normal damping,
/// which otherwise lags half a step, so that a binary impact at e = 0.1 resolved in 100 steps
/// rebounds 2.5 % too slowly; and it gives the rolling law its direction).
struct RelativeMotion {
  Vec3 v_mid, w_mid, v_end, w_end;
};

/// Gain of the constant-torque law's rest branch: each step a contact corrects its static torque
/// by this fraction of the torque that would stop its relative rolling within the step,
/// w_r / (dt inv_I). The rest state is exact whatever the gain. One contact's correction
/// converges for a gain g < 2 (the step map's eigenvalues have |lambda|^2 = 1 - g/2); a grain
/// whose contacts all correct the same spin sees about the sum of their gains, so 0.25 keeps a
/// grain with up to ~8 contacts stable while settling within ~20 steps.
inline constexpr double kCdtRestGain = 0.25;

// The kernel is called from the engine's innermost loop at two sites (grain pairs, grain-wall);
// left to itself GCC keeps it out of line, and the call with its argument structs passed in
// memory costs 6-7 % of a whole step of the settled-bed benchmark.
#if defined(__GNUC__)
#define PROPDUNE_DEM_INLINE [[gnu::always_inline]] inline
#else
#define PROPDUNE_DEM_INLINE inline
#endif

/// Rotates a per-contact history vector into the current tangent plane, keeping its length.
PROPDUNE_DEM_INLINE void keep_in_tangent_plane(Vec3& h, const Vec3& n) {
  const double h2 = h.squaredNorm();
  if (h2 > 0) {
    h -= h.dot(n) * n;
    const double l2 = h.squaredNorm();
    if (l2 > 0) h *= std::sqrt(h2 / l2);
  }
}

/// One contact: updates the tangential spring `xi` and the rolling torque `mk` (EPSD, CDT),
/// both kept from body 1's side, and returns forces and torques.
template <RollingModel Rolling>
PROPDUNE_DEM_INLINE ContactResult hertz_mindlin(const PairCoefficients& c, const ContactGeometry& g, const RelativeMotion& rel,
                                   double dt, Vec3& xi, Vec3& mk) {
  const Vec3& n = g.n;
  const double vn = rel.v_end.dot(n);
  // Tangential: springs and damping from the half-step velocity. The end-of-step estimate, which
  // makes the normal restitution exact, destabilises the tangential-rotational mode of a small
  // grain (its effective inertia is 2/7 m): a grain rolling between two plates then chatters.
  const Vec3 vt_mid = rel.v_mid - rel.v_mid.dot(n) * n;
  const Vec3& vt = vt_mid;
  const double sqrt_Rd = std::sqrt(g.R_eff * g.overlap);
  const double S_n = 2.0 * c.E_star * sqrt_Rd; // Hertz normal stiffness (file header)
  const double S_t = 8.0 * c.G_star * sqrt_Rd; // Mindlin no-slip tangential stiffness (file header)
  // Normal: Hertz spring (k d^{3/2} = (2/3) S_n d) and restitution damping opposing v_n.
  // eta_n = damping sqrt(S_n m*); eta_t = damping sqrt(S_t m*), the same root times the pair's
  // constant sqrt(S_t / S_n) (one square root per contact fewer).
  const double sqrt_Sn_m = std::sqrt(S_n * g.m_eff);
  double fn = (2.0 / 3.0) * S_n * g.overlap - c.damping * sqrt_Sn_m * vn;
  // Tangential spring: rotate the history into the current tangent plane, keeping its length.
  const double xi2 = xi.squaredNorm();
  if (xi2 > 0) {
    xi -= xi.dot(n) * n;
    const double l2 = xi.squaredNorm();
    if (l2 > 0) xi *= std::sqrt(xi2 / l2);
  }
  xi += vt_mid * dt;
  Vec3 ft = -S_t * xi - (c.tangential_damping * sqrt_Sn_m) * vt;
  const double fn_pos = std::max(fn, 0.0);
  const double ft2 = ft.squaredNorm();
  const double ft_max = c.mu_s * fn_pos;
  if (ft2 > ft_max * ft_max) { // Coulomb: slide, truncate the spring to the limit force
    ft *= ft_max / std::sqrt(ft2);
    xi = -ft / S_t;
  }
  ContactResult r;
  r.force = fn * n + ft;
  r.normal_force = fn_pos;
  // Tangential force acts at the contact point: arm -arm1 n on body 1, +arm2 n on body 2.
  const Vec3 nxft = n.cross(ft);
  r.torque1 = -g.arm1 * nxft;
  r.torque2 = -g.arm2 * nxft; // (arm2 n) x (-ft)
  if constexpr (Rolling == RollingModel::constant_torque) {
    if (c.mu_r > 0) {
      const Vec3 wr = rel.w_end - rel.w_end.dot(n) * n;
      keep_in_tangent_plane(mk, n);
      // At rest: the torque of the last step corrected by the one that stops the relative rolling
      // (a static torque, as the tangential spring holds a static force); rolling, once that
      // exceeds mu_r F_n R_r: the constant torque of Eq. 23, opposing w_r.
      const double m_max = c.mu_r * fn_pos * g.R_roll;
      const Vec3 hold = mk - (kCdtRestGain / (dt * g.inv_I)) * wr;
      const double hold2 = hold.squaredNorm();
      if (hold2 <= m_max * m_max) mk = hold;
      else {
        const double wr_norm = wr.norm();
        mk = wr_norm > 0 ? Vec3((-m_max / wr_norm) * wr) : Vec3((m_max / std::sqrt(hold2)) * hold);
      }
      r.torque1 += mk;
      r.torque2 -= mk;
    }
  } else if constexpr (Rolling == RollingModel::epsd) {
    const Vec3 wr = rel.w_end - rel.w_end.dot(n) * n;
    const Vec3 wr_mid = rel.w_mid - rel.w_mid.dot(n) * n;
    keep_in_tangent_plane(mk, n); // the spring torque perpendicular to n, with its magnitude
    const double k_r = kEpsdRollingStiffnessFactor * S_n * c.mu_r * c.mu_r * g.R_roll * g.R_roll;
    mk -= k_r * dt * wr_mid;
    const double m_max = c.mu_r * fn_pos * g.R_roll;
    const double mk_norm = mk.norm();
    Vec3 tr = mk;
    if (mk_norm > m_max) { // plastic: full mobilisation, no viscous part
      mk *= m_max / mk_norm;
      tr = mk;
    } else {
      tr -= c.rolling_viscous * 2.0 * std::sqrt(g.I_roll * k_r) * wr; // C_r = eta_r 2 sqrt(I_r k_r)
    }
    r.torque1 += tr;
    r.torque2 -= tr;
  } else {
    (void)mk;
  }
  return r;
}

} // namespace propdune::dem
