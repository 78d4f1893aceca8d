#pragma once
// The seed's calibration tests (Energies 2020, 13, 2099, section 2) run as DEM experiments:
//   tilt   (Fig. 1)  four grains glued under a plate on a slowly tilted plane -> mu_s = tan(alpha)
//   roll   (Figs 2-3) three grains between two plates, the lower pulled       -> mu_r (Eq. 1 and the
//                    torque balance, see calib/lab_reduction.hpp)
//   bounce (Fig. 4)  a grain dropped on a 45 deg plate, landing points at two depths -> e (Eqs 2-4)
//   repose (Fig. 5)  collapse of a column behind a gate                       -> alpha (Eq. 5 and a
//                    line fit of the free surface)
// Each measures its coefficient the way the lab does and reports it beside the one it was given.
// Every experiment writes (when given an output folder) a CSV time series, VTK frames of the
// grains and walls with .pvd collections for ParaView, a JSON summary with the resolved inputs
// and the derived numerics, and checkpoints from which a killed run resumes.
// Sources: one file per experiment (src/calib/tilt.cpp, roll.cpp, bounce.cpp, repose.cpp) and
// what they share, the outputs, checkpoints and drive loop (src/calib/recorder.hpp, .cpp).
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "propdune/core/case.hpp"
#include "propdune/dem/case_setup.hpp"
#include "propdune/dem/insertion.hpp"
#include "propdune/dem/system.hpp"

