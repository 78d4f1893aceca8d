// Lab data reduction of the seed's calibration tests (calib/lab_reduction.hpp): Eqs 1-6, the
// tilt test, the slickwater factor. Expected values are hand calculations written out beside each
// check; the bounce reduction is also checked against its forward model (round trip).
#include "propdune/calib/experiments.hpp"
#include "propdune/calib/lab_reduction.hpp"
#include "propdune/core/error.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

using namespace propdune;
using namespace propdune::calib;
using Catch::Contains;

namespace {
constexpr double deg = std::numbers::pi / 180.0;
constexpr double mm = 1e-3;
constexpr double um = 1e-6;
constexpr double nan_v = std::numeric_limits<double>::quiet_NaN();
constexpr double inf_v = std::numeric_limits<double>::infinity();

// The hand example below, with g = 10 m/s^2 for round numbers: a rebound Vx = 1 m/s, Vy = 0.5 m/s
// (down) lands at t1 = 0.1 s: S1 = 0.1 m, H1 = 0.5 * 0.1 + 5 * 0.01 = 0.1 m; and at t2 = 0.2 s:
// S2 = 0.2 m, H2 = 0.5 * 0.2 + 5 * 0.04 = 0.3 m. Drop height H = 0.2 m: V0 = sqrt(2 * 10 * 0.2) = 2.
BounceMeasurement hand_example() {
  BounceMeasurement m;
  m.H = 0.2;
  m.H1 = 0.1;
  m.S1 = 0.1;
  m.H2 = 0.3;
  m.S2 = 0.2;
  m.g = 10.0;
  return m;
}

std::vector<SieveGroup> seed_groups() { // seed Tables 2-3, group 4 closed at 850 um
  return {{425 * um, 500 * um, 0.10}, {500 * um, 600 * um, 0.32}, {600 * um, 710 * um, 0.38}, {710 * um, 850 * um, 0.20}};
}
} // namespace

// ---- restitution ----------------------------------------------------------------------------------

TEST_CASE("bounce test, hand calculation of Eqs 2-4", "[lab]") {
  const auto r = reduce_bounce(hand_example());
  // Eq. 2: V0 = sqrt(2 g H) = sqrt(2 * 10 * 0.2) = 2 m/s
  CHECK(r.V0 == Approx(2.0).epsilon(1e-14));
  // Eq. 3: Vx^2 = g S1 S2 (S1 - S2) / (2 (H1 S2 - H2 S1)) = 10 * 0.1 * 0.2 * (-0.1) / (2 * (0.02 - 0.03))
  //             = -0.02 / -0.02 = 1  -> Vx = 1 m/s
  CHECK(r.Vx == Approx(1.0).epsilon(1e-14));
  // Eq. 3: Vy = H1 Vx / S1 - g S1 / (2 Vx) = 0.1 / 0.1 - 10 * 0.1 / 2 = 0.5 m/s (down)
  CHECK(r.Vy == Approx(0.5).epsilon(1e-14));
  // |V| = sqrt(1.25) = 1.118034 m/s; rebound angle atan(0.5) = 26.565051 deg below the horizontal
  CHECK(r.speed == Approx(1.1180339887).epsilon(1e-10));
  CHECK(r.rebound_angle / deg == Approx(26.5650511771).epsilon(1e-10));
  // Eq. 4: e = |V| cos(45 + 26.565051 deg) / (V0 sin 45) = 1.118034 * 0.316228 / (2 * 0.707107)
  //          = 0.353553 / 1.414214 = 0.25
  CHECK(r.e == Approx(0.25).epsilon(1e-13));
  CHECK(restitution_eq4(r.Vx, r.Vy, r.V0) == Approx(0.25).epsilon(1e-13));
  // normal in = V0 cos 45 = 1.414214, out = (Vx - Vy) sin 45 = 0.353553 m/s
  CHECK(r.normal_in == Approx(1.4142135624).epsilon(1e-10));
  CHECK(r.normal_out == Approx(0.3535533906).epsilon(1e-10));
  // tangential in = V0 sin 45 = 1.414214, out = (Vx + Vy) cos 45 = 1.060660 m/s: ratio 0.75
  CHECK(r.tangential_out == Approx(1.0606601718).epsilon(1e-10));
  CHECK(r.tangential_ratio == Approx(0.75).epsilon(1e-13));
  // The marks' order does not matter (Eq. 3 is symmetric in 1 <-> 2).
  auto swapped = hand_example();
  std::swap(swapped.H1, swapped.H2);
  std::swap(swapped.S1, swapped.S2);
  CHECK(reduce_bounce(swapped).e == Approx(0.25).epsilon(1e-13));
  CHECK(reduce_bounce(swapped).Vy == Approx(0.5).epsilon(1e-13));
}

