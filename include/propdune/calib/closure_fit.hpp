#pragma once
// The ROM's closures fitted to periodic bedload cells (docs/design.md section 6), in the ROM's own
// variables: for each cell, the ROM case of the cell's conditions (slot height = the cell's height
// H; bank height h = the cell's packed height, its grains' volume / (L W phi_b): the ROM's bank
// holding the same grains, so the ROM's open gap H - h is the cell's packed gap, robust where the
// sheared bed dilates; aperture W; flow Q = flow_rate W; the run's proppant, fluid and contacts)
// and the ROM's own
// rom::SlotModel::local(h, 0, Q, x) with a closure set whose free coefficients are the fit's
// parameters, so the ROM's friction law, its theta and its threshold are part of what is fitted:
//     q_pred = (q_salt + q_creep) / a(h)
// a(h) the ROM's bed availability, divided out: the cell's bed (glued floor + a settled bed
// deeper than the mobile layer) is the ROM's deep bank, a = 1, while the ROM's a(h) describes a
// bank thinning to a bare floor.
//
// Free coefficients (all three by default; a matrix may name a subset):
//   saltation.K                           fitted as ln K (K > 0)
//   creep.K                               fitted as ln K (K > 0)
//   shields.reference_friction_angle_deg  fitted as t = logit((phi - 5)/80): phi in (5, 85) deg;
//       it scales theta_c = theta_SW(D*) tan(phi_r(mu)) / tan(phi_ref), so the contact
//       parameters reach the threshold through the repose law phi_r(mu_s, mu_r).
// Standard errors: from the covariance of the transformed parameters (calib/least_squares.hpp),
// carried to the coefficients by the delta method (dK = K dt; dphi = 80 s (1 - s) dt), and scaled
// by sqrt(chi2/dof) when that is above 1 (the Birge ratio: the cells scatter about the ROM's law
// more than their stated errors, so the stated errors alone would understate the uncertainty).
// chi2 and dof are taken over the fitted cells that carry transport (n - p): a cell without any
// sits at the absolute floor below, far above its scatter, and would dilute the ratio (since
// 2026-12-25; closures/dem.toml was fitted before, its errors ~16 % too small, docs/results.md 5.2).
// Weights: sigma_i = max(sqrt(stderr_i^2 + (f q_i)^2), q*_0 sqrt(R g d^3)): the cell's batch-mean
// standard error with a relative floor f (default 5 %: what batch means of a correlated series
// and the cell's finite size leave unmeasured) and an absolute one at the no-transport resolution
// q*_0 (1e-4). Cells where transport never started (q* < q*_0) stay in the fit as observations
// of about 0 with that sigma: the threshold is fitted there.
// Validity of a cell (optional, ClosureFitOptions::static_base_diameters = s > 0): a cell whose
// transport layer reaches its glued floor, i.e. whose 5 % flux quantile lies less than s d above
// the floor layer's top, is excluded (neither fitted nor held out): there the whole mobile bed
// slides as a plug, its flux is set by the cell's finite bed (bed_depth) and the channel it opens,
// while the ROM's law is the transport over a deep bank with a static base (docs/design.md
// section 6). Cells without transport stay (they observe the threshold).
// Repose law (optional): phi_r = a0 + a1 mu_s + a2 sqrt(mu_r) (deg) fitted to a repose sweep's
// runs at rest (their surface-fit angle by default, ReposeAngle) with standard errors (the scatter estimated from the residuals), before the
// transport fit, which then sees the new phi_r.
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "propdune/calib/bedload.hpp"
#include "propdune/calib/least_squares.hpp"
#include "propdune/closures/closure_set.hpp"
#include "propdune/core/case.hpp"
#include "propdune/rom/model.hpp"

