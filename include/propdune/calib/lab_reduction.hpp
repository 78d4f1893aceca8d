#pragma once
// Lab data reduction of the seed paper's calibration tests (Energies 2020, 13(8), 2099,
// section 2): raw measurements in, interaction parameters out. SI inside: lengths in m, speeds
// in m/s, forces in N, angles in rad; every function states its units.
//
//  test (seed section)          equation                                   function
//  bounce on a 45 deg plate     Eq. 2  V0 = sqrt(2 g H)                     impact_speed
//    (2.1.3)                    Eq. 3  Vx^2 = g S1 S2 (S1 - S2) /           reduce_bounce
//                                             (2 (H1 S2 - H2 S1))
//                                      Vy = H1 Vx / S1 - g S1 / (2 Vx)
//                               Eq. 4  e = |V| cos(45deg + atan(Vy/Vx)) /   restitution_eq4
//                                          (V0 sin 45deg)
//                               general plate angle theta (derived here):   restitution_normal
//                                      e = (Vx sin theta - Vy cos theta) / (V0 cos theta)
//                               slickwater: e_sw = 0.4 e_air (refs 34-36)   slickwater_restitution
//  tilt test (2.1.1)            mu_s = tan(alpha)                          static_friction_from_tilt
//  plate test (2.1.2)           Eq. 1  mu_r = F_s / (2 F_n) (as printed)   rolling_friction_eq1
//                               torque balance: mu_r = F_s / F_n           rolling_friction_torque_balance
//  collapse test (2.2 (1))      Eq. 5  alpha = atan(H / L)                 repose_angle
//  sieve groups (2.2 (2))       Eq. 6  d_a = 0.9525 d_s + 0.1253 (mm)      reduce_sieve (reuses
//                                                                          core/proppant_size.hpp)
//
// Bounce-test conventions (seed Fig. 4): x horizontal, pointing from plate (a) towards where the
// particle lands; vertical distances and the vertical velocity Vy are positive DOWNWARD (the
// seed's sign: H_i = Vy t_i + g t_i^2 / 2). The particle falls vertically from height H onto
// plate (a), inclined at theta to the horizontal and descending towards +x; it rebounds and lands
// on the horizontal plate (b), placed in turn H1 and H2 below the collision point, at horizontal
// distances S1 and S2 from it. With the plate's unit tangent t = (cos theta, -sin theta) and
// normal n = (sin theta, cos theta) (x, y-up components), the incoming velocity (0, -V0) has
// normal component V0 cos theta (into the plate) and tangential V0 sin theta; the rebound
// (Vx, -Vy) has normal Vx sin theta - Vy cos theta and tangential Vx cos theta + Vy sin theta.
// The coefficient of restitution is the ratio of the normal components (seed 2.1.3). With
// phi = atan(Vy / Vx) the rebound angle below the horizontal, the normal rebound component is
// |V| sin(theta - phi); at theta = 45 deg, sin(45 - phi) = cos(45 + phi) and cos 45 = sin 45, so
// the general form is exactly Eq. 4. (Eq. 4's denominator "V0 sin 45" generalises to
// V0 cos theta, not V0 sin theta: the two agree only at 45 deg.)
//
// Rolling-friction physics note (plate test, seed Fig. 3). A sphere of radius R rolls between two
// plates; each contact carries a normal force F_n and a tangential force F_s (equal at both
// contacts by the horizontal force balance), and resists rolling with a torque mu_r F_n R (the
// DEM convention: rolling-resistance torque = mu_r x normal force x radius). The two tangential
// forces turn the sphere the same way, so at the onset of rolling the torque balance about its
// centre is 2 F_s R = 2 mu_r F_n R, i.e. mu_r = F_s / F_n. The seed's Eq. 1, mu_r = F_s / (2 F_n),
// is half of that. Both are provided: rolling_friction_eq1 (as printed, the convention of the
// seed's Table 1 values) and rolling_friction_torque_balance. F_s and F_n are per contact: with n
// particles under the upper plate (3 in the seed) the sensor reads n F_s and the plate's weight
// is shared as n F_n (plate_test_contact_forces).
#include <iosfwd>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

#include "propdune/core/contact_defaults.hpp"
#include "propdune/core/proppant_size.hpp"
#include "propdune/core/units.hpp"