TEST_CASE("bounce test at a 30 deg plate: the general form, by hand", "[lab]") {
  auto m = hand_example();
  m.plate_angle = 30 * deg;
  const auto r = reduce_bounce(m);
  // Same trajectory (Vx = 1, Vy = 0.5 m/s, V0 = 2 m/s); normal components of the 30 deg plate:
  // in V0 cos 30 = 1.732051; out Vx sin 30 - Vy cos 30 = 0.5 - 0.433013 = 0.066987 m/s
  // e = 0.066987 / 1.732051 = 0.0386751
  CHECK(r.e == Approx(0.0386751346).epsilon(1e-9));
  // tangential: in V0 sin 30 = 1; out Vx cos 30 + Vy sin 30 = 0.866025 + 0.25 = 1.116025 m/s
  CHECK(r.tangential_ratio == Approx(1.1160254038).epsilon(1e-9));
}

TEST_CASE("the general plate-angle form reduces to Eq. 4 at 45 deg", "[lab]") {
  for (double Vx : {0.1, 0.7, 1.3, 4.0}) {
    for (double Vy : {-1.0, -0.2, 0.0, 0.3, 2.5}) {
      for (double V0 : {0.5, 2.4}) {
        INFO("Vx " << Vx << " Vy " << Vy << " V0 " << V0);
        CHECK(restitution_normal(Vx, Vy, V0, seed_plate_angle) ==
              Approx(restitution_eq4(Vx, Vy, V0)).margin(1e-14).epsilon(1e-12));
      }
    }
  }
  // ... and not at other angles: Vx = 1, Vy = 0.5, V0 = 2: Eq. 4 gives 0.25, 30 deg gives 0.0386751.
  CHECK(restitution_normal(1.0, 0.5, 2.0, 30 * deg) == Approx(0.0386751346).epsilon(1e-9));
}