namespace propdune::calib {


struct ExperimentOptions {
  std::filesystem::path out_dir;           // empty: no files
  bool resume = false;                     // continue from out_dir/checkpoint.bin when present
  std::function<void(double t, double t_end, const std::string& what)> progress{}; // may be empty
  /// Called after each checkpoint is written, with the simulated time (may be empty). A test
  /// throws from it to stop the run there, as a kill right after the checkpoint would.
  std::function<void(double t)> after_checkpoint{};
};

struct TiltResult {
  double mu_s_given = 0;
  double onset_angle = 0;     // rad: sliding onset, extrapolated from two displacement thresholds
  double threshold_angle = 0; // rad: tilt when the block had slid slide_distance
  double mu_s_measured = 0;   // tan(onset_angle)
  bool slid = false;
};
TiltResult run_tilt(const Case& c, const ExperimentOptions& opt = {});

/// The tilt test as run_tilt builds it, in the plane's frame: the plane z = 0 fixed, gravity
/// turning about y from tilt.start_angle to tilt.end_angle over tilt.ramp_time after `settle` s;
/// four equal grains glued into one translating block with the plate's mass. `propdune export
/// liggghts --experiment tilt` writes the same build.
struct TiltBuild {
  dem::EngineSetup engine;
  dem::Wall plane;
  std::vector<dem::Vec3> grains; // centres, m
  double radius = 0;             // m
  double plate_mass = 0;         // kg, carried by the block beyond its grains
  double settle = 0;             // s on the plane at start_angle before the ramp
  long watch_steps = 0;          // steps between two looks at the block's displacement
  double total = 0;              // s, settle + ramp
};
TiltBuild build_tilt(const Case& c);
/// The tilt (rad) at time t (s) of a run built by build_tilt: start_angle, then the ramp.
double tilt_angle_at(const Case& c, double settle, double t);
/// The measure of a tilt run from the times its block's centroid had moved slide_distance / 8 and
/// slide_distance down the plane (t_slide < 0: it did not slide). Just past the onset the block
/// accelerates as g cos(a) (a - a_c), which grows linearly in time, so its displacement grows as
/// (t - t0)^3: t0 = 2 t_first - t_slide, no earlier than the ramp's start.
TiltResult tilt_result(const Case& c, double settle, double t_first, double t_slide);

struct RollResult {
  double mu_r_given = 0;
  double sensor_force = 0;      // N, mean over the second half of the pull
  double plate_weight = 0;      // N
  double mu_r_torque_balance = 0; // F_s / F_n per grain
  double mu_r_eq1 = 0;            // seed Eq. 1 as printed, F_s / (2 F_n)
};
RollResult run_roll(const Case& c, const ExperimentOptions& opt = {});

/// The rolling test as run_roll builds it: the lower plate z = 0 (pulled at roll.plate_speed along
/// x from `settle` s), the upper plate (the force sensor) at z = d on the grains, loaded by its
/// weight, and three grains at the corners of an equilateral triangle of side 3d, resting on the
/// lower plate. `propdune export liggghts --experiment roll` writes the same build.
struct RollBuild {
  dem::EngineSetup engine;
  dem::Wall lower, upper;
  std::vector<dem::Vec3> grains; // centres, m
  double radius = 0;             // m
  double weight = 0;             // N, the upper plate's
  double settle = 0;             // s: the upper plate comes to rest on the grains before the pull
  double total = 0;              // s, settle + roll.duration
  double average_from = 0;       // s: the sensor force is averaged from here to the end
};
RollBuild build_roll(const Case& c);
/// mu_r from the mean sensor force (N, the upper plate's pull along x) and the normal load on the
/// upper plate (N), shared by the three grains: the torque balance F_s / F_n and seed Eq. 1.
RollResult roll_result(const Case& c, double sensor_force, double normal_load);

struct BounceResult {
  double e_given = 0;
  double H = 0, H1 = 0, H2 = 0, S1 = 0, S2 = 0; // m, the virtual lab's measurements
  double V0 = 0, Vx = 0, Vy = 0;                // m/s, Eqs 2-3
  double e_measured = 0;                        // Eq. 4
  double e_direct = 0; // normal rebound speed / normal impact speed from the grain's velocity
};
BounceResult run_bounce(const Case& c, const ExperimentOptions& opt = {});

/// The bounce test as run_bounce builds it: the engine (its time step resolving the impact), the
/// inclined plate, the grain's start (at rest, drop_height above its first touch on the line x = 0)
/// and the run's length. `propdune export liggghts --experiment bounce` writes the same build.
struct BounceBuild {
  dem::EngineSetup engine;
  dem::Wall plate;
  dem::Vec3 start;
  double radius = 0;   // m
  double duration = 0; // s: past the deeper landing's free fall
};
BounceBuild build_bounce(const Case& c);


struct ReposeResult {
  double mu_s = 0, mu_r = 0;  // pp pair of the run
  double angle_eq5 = 0;       // rad, atan(H / L)
  double angle_fit = 0;       // rad, line fit of the free surface between 15 % and 85 % of H
  double H = 0, L = 0;        // m, pile height at the back wall and slope length (crest to toe)
  bool at_rest = false;
  double time = 0;            // s after the gate was removed
  std::size_t grains = 0;
  long steps = 0;
  double wall_seconds = 0;
};
ReposeResult run_repose(const Case& c, const ExperimentOptions& opt = {});

/// The collapse test as run_repose builds it: the engine, the cell's walls (the gate last, lifted
/// at repose.settle_time) and the loose column of grains (dem.seed fixes it). `propdune export
/// liggghts` writes the same build for LIGGGHTS, so both engines start from the same grains.
struct ReposeBuild {
  dem::EngineSetup engine;
  std::vector<dem::Wall> walls;
  std::vector<dem::Sphere> grains;
};
ReposeBuild build_repose(const Case& c);

/// Free-surface profile of a pile: the top of the grains in bins of width `bin` along x from 0.
std::vector<double> surface_profile(const dem::System& s, double length, double bin);
/// The same from grain centres and radii (a pile read from another engine's dump).
std::vector<double> surface_profile(std::span<const dem::Vec3> x, std::span<const double> radius, double length,
                                    double bin);
/// Eq. 5 and the line fit on a surface profile (heights at bin centres, bin width `bin`).
struct PileAngles {
  double H = 0;       // m, pile height at the back wall
  double L = 0;       // m, horizontal length of the slope, crest to toe
  double runout = 0;  // m, toe position from the back wall
  double angle_eq5 = 0, angle_fit = 0; // rad
};
PileAngles pile_angles(const std::vector<double>& profile, double bin, double grain_diameter);

/// The collapse test's rule for a pile at rest, one rule for every engine: from `rest_after_gate`
/// after the gate is lifted, the `rest_quantile` of the grains' speeds below repose.rest_speed (a
/// few rattlers at the surface may still move).
inline constexpr double rest_quantile = 0.99;
inline constexpr double rest_after_gate = 0.05; // s
/// The `q`-quantile of `speeds` (m/s; reordered); 0 when empty.
double speed_quantile(std::vector<double> speeds, double q);

} // namespace propdune::calib
