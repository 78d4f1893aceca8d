#pragma once
// propdune's DEM experiments for LIGGGHTS (Debian `liggghts` 3.8, `mpirun -np N liggghts -in
// in.liggghts`), and LIGGGHTS' results read back into propdune's measures (docs/design.md 7.5).
//
// Export writes, in a folder: in.liggghts (the deck), grains.data (the grains as propdune builds
// them, so both engines start from the same packing), README.md (how to run it on N ranks, what
// maps to what, what has no equivalent). The mapping of propdune's engine (dem/contact_law.hpp):
//   materials       type 1 = grains, type 2 = walls: youngsModulus, poissonsRatio peratomtype;
//                   coefficientRestitution, coefficientFriction, coefficientRollingFriction
//                   peratomtypepair (1-1 grain-grain, 1-2 grain-wall; 2-2 is never used)
//   contact         pair_style gran model hertz tangential history: the same Hertz-Mindlin
//                   springs and the same restitution damping (2 sqrt(5/6) beta, Tsuji)
//   rolling         constant_torque -> rolling_friction cdt, the grain-grain coefficient 2 mu_r
//                   (LIGGGHTS' lever is R*, propdune's 2 R*); none -> none; epsd is refused (its
//                   rolling stiffness has no LIGGGHTS equivalent: docs/design.md 7.5)
//   walls           fix wall/gran primitive planes (the gate unfixed at repose.settle_time)
//   time step       propdune's, checked by fix check/timestep/gran
//   output          dump custom (id type radius x y z vx vy vz) at dem.output_interval
// LIGGGHTS refuses a Young's modulus below 5e6 Pa in SI: the export refuses it too, naming the key.
// Import reads the dumps (dump.<step>.liggghts in the run folder) and measures the pile as propdune's own
// collapse test does (calib::surface_profile, calib::pile_angles: Eq. 5 and the line fit).
// The bounce test (Experiment::bounce): grains.data with the one grain of calib::build_bounce,
// plate.stl (the inclined plate as two triangles: fix mesh/surface, fix wall/gran ... mesh), the
// grain's path dumped into trajectory.liggghts; import_bounce measures it by seed Eqs 2-4.
// The tilt test (Experiment::tilt): calib::build_tilt's four grains in the plane's frame, gravity
// turned by an equal-style variable, the block one translating body (fix aveforce 0 0 0, fix nve,
// each grain a quarter of the plate's mass); its centroid into track.liggghts; import_tilt.
// The rolling test (Experiment::roll): calib::build_roll's three grains between two meshed plates
// (lower.stl pulled by fix move/mesh, upper.stl held where Hertz carries the plate's weight, its
// force by fix mesh/surface/stress into sensor.liggghts); import_roll.
#include <filesystem>
#include <string>
#include <vector>

#include "propdune/calib/experiments.hpp"
#include "propdune/core/case.hpp"