TEST_CASE("bounce round trip: forward model -> landing marks -> reduction returns e", "[lab]") {
  for (double e : {0.1, 0.24, 0.6, 0.9}) {
    for (double beta : {1.0, 0.7}) {
      for (double theta_deg : {45.0, 30.0, 60.0}) {
        for (double H : {0.05, 0.3, 1.0}) {
          for (auto [H1, H2] : {std::pair{0.05, 0.15}, std::pair{0.1, 0.4}, std::pair{0.3, 0.2}}) {
            BounceModel model;
            model.V0 = impact_speed(H);
            model.e = e;
            model.tangential_ratio = beta;
            model.plate_angle = theta_deg * deg;
            const auto land = predict_landings(model, H1, H2);
            BounceMeasurement m;
            m.H = H;
            m.H1 = H1;
            m.H2 = H2;
            m.S1 = land.S1;
            m.S2 = land.S2;
            m.plate_angle = model.plate_angle;
            INFO("e " << e << " beta " << beta << " theta " << theta_deg << " H " << H << " H1 " << H1 << " H2 " << H2);
            const auto r = reduce_bounce(m);
            CHECK(std::abs(r.e - e) < 1e-10);
            CHECK(std::abs(r.tangential_ratio - beta) < 1e-10);
            CHECK(r.Vx == Approx(land.v.Vx).epsilon(1e-10));
            CHECK(r.Vy == Approx(land.v.Vy).margin(1e-10));
            // Independently of both: the reduced rebound is a ballistic flight through the two
            // marks (y down = Vy t + g t^2 / 2 at t = S / Vx), and the ratio of its normal
            // component to the impact's, with the plate normal n = (sin theta, cos theta) written
            // here, is the restitution.
            for (auto [Hk, Sk] : {std::pair{H1, land.S1}, std::pair{H2, land.S2}}) {
              const double t = Sk / r.Vx;
              CHECK(r.Vy * t + 0.5 * m.g * t * t == Approx(Hk).epsilon(1e-10));
            }
            const double th = model.plate_angle;
            const double v_out_n = r.Vx * std::sin(th) + (-r.Vy) * std::cos(th); // (Vx, -Vy) . n
            const double v_in_n = -(0.0 * std::sin(th) + (-model.V0) * std::cos(th)); // -(0, -V0) . n
            CHECK(v_out_n / v_in_n == Approx(e).epsilon(1e-10));
          }
        }
      }
    }
  }
}

TEST_CASE("forward model by hand at 45 deg", "[lab]") {
  // e = 0.25, beta = 0.75, V0 = 2 m/s at 45 deg: Vx = V0 sin cos (e + beta) = 2 * 0.5 * 1 = 1 m/s,
  // Vy = V0 (beta sin^2 - e cos^2) = 2 * (0.375 - 0.125) = 0.5 m/s: the hand example's rebound.
  BounceModel model;
  model.V0 = 2.0;
  model.e = 0.25;
  model.tangential_ratio = 0.75;
  model.g = 10.0;
  const auto land = predict_landings(model, 0.1, 0.3);
  CHECK(land.v.Vx == Approx(1.0).epsilon(1e-14));
  CHECK(land.v.Vy == Approx(0.5).epsilon(1e-14));
  CHECK(land.S1 == Approx(0.1).epsilon(1e-14)); // t1 = 0.1 s
  CHECK(land.S2 == Approx(0.2).epsilon(1e-14)); // t2 = 0.2 s
  // An upward rebound (Vy = -1 m/s) to a depth of 0.15 m: 5 t^2 - t - 0.15 = 0, t = (1 + sqrt(4)) / 10
  // = 0.3 s; with Vx = 2 m/s, S = 0.6 m.
  CHECK(landing_distance({2.0, -1.0}, 0.15, 10.0) == Approx(0.6).epsilon(1e-14));
}

TEST_CASE("seed Table 1: slickwater restitution = 0.4 x air", "[lab]") {
  // (The factor is the ratio of Table 1's two columns, checked row by row below.)
  CHECK(slickwater_restitution(0.6) == Approx(0.24).epsilon(1e-14));   // plexiglass: 0.4 * 0.6
  CHECK(slickwater_restitution(0.36) == Approx(0.144).epsilon(1e-14)); // shale: 0.4 * 0.36
  CHECK(slickwater_restitution(0.53) == Approx(0.212).epsilon(1e-14)); // proppant-proppant (seed 2.2: 0.21)

  // The repository's transcription of Table 1 agrees with the factor row by row.
  std::ifstream in(std::string(PROPDUNE_SOURCE_DIR) + "/validation/seed/table1_wall_contacts.csv");
  REQUIRE(in);
  std::string line;
  int rows = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.starts_with("wall")) continue;
    std::stringstream ss(line);
    std::string wall, e_air, e_sw;
    std::getline(ss, wall, ',');
    std::getline(ss, e_air, ',');
    std::getline(ss, e_sw, ',');
    INFO(wall);
    CHECK(slickwater_restitution(std::stod(e_air)) == Approx(std::stod(e_sw)).epsilon(1e-12));
    ++rows;
  }
  CHECK(rows == 2);
}