namespace propdune::calib {

/// 45 deg in rad: the seed's plate angle for the bounce test.
inline constexpr double seed_plate_angle = std::numbers::pi / 4.0;

// ---- 1. Coefficient of restitution: bounce test (seed 2.1.3, Eqs 2-4) -------------------------

/// Impact speed after a free fall from height H (m) under gravity g (m/s^2): V0 = sqrt(2 g H)
/// (m/s), seed Eq. 2. Throws InputError unless H > 0 and g > 0 (finite).
double impact_speed(double H, double g = units::g_standard);

/// The raw measurements of one bounce test. All lengths in m.
struct BounceMeasurement {
  double H = 0;                            // m, drop height above the collision point on plate (a)
  double H1 = 0;                           // m, plate (b) position 1: depth below the collision point
  double H2 = 0;                           // m, plate (b) position 2: depth below the collision point
  double S1 = 0;                           // m, horizontal distance to the landing mark at H1
  double S2 = 0;                           // m, horizontal distance to the landing mark at H2
  double plate_angle = seed_plate_angle;   // rad, plate (a) to the horizontal, in (0, pi/2)
  double g = units::g_standard;            // m/s^2
};

/// What the bounce test gives. Velocities in m/s, angles in rad.
struct BounceReduction {
  double V0 = 0;               // m/s, impact speed (Eq. 2)
  double Vx = 0;               // m/s, horizontal rebound velocity, towards plate (b) (Eq. 3)
  double Vy = 0;               // m/s, vertical rebound velocity, positive DOWNWARD (Eq. 3)
  double speed = 0;            // m/s, |V| = sqrt(Vx^2 + Vy^2)
  double rebound_angle = 0;    // rad, below the horizontal: atan(Vy / Vx)
  double normal_in = 0;        // m/s, V0 cos theta (into the plate)
  double normal_out = 0;       // m/s, Vx sin theta - Vy cos theta (away from the plate)
  double tangential_in = 0;    // m/s, V0 sin theta (down the plate)
  double tangential_out = 0;   // m/s, Vx cos theta + Vy sin theta (down the plate)
  double e = 0;                // normal coefficient of restitution, normal_out / normal_in
  double tangential_ratio = 0; // tangential_out / tangential_in (1: no tangential loss)
};

/// Reduce one bounce test: Eq. 2, Eq. 3 and the general form of Eq. 4 at m.plate_angle.
/// Throws InputError naming the quantity, its value and the reason when a length is not a
/// finite number > 0, H1 == H2, the plate angle is outside (0, 90) deg, Eq. 3 has no real
/// solution (radicand <= 0: H1 S2 == H2 S1, or the marks are inconsistent, e.g. the lower plate
/// position has the shorter throw), the rebound leaves into the plate (e <= 0), or e > 1.
BounceReduction reduce_bounce(const BounceMeasurement& m);

/// The seed's Eq. 4 as printed (plate at 45 deg): e = |V| cos(45 deg + atan(Vy/Vx)) /
/// (V0 sin 45 deg). Vx, Vy (Vy positive downward) and V0 in m/s; requires Vx > 0 and V0 > 0.
double restitution_eq4(double Vx, double Vy, double V0);

/// General plate angle theta (rad): e = (Vx sin theta - Vy cos theta) / (V0 cos theta), the
/// rebound normal velocity over the impact normal velocity; equals restitution_eq4 at 45 deg.
/// Velocities in m/s (Vy positive downward); requires V0 > 0, theta in (0, pi/2).
double restitution_normal(double Vx, double Vy, double V0, double theta);

/// Forward model of the bounce test: a collision law and the plate geometry.
struct BounceModel {
  double V0 = 0;                         // m/s, impact speed (impact_speed(H, g) for a drop H)
  double e = 0;                          // normal restitution, (0, 1]
  double tangential_ratio = 1.0;         // outgoing / incoming tangential velocity, [-1, 1]
  double plate_angle = seed_plate_angle; // rad, in (0, pi/2)
  double g = units::g_standard;          // m/s^2
};

/// Rebound velocity in the seed's frame (m/s): Vx towards plate (b), Vy positive downward.
struct ReboundVelocity {
  double Vx = 0; // m/s
  double Vy = 0; // m/s, positive downward
};

/// Rebound velocity from the collision law: v_out = e V0 cos(theta) n + beta V0 sin(theta) t,
/// i.e. Vx = V0 sin(theta) cos(theta) (e + beta), Vy = V0 (beta sin^2 theta - e cos^2 theta)
/// (m/s). Throws InputError on out-of-range inputs or when the rebound does not move towards
/// plate (b) (e + beta <= 0).
ReboundVelocity rebound_velocity(const BounceModel& m);

/// Horizontal distance (m) at which a projectile leaving with v lands `depth` (m, > 0) below
/// its start: the positive root t of depth = Vy t + g t^2 / 2, then S = Vx t.
double landing_distance(const ReboundVelocity& v, double depth, double g = units::g_standard);

/// Landing marks predicted for the plate (b) depths H1, H2 (m): S1, S2 (m), and the rebound.
struct BounceLandings {
  ReboundVelocity v; // m/s
  double S1 = 0;     // m
  double S2 = 0;     // m
};
BounceLandings predict_landings(const BounceModel& m, double H1, double H2);

/// Restitution in slickwater from the value in air (seed 2.1.3, refs 34-36: "the coefficient of
/// restitution in slickwater is 40% of the value in the air").
/// The value is the seed's, kept with the other contact defaults in core/contact_defaults.hpp.
inline constexpr double slickwater_restitution_factor = contact_defaults::slickwater_restitution_factor;
/// e_slickwater = slickwater_restitution_factor * e_air; e_air in (0, 1].
double slickwater_restitution(double e_air);

// ---- 2. Static friction: tilt test (seed 2.1.1) -----------------------------------------------

/// mu_s = tan(alpha), alpha (rad) the tilt at which the plate with the glued grains starts to
/// slide; alpha in [0, pi/2). Throws InputError otherwise.
double static_friction_from_tilt(double alpha);

// ---- 3. Rolling friction: plate test (seed 2.1.2, Eq. 1) --------------------------------------

/// Forces at one proppant contact in the plate test (N).
struct ContactForces {
  double F_s = 0; // N, tangential force at one contact (each particle, each plate)
  double F_n = 0; // N, normal force at one contact
};

/// Per-contact forces from what the test measures: the sensor's total tangential force (N) and
/// the upper plate's weight (N), shared by `particles` grains (3 in the seed): F_s = sensor /
/// particles, F_n = weight / particles. Throws InputError unless forces > 0 and particles >= 1.
ContactForces plate_test_contact_forces(double sensor_force, double plate_weight, int particles = 3);

/// The seed's Eq. 1 as printed: mu_r = F_s / (2 F_n) (F_s, F_n per contact, N, both > 0). The
/// convention of the seed's Table 1; half of the torque-balance value (see the file header).
double rolling_friction_eq1(double F_s, double F_n);
double rolling_friction_eq1(const ContactForces& f);

/// Torque balance of a sphere between two plates with a rolling torque mu_r F_n R at each
/// contact: 2 F_s R = 2 mu_r F_n R, mu_r = F_s / F_n (per contact, N, both > 0).
double rolling_friction_torque_balance(double F_s, double F_n);
double rolling_friction_torque_balance(const ContactForces& f);

// ---- 4. Angle of repose: collapse test (seed 2.2 (1), Eq. 5) ----------------------------------

/// alpha = atan(H / L) (rad), H the pile height and L its run-out length (m, both > 0).
double repose_angle(double H, double L);

// ---- 5. Sieve groups to a size distribution (seed 2.2 (2), Tables 2-3, Eq. 6) -----------------

/// One sieve group after reduction. Diameters in m.
struct SieveGroupResult {
  SieveGroup group;           // as given: openings (m) and mass fraction
  double sieve_diameter = 0;  // m, arithmetic mid of the openings (from_sieve_groups' convention)
  double diameter = 0;        // m, actual diameter (Eq. 6 when corrected)
  double mass_fraction = 0;   // normalised to sum 1
  double number_fraction = 0; // n_i proportional to w_i / d_i^3 (equal density spheres), sum 1
};

/// A sieve analysis reduced: each group, and the means of the distribution (m).
struct SieveReduction {
  std::vector<SieveGroupResult> groups;
  SizeDistribution distribution; // from from_sieve_groups
  double d32 = 0;                // m, Sauter mean
  double d50 = 0;                // m, mass median
  double mass_mean = 0;          // m, mass-weighted mean
};

/// Number fractions of a distribution: n_i = (w_i / d_i^3) / sum_j (w_j / d_j^3) (equal-density
/// spheres: a grain of diameter d weighs rho pi d^3 / 6).
std::vector<double> number_fractions(const SizeDistribution& s);

/// Groups -> distribution (from_sieve_groups with `corr`), number fractions, d32, d50, mass mean.
/// Throws InputError as from_sieve_groups does.
SieveReduction reduce_sieve(const std::vector<SieveGroup>& groups,
                            SieveCorrection corr = SieveCorrection::paper_eq6);

/// Sieve groups from CSV text with the columns lower_um, upper_um, mass_fraction (openings in
/// um, fraction 0..1; any order, other columns such as `group` ignored), a header line first;
/// lines starting with '#' and blank lines are skipped. `source` names the input in errors
/// ("FILE:LINE: ..."). Throws InputError on a missing column or a malformed number.
std::vector<SieveGroup> parse_sieve_csv(std::istream& in, std::string_view source);
/// parse_sieve_csv of a file; throws InputError when it cannot be opened.
std::vector<SieveGroup> read_sieve_csv(const std::string& path);

} // namespace propdune::calib