namespace propdune::calib {

/// The coefficients the fit may free, by their keys in a closure-set file.
inline constexpr std::string_view kFitSaltationK = "saltation.K";
inline constexpr std::string_view kFitCreepK = "creep.K";
inline constexpr std::string_view kFitReferenceAngle = "shields.reference_friction_angle_deg";
std::vector<std::string> default_free_coefficients();
/// The validity rule's largest static base (grain diameters): beyond it a cell has no bed to keep one.
inline constexpr double kMaxStaticBaseDiameters = 20.0;

/// One run of a matrix as the fit sees it.
struct CellObservation {
  std::string id;
  Case c;          // the run's case (proppant, fluid, contacts, slot)
  BedloadResult r; // what the cell measured
};

/// The ROM case of a cell's conditions: slot height the cell's height, aperture its W, length its L,
/// one finite volume, a vertical well, the run's fluid, proppant, contacts, wall roughness and
/// gravity, no schedule. InputError when the result lacks the geometry (height, aperture, a packed
/// height below the top).
Case rom_case_of_cell(const Case& c, const BedloadResult& r);

/// The ROM at a cell's conditions (see the header).
struct CellPrediction {
  rom::LocalTransport local; // SlotModel::local(h, 0, Q, L)
  double bank_height = 0;    // m, h = the cell's packed height
  double flow = 0;           // m^3/s, Q = flow_rate W
  double availability = 0;   // a(h), divided out
  double flux = 0;           // m^2/s, q_pred = (q_salt + q_creep) / a(h)
  closures::BedShear friction{}; // SlotModel::channel_friction(h, Q): the channel against the cell's
};
CellPrediction predict_cell(const Case& c, const BedloadResult& r, const closures::ClosureSet& set);

/// The set with one free coefficient set to `value` (its file's units: deg for the angle).
void set_coefficient(closures::ClosureSet& set, std::string_view name, double value);
double coefficient(const closures::ClosureSet& set, std::string_view name);

/// One run of a repose sweep; `confinement` = mu_w d / W of its cell (the faces' friction, the
/// grains' Sauter diameter over the cell's depth), the variable of the repose law's wall term.
struct ReposeObservation {
  double mu_s = 0, mu_r = 0, angle_deg = 0, confinement = 0;
};
/// Which of a collapse run's two angles the repose law is fitted to. The ROM's phi_r is the slope
/// a face stands at (its avalanche threshold), so the default is the line fit of the free surface
/// between 15 % and 85 % of the pile's height; Eq. 5's atan(H/L) also carries the toe's rounding
/// and the grains that roll on beyond it (docs/results.md 3), and is kept for the seed's measure.
enum class ReposeAngle { surface_fit, eq5 };
std::string_view repose_angle_name(ReposeAngle a); // "surface-fit" or "eq5"

/// The runs at rest of a sweep.json (calib/repose_sweep.hpp), their angle by `angle`; `excluded`
/// counts those not at rest. InputError naming the file and the fault.
struct ReposeSweepData {
  std::vector<ReposeObservation> runs;
  std::size_t excluded = 0;
  std::string file;
  ReposeAngle angle = ReposeAngle::surface_fit;
};
ReposeSweepData read_repose_sweep_runs(const std::filesystem::path& sweep_json,
                                       ReposeAngle angle = ReposeAngle::surface_fit);
/// Several sweeps (cells of several depths or faces) as one data set; `file` lists them.
ReposeSweepData read_repose_sweeps(const std::vector<std::filesystem::path>& sweep_jsons,
                                   ReposeAngle angle = ReposeAngle::surface_fit);

/// phi_r = a0 + a1 mu_s + a2 sqrt(mu_r) (deg) by calib::fit_least_squares, with standard errors;
/// where the runs span two or more confinements x = mu_w d / W, also the wall coefficient c_w of
/// tan phi = tan phi_r + c_w x (closures::ClosureSet::repose_angle), and phi_r is then the
/// unconfined angle. With one confinement c_w is not fitted (`wall_fitted` false, c_w = 0).
struct ReposeLawFit {
  double a0 = 0, a1 = 0, a2 = 0;          // deg
  double a0_se = 0, a1_se = 0, a2_se = 0; // deg
  bool wall_fitted = false;
  double wall = 0, wall_se = 0;           // c_w
  double confinement_min = 0, confinement_max = 0;
  closures::InputRange mu_s_range{}, mu_r_range{}; // the sweeps' pp contact pairs
  double rms_deg = 0;
  std::size_t runs = 0, excluded = 0;
  std::string source; // the sweep file
  ReposeAngle angle = ReposeAngle::surface_fit;
};
ReposeLawFit fit_repose_law(const ReposeSweepData& data);

struct ClosureFitOptions {
  std::vector<std::string> free{};        // empty: default_free_coefficients()
  double relative_floor = 0.05;           // f of the weights, in [0, 1)
  double no_transport_flux_star = 1e-4;   // q*_0
  HoldOut hold_out{};                     // runs held out, by their index in the matrix
  std::optional<ReposeLawFit> repose{};   // applied to the set before the transport fit
  /// Coefficients held at a stated value (not the base set's, not fitted): a term the data rule out.
  std::vector<std::pair<std::string, double>> fixed{};
  /// s of the validity rule (see the header), in grain diameters; 0: every cell is used.
  double static_base_diameters = 0;
};

struct FittedCoefficient {
  std::string name;   // the set's key
  double value = 0, standard_error = 0, start = 0; // in the key's units
};

/// One run at the fitted coefficients.
struct CellFitRow {
  std::string id;
  bool held_out = false;
  bool no_transport = false;   // q* < q*_0
  bool excluded = false;       // outside the validity rule: not fitted, not held out
  double static_base = 0;      // (transport-layer bottom - floor-layer top) / d; 0 without transport
  double gap_diameters = 0;    // the cell's packed gap H - h (the ROM's open gap) / d
  double flow_rate = 0;        // m^2/s
  double shields_cell = 0;     // the cell's theta
  double u_star_cell = 0;      // m/s, the cell's
  double flux = 0, flux_stderr = 0, flux_star = 0; // m^2/s, m^2/s, -
  double sigma = 0;            // m^2/s, the weight's standard error
  double rom_shields = 0, rom_critical_shields = 0, rom_u_star = 0; // the ROM's theta, theta_c, u* (m/s)
  double predicted = 0;        // m^2/s, q_pred
  double residual = 0;         // m^2/s, q - q_pred
  // The channel's friction, the cell's against the ROM's at the same packed gap and flow rate
  // (docs/design.md 2.2.1): the pressure gradient (Pa/m) and the bed shear (Pa; the cell's is its
  // total shear at its bed surface z_b, the ROM's the bank's at the packed height).
  double cell_pressure_gradient = 0, rom_pressure_gradient = 0;
  double cell_bed_shear = 0, rom_bed_shear = 0;
};

struct ClosureFit {
  closures::ClosureSet set;     // the base set with the fitted values (and the repose law when fitted)
  std::string base_set;         // the base set's name
  std::vector<FittedCoefficient> coefficients;
  /// Covariance of the coefficients (their units), by the delta method from the transformed
  /// parameters' (J^T W J)^-1: C_jk = (dc_j/dt_j) (dc_k/dt_k) C_t,jk. For propagating the fit's
  /// uncertainty into ROM results (calib/closure_report.hpp).
  std::vector<std::vector<double>> covariance;
  std::optional<ReposeLawFit> repose;
  std::vector<CellFitRow> rows; // every run, in the matrix's order
  double rms = 0;               // m^2/s, fitted runs
  double chi2 = 0, chi2_per_dof = 0;
  std::size_t dof = 0;
  int iterations = 0;
  /// On the runs held out: the rms error, and the largest |q - q_pred| / max(|q|, q*_0 sqrt(R g d^3))
  /// (q*_0 = no_transport_flux_star: a cell without transport is measured at the flux that counts as none).
  double hold_out_rms = 0, hold_out_max_relative = 0;
  std::string hold_out_worst_id; // the held-out run of the largest relative error ("" with none held out)
  std::vector<std::string> fitted_ids, held_ids, excluded_ids;
  double static_base_diameters = 0; // the validity rule's s (0: none)
  std::vector<std::pair<std::string, double>> fixed; // held at these values (written into the set)
  closures::SetInputRange range; // of the runs fitted and held out (not the excluded ones)
  /// The base set as it stands (no coefficient fitted or fixed) on the same runs and weights: is
  /// the fit better than the set a user would otherwise run?
  struct BaseSetError {
    double rms = 0, chi2_per_point = 0;                // on the runs fitted: chi2 / runs (it fits nothing)
    double hold_out_rms = 0, hold_out_max_relative = 0; // on the runs held out
    std::string hold_out_worst_id;                       // the run of that largest error
  } base_error;
  double relative_floor = 0, no_transport_flux_star = 0;
};

/// Fits the free coefficients of `base` to the cells (see the header). InputError for a bad free
/// coefficient name, a floor out of range, too few runs kept for the coefficients; SolverError when
/// the fit fails or a fitted value lies outside what a closure set may hold.
ClosureFit fit_closures(const closures::ClosureSet& base, const std::vector<CellObservation>& cells,
                        const ClosureFitOptions& opt = {});

/// [provenance] of a set fitted now from `matrix`: PROPDUNE_VERSION, the build's git commit, the
/// matrix file, the date (UTC).
closures::SetProvenance fit_provenance(const std::filesystem::path& matrix);

/// The fitted set's file: the base set's file `base_text` with the fitted values replaced, [set]
/// named `name` with `description` and a provenance that says what was fitted from what, and the
/// tables [fit], [range], [provenance]. Serialised by toml++ (the base file's comments are not kept).
std::string fitted_set_toml(const ClosureFit& fit, std::string_view base_text, const closures::SetProvenance& prov,
                            std::string_view name, std::string_view description);
/// Write `text` to `file` atomically, then load it back (closures::load_closure_set): a file that
/// does not load is a SolverError (and is removed). Returns the loaded set.
closures::ClosureSet write_fitted_set(const std::filesystem::path& file, std::string_view text);

nlohmann::json closure_fit_json(const ClosureFit& fit);

} // namespace propdune::calib