// ---- static friction ------------------------------------------------------------------------------

TEST_CASE("seed Table 1: mu_s = tan(alpha) of the tilt test", "[lab]") {
  // Plexiglass: atan(0.1944) = 11.00109 deg; tan(11.00109 deg) = 0.194400.
  CHECK(static_friction_from_tilt(11.00109 * deg) == Approx(0.1944).epsilon(1e-6));
  // Shale: atan(0.84) = 40.03026 deg; tan(40.03026 deg) = 0.840000.
  CHECK(static_friction_from_tilt(40.03026 * deg) == Approx(0.84).epsilon(1e-6));
  // A reading of 11.0 deg gives 0.194380, i.e. 0.1944 to the seed's 4 decimals.
  CHECK(static_friction_from_tilt(11.0 * deg) == Approx(0.194380).epsilon(1e-5));
  CHECK(static_friction_from_tilt(45 * deg) == Approx(1.0).epsilon(1e-14));
  CHECK(static_friction_from_tilt(0.0) == 0.0);
}

// ---- rolling friction -----------------------------------------------------------------------------

TEST_CASE("plate test: Eq. 1 as printed and the torque balance", "[lab]") {
  // Sensor 0.03 N, upper plate 0.6 N on 3 grains: F_s = 0.01 N, F_n = 0.2 N per contact.
  const auto f = plate_test_contact_forces(0.03, 0.6, 3);
  CHECK(f.F_s == Approx(0.01).epsilon(1e-14));
  CHECK(f.F_n == Approx(0.2).epsilon(1e-14));
  // Eq. 1: 0.01 / (2 * 0.2) = 0.025; torque balance: 0.01 / 0.2 = 0.05
  CHECK(rolling_friction_eq1(f) == Approx(0.025).epsilon(1e-14));
  CHECK(rolling_friction_torque_balance(f) == Approx(0.05).epsilon(1e-14));
  // Free body of one grain (radius R, centre at the origin, x along the pull, z up) at the onset
  // of rolling, written out here: the lower plate pushes +F_n z and pulls +F_s x at (0, 0, -R),
  // the upper plate (held by the sensor) pushes -F_n z and holds -F_s x at (0, 0, R). Forces
  // cancel; the two tangential forces turn the grain the same way, and each contact resists
  // with a rolling torque mu F_n R against that turn. The torques balance at mu = the
  // torque-balance reduction (and not at Eq. 1's half of it).
  const double R = 0.4 * mm;
  const double mu_tb = rolling_friction_torque_balance(f);
  auto cross_y = [](double rx, double rz, double Fx, double Fz) { return rz * Fx - rx * Fz; }; // (r x F)_y
  const double drive = cross_y(0, -R, f.F_s, f.F_n) + cross_y(0, R, -f.F_s, -f.F_n);
  REQUIRE(std::abs(drive) == Approx(2 * f.F_s * R)); // they add, not cancel
  auto net_torque = [&](double mu) { return drive - std::copysign(2 * mu * f.F_n * R, drive); };
  CHECK(std::abs(net_torque(mu_tb)) < 1e-14 * std::abs(drive));
  CHECK(std::abs(net_torque(rolling_friction_eq1(f))) > 0.4 * std::abs(drive)); // Eq. 1: half the resistance
  // The per-contact forces: n grains under the plate carry n times one grain's forces, and the
  // coefficient is dimensionless: neither the grain count nor the force scale changes it.
  for (int n : {1, 2, 3, 5})
    for (double scale : {1e-3, 1.0, 40.0}) {
      const auto fn = plate_test_contact_forces(n * 0.01 * scale, n * 0.2 * scale, n);
      CHECK(rolling_friction_torque_balance(fn) == Approx(0.05).epsilon(1e-13));
      CHECK(rolling_friction_eq1(fn) == Approx(0.025).epsilon(1e-13));
    }
  // The seed's plexiglass 6.5e-4 (Eq. 1) is 1.3e-3 by the torque balance, the shale 0.24 is 0.48.
  CHECK(rolling_friction_torque_balance(2 * 6.5e-4 * 0.2, 0.2) == Approx(1.3e-3).epsilon(1e-14));
  CHECK(rolling_friction_eq1(2 * 6.5e-4 * 0.2, 0.2) == Approx(6.5e-4).epsilon(1e-14));
  // One particle: the per-contact forces are the totals.
  CHECK(plate_test_contact_forces(0.03, 0.6, 1).F_s == 0.03);
}

