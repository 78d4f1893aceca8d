#pragma once
// A closure set: the coefficients and law choices of the ROM, loaded by name from the top-level
// closures/ folder (one TOML file per set, with its provenance). Every result names its set.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "propdune/closures/laws.hpp"
#include "propdune/core/case.hpp"
#include "propdune/core/params.hpp"

namespace propdune::closures {

/// How the ROM's layer-averaged suspension settles onto the bank and takes up what it entrains.
enum class SuspensionProfile {
  cloud,  // the cloud model: the suspension's mean height is a state, its profile closes the
          // settling flux (closures/suspension_profile.hpp); ballistic in laminar flow
  rouse,  // well mixed: settles at w_s c_mean, E_s scaled to the layer by the Rouse ratio
  uniform // well mixed, E_s taken as the layer average
};

enum class CreepWeight {
  submerged, // the layer weighs (rho_s - rho_f) g: physically right under water
  paper,     // the seed's Eq. 27 as printed: rho_s g (an aeolian law)
};

/// A closed interval of one input, [min, max].
struct InputRange {
  double min = 0, max = 0;
  bool contains(double v) const; // with a relative slack of 1e-9 (a value written and read back)
};

/// [fit] of a set fitted from DEM runs (calib/closure_fit.hpp): how well the fit did.
struct SetFitRecord {
  // Standard errors of the fitted coefficients (absent: not fitted), in the coefficients' units.
  std::optional<double> saltation_K, creep_K, reference_friction_angle_deg;
  std::optional<double> repose_a0_deg, repose_a1_deg, repose_a2_deg, repose_wall_coefficient;
  double rms_residual = 0;         // m^2/s, of the fitted runs' flux
  double chi2_per_dof = 0;         // weighted
  double hold_out_rms = 0;         // m^2/s, on the held-out runs (0 when none)
  double hold_out_max_relative = 0; // max |q - q_pred| / |q| on them
  int runs_fitted = 0, runs_held_out = 0;
  std::vector<std::string> run_ids;  // fitted runs
  std::vector<std::string> held_out_ids;
  // The cells' validity rule (calib/closure_fit.hpp): the static base it asked for (grain
  // diameters; 0: none) and the runs it excluded (neither fitted nor held out).
  double static_base_diameters = 0;
  std::vector<std::string> excluded_ids;
};

/// [range] of a fitted set: the range of each input its matrix covered. The ROM warns outside it.
struct SetInputRange {
  InputRange gap_diameters;      // open gap over the bed / d
  InputRange flow_rate;          // m^2/s per unit aperture
  InputRange rom_shields;        // the ROM's theta at the cells' conditions
  InputRange density_ratio;      // rho_s / rho_f
  InputRange diameter_aperture;  // d / W
  InputRange pp_static_friction, pp_rolling_friction, pp_restitution;
  InputRange pw_static_friction, pw_rolling_friction, pw_restitution;
  std::optional<InputRange> repose_confinement; // mu_w d / W of the repose sweeps' cells (wall term fitted)
  std::optional<InputRange> repose_pp_static_friction, repose_pp_rolling_friction; // the repose sweeps' pairs
};

/// [provenance] of a fitted set: what made it.
struct SetProvenance {
  std::string version;    // PROPDUNE_VERSION
  std::string git_commit; // of the build ("unknown" outside a git tree)
  std::string matrix;     // the matrix file fitted
  std::string date;       // UTC, ISO 8601
  std::string runs_note;  // runs made by other builds (calib::runs_of_other_builds), "" if none; in the text only
};

struct ClosureSet {
  std::string name;
  std::string description;
  std::string provenance;
  std::string path; // file it was read from

  // settling
  DragCurve drag_curve;
  bool wall_factor;

  // thresholds: theta_c = theta_c,Soulsby(D*) * tan(phi_bed) / tan(reference angle), phi_bed =
  // repose angle below; slope-corrected per face.
  double shields_reference_angle; // rad
  double shields_width;           // softplus width in Shields units

  // bedload
  double saltation_K;
  double creep_K;
  CreepWeight creep_weight;
  double creep_layer_fraction; // eps-bar of Eq. 27
  double creep_c;              // 1.5 in Eq. 27
  double creep_mu_m_scale;     // mu_m = scale * mu_s(pp)
  double creep_mu_d_scale;     // mu_d = scale * mu_r(pp)

  // resuspension (Garcia & Parker 1991)
  double entrainment_A;
  double entrainment_scale;

  // the suspension's vertical structure (docs/design.md section 2.3.8)
  SuspensionProfile suspension_profile;
  double suspension_diffusivity; // eps = coefficient x (Churchill's turbulent share) x u*_b x R_h