namespace propdune::liggghts {

/// The records the tilt, bounce and roll decks write in their run folder (beside the dumps
/// dump.<step>.liggghts), read back by the imports and cleared by run_deck before a run.
inline constexpr const char* bounce_trajectory_file = "trajectory.liggghts";
inline constexpr const char* tilt_track_file = "track.liggghts";
inline constexpr const char* roll_sensor_file = "sensor.liggghts";

/// The experiments that can be exported.
enum class Experiment { repose, bounce, tilt, roll };

struct ExportedDeck {
  std::vector<std::string> files; // written, relative to the folder
  std::vector<std::string> notes; // what maps only approximately
  long steps = 0;                 // LIGGGHTS steps the deck runs
  double time_step = 0;           // s, the deck's
  std::size_t grains = 0;
};

/// Write the deck of `experiment` for case `c` into `dir` (made if needed; files written
/// atomically). InputError naming the key for a value LIGGGHTS refuses.
ExportedDeck export_deck(const Case& c, Experiment experiment, const std::filesystem::path& dir);

/// One dump frame: the grains at one step.
struct DumpFrame {
  long step = 0;
  std::vector<int> id, type;
  std::vector<double> radius;
  std::vector<double> x, y, z, vx, vy, vz;
};
/// Read a LIGGGHTS `dump custom` file of one frame (ITEM: TIMESTEP / NUMBER OF ATOMS / BOX
/// BOUNDS / ATOMS id type radius x y z vx vy vz, columns in any order) of at most `max_bytes`.
/// InputError naming the file and line on anything else (a step, id or type that is not a whole
/// number in range, a radius <= 0, a non-finite value, a short row or frame).
DumpFrame read_dump(const std::filesystem::path& file, std::size_t max_bytes);
/// All frames of a dump file that holds many (the bounce test's trajectory), same checks.
std::vector<DumpFrame> read_dump_frames(const std::filesystem::path& file, std::size_t max_bytes);
/// The dump files of a run folder (dump.<step>.liggghts), in step order; one that is not a
/// regular file is refused.
std::vector<std::filesystem::path> dump_files(const std::filesystem::path& dir);

/// The collapse test measured from LIGGGHTS' last frame, as calib::run_repose measures its own.
/// InputError when the frame is empty, has more grains than the case's build, or is from less
/// than 0.05 s after the gate (propdune's rule).
struct ImportedRepose {
  long step = 0;
  long deck_steps = 0;         // the steps the case's deck runs
  bool complete = false;       // the last dump is the deck's last: LIGGGHTS ran to the end
  double time = 0;             // s after the gate was lifted
  std::size_t grains = 0;
  std::size_t lost = 0;        // grains of the build not in the dump (left the domain)
  double angle_eq5 = 0, angle_fit = 0; // rad
  double H = 0, L = 0;         // m
  double p99_speed = 0;        // m/s, the 99th percentile of the grains' speeds
  bool at_rest = false;        // p99_speed < repose.rest_speed
};
ImportedRepose import_repose(const Case& c, const std::filesystem::path& dir);

/// The bounce test measured from LIGGGHTS' trajectory (trajectory.liggghts) as calib::run_bounce
/// measures its own: the impact is the dump interval in which the grain's normal velocity turns
/// from into the plate to out of it; the free flights either side are parabolas under gravity,
/// solved exactly for the touch (the impact speed), the end of the contact (the collision point
/// x_c and the rebound speed) and the crossings of the depths H1, H2 below x_c (S1, S2); then
/// seed Eqs 2-4 (calib::reduce_bounce). InputError when the file holds no impact or the grain
/// does not reach both depths.
struct ImportedBounce {
  long frames = 0;
  double e_given = 0;    // the case's pw restitution
  double e_measured = 0; // Eqs 2-4 from S1, S2
  double e_direct = 0;   // normal rebound speed / normal impact speed
  double S1 = 0, S2 = 0; // m
  double V0 = 0;         // m/s, impact speed (Eq. 2)
};
ImportedBounce import_bounce(const Case& c, const std::filesystem::path& dir);

/// The tilt test measured from LIGGGHTS' track of the block's centroid (track.liggghts, a row
/// 'step x z tilt' every tilt.watch_steps) by propdune's rule (calib::run_tilt, calib::tilt_result):
/// the reference at the last look within the settling, the onset extrapolated from the looks past
/// slide_distance / 8 and slide_distance. InputError naming the file and line on a row that is not
/// four finite numbers, a step that does not rise within the deck's, or no rows.
struct ImportedTilt {
  long rows = 0;
  long last_step = 0, deck_steps = 0;
  bool complete = false; // the track reaches the deck's end
  calib::TiltResult result;
};
ImportedTilt import_tilt(const Case& c, const std::filesystem::path& dir);

/// The rolling test measured from LIGGGHTS' record of the upper plate's force (sensor.liggghts,
/// rows 'step fx fz', each the mean of the steps since the last): the rows wholly within the
/// pull's second half averaged, mu_r by the torque balance and seed Eq. 1 (calib::roll_result)
/// from |fx| and the normal load |fz| the plate carries. InputError naming the file and line on a
/// row that is not three finite numbers or a step that does not rise, or when no row lies in the
/// averaging window.
struct ImportedRoll {
  long rows = 0, rows_averaged = 0;
  long last_step = 0, deck_steps = 0;
  bool complete = false;
  double normal_load = 0; // N, on the upper plate
  calib::RollResult result;
};
ImportedRoll import_roll(const Case& c, const std::filesystem::path& dir);

} // namespace propdune::liggghts