// ---- repose -----------------------------------------------------------------------------------------

TEST_CASE("Eq. 5: repose angle from the collapse test", "[lab]") {
  // H / L = 0.02 / 0.04: atan(0.5) = 26.56505 deg
  CHECK(repose_angle(0.02, 0.04) / deg == Approx(26.5650511771).epsilon(1e-10));
  CHECK(repose_angle(0.03, 0.03) / deg == Approx(45.0).epsilon(1e-14));
  CHECK(repose_angle(0.02, 0.02 / std::tan(24.22 * deg)) / deg == Approx(24.22).epsilon(1e-13));
}

TEST_CASE("pile angles of the collapse test on an exact wedge", "[lab]") {
  // A pile of height H at the back wall whose surface falls at alpha to the floor (seed 24.22 deg),
  // sampled at bin centres as calib::surface_profile gives it: the line fit between 15 % and 85 %
  // of H recovers alpha to rounding. Eq. 5 takes L from the crest (the top below 95 % of H) to
  // the toe (the first bin below one grain), a bin each way: tan(alpha_eq5) = H / L with
  // L = (0.95 H - d) / tan(alpha) +- one bin, i.e. about 2 deg steeper than the wedge here.
  const double H = 0.02, d = 0.72 * mm, bin = 0.5 * mm;
  for (double a_deg : {24.22, 35.0}) {
    CAPTURE(a_deg);
    const double ta = std::tan(a_deg * deg);
    std::vector<double> h;
    for (int k = 0; k < 200; ++k) h.push_back(std::max(0.0, H - (k + 0.5) * bin * ta));
    h[0] = h[1] = H; // the column's top against the back wall
    const auto p = pile_angles(h, bin, d);
    CHECK(p.H == H);
    CHECK(p.angle_fit / deg == Approx(a_deg).epsilon(1e-9));
    const double L = (0.95 * H - d) / ta;
    CHECK(p.L >= L - bin);
    CHECK(p.L <= L + bin);
    CHECK(p.angle_eq5 == Approx(std::atan(H / p.L)).epsilon(1e-14));
    CHECK(p.angle_eq5 > a_deg * deg);
  }
}

// ---- sieve ------------------------------------------------------------------------------------------