  // angle of repose of the bank: phi_r[deg] = a0 + a1 mu_s + a2 sqrt(mu_r), fitted to DEM
  // collapse tests (seed Table 5), steepened by the faces' friction in a narrow slot:
  //   tan phi = tan phi_r + c_w mu_w d / W   (docs/design.md 2.3.5; Taberlet et al. 2003)
  double repose_a0, repose_a1, repose_a2; // deg
  double repose_wall = 0;                 // c_w; 0: the law as measured, no confinement term

  // avalanche: downhill flux K_a avalanche_ramp(|S| - tan phi_r, w) where the slope S exceeds
  // repose (none at or below it); a face fed at a flux q stands about w + q / K_a (in slope) above.
  double avalanche_K; // m^2/s
  double avalanche_onset_width; // slope units

  // the bank's share of the friction (closures/bed_shear.hpp): k_b = d (grain + mobile theta_b)
  bool einstein_partition;      // false: the smooth duct's mean wall shear for the bank too
  double bank_grain_roughness;  // k_b / d at rest
  double bank_mobile_roughness; // d(k_b / d) / d theta_b

  // bed availability: transport vanishes smoothly as the bed thins below a few grains
  double availability_diameters;

  // the inlet: a bank cannot block a velocity inlet that passes faster than the bank's face
  // withstands (laws.hpp, face_holding_velocity); the inflow carries the blocking grains into
  // suspension (docs/design.md section 2.3.9). false: the inlet wall holds the bank like any wall.
  bool inflow_clears_inlet;
  double inlet_sweep_ratio; // speed of the swept layer over the inflow's excess U_in - U_hold
  // a horizontal well's slurry: mixed over the inlet's height (false), or flown from the perforations
  // and landed on the bank along the grains' trajectories (true; docs/design.md section 2.3.10)
  bool perforation_stream;

  // A set fitted from DEM runs carries these (optional tables; the literature sets have none).
  std::optional<SetFitRecord> fit;
  std::optional<SetInputRange> range;
  std::optional<SetProvenance> fit_provenance;

  /// Angle of repose (rad) for the proppant-proppant contact parameters and, with c_w > 0, the
  /// faces' friction k.pw_static_friction over the grain-to-aperture ratio d / W.
  double repose_angle(const Contacts& k, double diameter_over_aperture = 0) const;
  /// Creep-law parameters for a case.
  CreepParams creep_params(const Case& c) const;
};

/// Folder of the bundled closure sets: $PROPDUNE_CLOSURES; else, installed, <prefix>/share/propdune/closures
/// beside <prefix>/bin (found from /proc/self/exe); else the source tree's closures/ (an uninstalled build).
std::filesystem::path closures_dir();
/// The declaration of a closure set's keys (bounds, docs, the field each sets), as for the case file.
const std::vector<BasicTableSpec<ClosureSet>>& closure_set_spec();
/// The closure-set part of `propdune reference` (Markdown).
std::string closure_set_reference_markdown();
/// `propdune reference` (Markdown): the case file (case_tables_reference_markdown), then the
/// closure-set files.
std::string case_file_reference_markdown();
/// Load a set by name ("default", "paper") from closures_dir(), or from a path ending in .toml
/// (a regular file of at most 1 MiB).
/// Throws InputError naming the file, key, value and allowed range; lists the available sets
/// when the name is unknown.
ClosureSet load_closure_set(std::string_view name_or_path);
std::vector<std::string> available_closure_sets();

/// Warnings for a case outside the [range] a fitted set covers (none for a set without one): one
/// line per input out of range, naming it, the case's value and the range. The in-slot quantities
/// (the open gap over the bank, the ROM's theta) are checked where given, at the equilibrium
/// height (rom::range_warnings); the flow rate per unit aperture of every pumping stage is.
struct InSlotConditions {
  std::optional<double> gap;    // m, H - h
  std::optional<double> shields; // the ROM's theta there
};
std::vector<std::string> range_warnings(const ClosureSet& set, const Case& c, const InSlotConditions& at = {});

/// Least-squares fit of the repose law phi = a0 + a1 mu_s + a2 sqrt(mu_r) (deg) to DEM
/// collapse results (GSL multifit). Returns {a0, a1, a2, rms residual in deg}.
struct ReposeFit {
  double a0, a1, a2, rms_deg;
};
ReposeFit fit_repose(const std::vector<double>& mu_s, const std::vector<double>& mu_r,
                     const std::vector<double>& angle_deg);

} // namespace propdune::closures