TEST_CASE("sieve groups: seed Tables 2-3 through the reducer", "[lab]") {
  const auto r = reduce_sieve(seed_groups());
  REQUIRE(r.groups.size() == 4);
  // Same d32 as test_proppant_size.cpp: 1 / sum(w_i / d_i) = 0.710616 mm
  CHECK(r.d32 == Approx(0.710616 * mm).epsilon(1e-6));
  CHECK(r.d50 == Approx(0.717755 * mm).epsilon(1e-6));
  CHECK(r.mass_mean == Approx(0.722660375 * mm).epsilon(1e-12));
  // Mid-openings 462.5, 550, 655, 780 um; Eq. 6 (mm): 0.56583125, 0.649175, 0.7491875, 0.86825 mm
  const double ds[] = {0.4625, 0.550, 0.655, 0.780};
  const double da[] = {0.56583125, 0.649175, 0.7491875, 0.86825};
  // n_i ~ w_i / d_i^3 = 0.552000, 1.169673, 0.903675, 0.305559 (sum 2.930907):
  const double nf[] = {0.188338, 0.399082, 0.308326, 0.104254};
  double sum_n = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    INFO("group " << i + 1);
    CHECK(r.groups[i].sieve_diameter == Approx(ds[i] * mm).epsilon(1e-13));
    CHECK(r.groups[i].diameter == Approx(da[i] * mm).epsilon(1e-12));
    CHECK(r.groups[i].number_fraction == Approx(nf[i]).epsilon(1e-5));
    sum_n += r.groups[i].number_fraction;
  }
  CHECK(sum_n == Approx(1.0).epsilon(1e-14));
  // Equal mass in two classes: the finer holds 2^3 = 8 times the grains of one twice its size.
  const auto n2 = number_fractions({{1 * mm, 2 * mm}, {0.5, 0.5}});
  CHECK(n2[0] == Approx(8.0 / 9.0).epsilon(1e-14));
  CHECK(n2[1] == Approx(1.0 / 9.0).epsilon(1e-14));
}

TEST_CASE("sieve CSV: the repository's Tables 2-3 file and the format", "[lab]") {
  const auto groups = read_sieve_csv(std::string(PROPDUNE_SOURCE_DIR) + "/validation/seed/table2_3_sieve_groups.csv");
  REQUIRE(groups.size() == 4);
  const auto expected = seed_groups();
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(groups[i].lower == Approx(expected[i].lower).epsilon(1e-14));
    CHECK(groups[i].upper == Approx(expected[i].upper).epsilon(1e-14));
    CHECK(groups[i].mass_fraction == expected[i].mass_fraction);
  }
  CHECK(reduce_sieve(groups).d32 == Approx(0.710616 * mm).epsilon(1e-6));

  // Columns in any order, comments and blank lines skipped, extra columns ignored.
  std::istringstream in("# comment\n\nmass_fraction, upper_um ,lower_um,note\n  # indented comment\n"
                        "0.5,600,500,a\n0.5, 710 ,600,b\r\n");
  const auto g = parse_sieve_csv(in, "test.csv");
  REQUIRE(g.size() == 2);
  CHECK(g[1].lower == Approx(600 * um).epsilon(1e-14));
  CHECK(g[1].upper == Approx(710 * um).epsilon(1e-14));
  CHECK(g[1].mass_fraction == 0.5);
}

// ---- bad measurements -------------------------------------------------------------------------------

TEST_CASE("bad bounce measurements name the quantity", "[lab][errors]") {
  auto m = hand_example();
  m.S2 = 0.3; // H1 S2 - H2 S1 = 0.03 - 0.03 = 0
  CHECK_THROWS_WITH(reduce_bounce(m), Contains("no real solution of Eq. 3") && Contains("H1 S2 - H2 S1 = 0"));
  m = hand_example();
  std::swap(m.S1, m.S2); // the deeper position throws shorter: radicand -0.02 / 0.02 * 10 ... < 0
  CHECK_THROWS_WITH(reduce_bounce(m), Contains("no real solution of Eq. 3") && Contains("radicand") &&
                                          Contains("S1 = 0.2 m"));
  m = hand_example();
  m.S2 = 0.1; // S1 == S2 at different depths: radicand 0
  CHECK_THROWS_WITH(reduce_bounce(m), Contains("radicand") && Contains("must be > 0"));
  m = hand_example();
  m.H2 = m.H1;
  CHECK_THROWS_WITH(reduce_bounce(m), Contains("H1 = H2 = 0.1 m"));
  m = hand_example();
  m.H = 0.01; // V0 = sqrt(0.2) = 0.447 m/s; normal in 0.316 < out 0.354 m/s: e = 1.118
  CHECK_THROWS_WITH(reduce_bounce(m), Contains("coefficient of restitution e = 1.118") && Contains("> 1"));
  // A rebound steeper than the plate (Vx = 1, Vy = 2 m/s at 45 deg) leaves into the plate: e < 0.
  // Marks at t = 0.1 s: S1 = 0.1, H1 = 0.2 + 0.05 = 0.25 m; t = 0.2 s: S2 = 0.2, H2 = 0.4 + 0.2 = 0.6 m.
  m = hand_example();
  m.H1 = 0.25;
  m.H2 = 0.6;
  CHECK_THROWS_WITH(reduce_bounce(m), Contains("coefficient of restitution e = -") && Contains("into plate (a)"));

  const auto set = [](BounceMeasurement& b, int which, double v) {
    double* fields[] = {&b.H, &b.H1, &b.H2, &b.S1, &b.S2};
    *fields[which] = v;
  };
  const char* names[] = {"drop height H = ", "H1 = ", "H2 = ", "S1 = ", "S2 = "};
  for (int which = 0; which < 5; ++which) {
    for (double v : {0.0, -0.1, nan_v, inf_v}) {
      m = hand_example();
      set(m, which, v);
      INFO(names[which] << v);
      CHECK_THROWS_WITH(reduce_bounce(m), Contains(names[which]) && Contains("must be a finite number > 0"));
    }
  }
  for (double a : {0.0, 90.0, -5.0, 120.0}) {
    m = hand_example();
    m.plate_angle = a * deg;
    CHECK_THROWS_WITH(reduce_bounce(m), Contains("plate angle") && Contains("(0, 90) deg"));
  }
  m = hand_example();
  m.g = 0.0;
  CHECK_THROWS_WITH(reduce_bounce(m), Contains("gravity g = 0"));
  CHECK_THROWS_AS(impact_speed(-1.0), InputError);
}

TEST_CASE("bad forward-model and other inputs name the quantity", "[lab][errors]") {
  BounceModel model;
  model.V0 = 2.0;
  model.e = 1.2;
  CHECK_THROWS_WITH(rebound_velocity(model), Contains("restitution e = 1.2") && Contains("(0, 1]"));
  model.e = 0.5;
  model.tangential_ratio = 1.5;
  CHECK_THROWS_WITH(rebound_velocity(model), Contains("tangential velocity ratio = 1.5"));
  model.tangential_ratio = -0.6; // e + beta = -0.1: the rebound goes back up the plate
  CHECK_THROWS_WITH(rebound_velocity(model), Contains("e + tangential velocity ratio"));
  model.tangential_ratio = 1.0;
  model.V0 = 0.0;
  CHECK_THROWS_WITH(rebound_velocity(model), Contains("impact speed V0 = 0"));
  CHECK_THROWS_WITH(landing_distance({1.0, 0.0}, -0.1), Contains("depth = -0.1 m"));

  CHECK_THROWS_WITH(slickwater_restitution(1.5), Contains("e (air) = 1.5"));
  CHECK_THROWS_WITH(slickwater_restitution(nan_v), Contains("e (air)"));

  CHECK_THROWS_WITH(static_friction_from_tilt(90 * deg), Contains("sliding angle alpha = 90 deg"));
  CHECK_THROWS_WITH(static_friction_from_tilt(-1 * deg), Contains("sliding angle alpha") && Contains("[0, 90) deg"));
  CHECK_THROWS_WITH(static_friction_from_tilt(nan_v), Contains("sliding angle alpha"));

  CHECK_THROWS_WITH(rolling_friction_eq1(0.0, 1.0), Contains("F_s = 0 N"));
  CHECK_THROWS_WITH(rolling_friction_eq1(1.0, -2.0), Contains("F_n = -2 N"));
  CHECK_THROWS_WITH(rolling_friction_torque_balance(inf_v, 1.0), Contains("F_s = inf N"));
  // Finite forces whose ratio overflows give no friction coefficient (it printed inf, exit 0).
  CHECK_THROWS_WITH(rolling_friction_eq1(1e308, 1e-308), Contains("gives inf") && Contains("F_n = 1e-308 N"));
  CHECK_THROWS_WITH(rolling_friction_torque_balance(1e308, 1e-308), Contains("gives inf"));
  CHECK_THROWS_WITH(plate_test_contact_forces(0.03, 0.6, 0), Contains("number of particles = 0"));
  CHECK_THROWS_WITH(plate_test_contact_forces(-0.03, 0.6, 3), Contains("sensor force = -0.03 N"));
  CHECK_THROWS_WITH(plate_test_contact_forces(0.03, 0.0, 3), Contains("upper plate weight = 0 N"));

  CHECK_THROWS_WITH(repose_angle(0.0, 0.04), Contains("pile height H = 0 m"));
  CHECK_THROWS_WITH(repose_angle(0.02, -0.04), Contains("run-out length L = -0.04 m"));
  CHECK_THROWS_WITH(repose_angle(0.02, nan_v), Contains("run-out length L"));
}

TEST_CASE("sieve openings outside 1 um .. 100 mm are refused by group (d^3 under- or overflowed: -nan)",
          "[lab][errors]") {
  for (double lo : {1e-306, 1e-106, 1e294}) {
    const std::vector<SieveGroup> g{{lo, 2 * lo, 1.0}};
    for (auto corr : {SieveCorrection::none, SieveCorrection::paper_eq6})
      CHECK_THROWS_WITH(reduce_sieve(g, corr), Contains("sieve group 1") && Contains("upper opening") &&
                                                   Contains("1 um .. 100000 um"));
  }
  const std::vector<SieveGroup> ok{{212e-6, 425e-6, 0.5}, {425e-6, 850e-6, 0.5}};
  CHECK(reduce_sieve(ok, SieveCorrection::none).groups.size() == 2);
}

TEST_CASE("bad sieve input names the file, line and column", "[lab][errors]") {
  std::istringstream no_column("group,lower_um,mass_fraction\n1,425,0.1\n");
  CHECK_THROWS_WITH(parse_sieve_csv(no_column, "a.csv"), Contains("a.csv:1") && Contains("upper_um"));
  std::istringstream bad_number("# c\nlower_um,upper_um,mass_fraction\n425,500,0.1\n500,6OO,0.9\n");
  CHECK_THROWS_WITH(parse_sieve_csv(bad_number, "b.csv"),
                    Contains("b.csv:4") && Contains("upper_um") && Contains("'6OO'"));
  std::istringstream short_row("lower_um,upper_um,mass_fraction\n425,500\n");
  CHECK_THROWS_WITH(parse_sieve_csv(short_row, "c.csv"), Contains("c.csv:2") && Contains("2 fields"));
  std::istringstream empty("# nothing\n");
  CHECK_THROWS_WITH(parse_sieve_csv(empty, "d.csv"), Contains("d.csv") && Contains("no header"));
  std::istringstream header_only("lower_um,upper_um,mass_fraction\n");
  CHECK_THROWS_WITH(parse_sieve_csv(header_only, "e.csv"), Contains("no sieve groups"));
  CHECK_THROWS_WITH(read_sieve_csv("/nonexistent/sieve.csv"), Contains("/nonexistent/sieve.csv"));
  auto groups = seed_groups();
  groups[3].mass_fraction = 0.3; // sums to 1.1: from_sieve_groups' check
  CHECK_THROWS_WITH(reduce_sieve(groups), Contains("sum to 1.1"));
  CHECK_THROWS_WITH(number_fractions({{0.0}, {1.0}}), Contains("class 1 diameter = 0 m"));
  CHECK_THROWS_WITH(number_fractions({{1 * mm, 2 * mm}, {1.5, -0.5}}), Contains("class 2 mass fraction = -0.5"));
}
