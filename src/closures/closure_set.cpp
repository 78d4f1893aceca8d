// Loading closure sets (closures/*.toml) and the repose-law fit. The keys of a closure set are
// declared like the case file's (core/params.hpp): bounds, docs, the field each sets; one reader
// (io/param_reader.hpp) reads both, and `propdune reference` documents both.
#include "propdune/closures/closure_set.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <numbers>
#include <system_error>

#include <fmt/format.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multifit.h>
#include <toml++/toml.h>

#include "propdune/io/param_reader.hpp"
#include "propdune/core/error.hpp"
#include "propdune/core/gsl_error_guard.hpp"
#include "propdune/io/files.hpp"

// Declarations name only the fields they need; the others take their defaults.
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"

namespace propdune::closures {
namespace {

constexpr double deg = std::numbers::pi / 180.0;
/// Friction angles (deg) a set may give or its repose law may reach: the law phi_r = a0 + a1 mu_s
/// + a2 sqrt(mu_r) is a linear fit that extrapolates outside its data, and the model needs
/// 0 < tan(phi) < infinity (slope factor, Shields scaling, avalanche onset). 5..60 deg keeps tan
/// between 0.09 and 1.7 and spans, with margin, the repose angles of sands and proppants (seed
/// Table 5: 15.6..24.4 deg in DEM, 24.2 deg in the lab).
constexpr double kMinFrictionAngleDeg = 5.0, kMaxFrictionAngleDeg = 60.0;
/// The Shields curve's reference angle only scales the threshold by 1 / tan(reference): up to 85 deg
/// (tan 11.4) it stays finite and positive, which a DEM fit of the threshold may need (the fit's
/// transform keeps it in (5, 85) deg, calib/closure_fit.hpp).
constexpr double kMaxReferenceAngleDeg = 85.0;
/// A closure set is a small file: larger ones are refused before they are parsed.
constexpr std::size_t kMaxSetBytes = std::size_t{1} << 20;

using K = ParamKind;
using Spec = BasicParamSpec<ClosureSet>;
using Table = BasicTableSpec<ClosureSet>;
using SetScope = ParamScope<ClosureSet>;

// The ClosureSet field a key sets, and its scale from the file's unit.
#define SET(field) [](ClosureSet& s, std::size_t, const ParamValue& v) { s.field = v.si; }
#define SET_DEG(field) [](ClosureSet& s, std::size_t, const ParamValue& v) { s.field = v.si * deg; }
#define SET_TEXT(field) [](ClosureSet& s, std::size_t, const ParamValue& v) { s.field = v.text; }

Spec number(std::string_view key, double lo, double hi, std::string_view doc,
            std::function<void(ClosureSet&, std::size_t, const ParamValue&)> bind) {
  return Spec{key, K::quantity, units::Dim::dimensionless, {}, lo, hi, doc, {}, "required", std::move(bind)};
}
Spec text(std::string_view key, std::string_view doc, std::function<void(ClosureSet&, std::size_t, const ParamValue&)> bind) {
  return Spec{key, K::text, units::Dim::dimensionless, {}, 0, 0, doc, {}, "required", std::move(bind)};
}
Spec choice(std::string_view key, std::vector<std::string_view> choices, std::string_view doc,
            std::function<void(ClosureSet&, std::size_t, const ParamValue&)> bind) {
  return Spec{key, K::choice, units::Dim::dimensionless, {}, 0, 0, doc, std::move(choices), "required",
              std::move(bind)};
}
Spec flag(std::string_view key, std::string_view doc, std::function<void(ClosureSet&, std::size_t, const ParamValue&)> bind) {
  return Spec{key, K::boolean, units::Dim::dimensionless, {}, 0, 1, doc, {}, "required", std::move(bind)};
}
/// A table of a closure set: every key is required (a set states all its coefficients), but for
/// one given a stated default by with_default (a term added after the sets were written).
Table table(std::string_view name, std::string_view doc, std::vector<Spec> params) {
  std::vector<std::string_view> keys;
  for (const auto& p : params)
    if (p.default_text == "required") keys.push_back(p.key);
  Table t{name, false, true, doc, std::move(params), {}};
  t.rules.push_back({"every key is required", "", true,
                     [keys](const SetScope& s) -> std::optional<BasicRule<ClosureSet>::Broken> {
                       for (auto k : keys)
                         if (!s.given(k)) return BasicRule<ClosureSet>::Broken{std::string(k), "missing required key"};
                       return {};
                     }});
  return t;
}

// The tables of a set fitted from DEM runs ([fit], [range], [provenance]; calib/closure_fit.hpp):
// optional, so the literature sets load unchanged; once given, their `required` keys are.
Table optional_table(std::string_view name, std::string_view doc, std::vector<Spec> params,
                     std::vector<std::string_view> required) {
  Table t{name, false, false, doc, std::move(params), {}};
  t.rules.push_back({"the keys without '(optional)' are required", "", true,
                     [required](const SetScope& s) -> std::optional<BasicRule<ClosureSet>::Broken> {
                       for (auto k : required)
                         if (!s.given(k)) return BasicRule<ClosureSet>::Broken{std::string(k), "missing required key"};
                       return {};
                     }});
  return t;
}
/// A key that may be absent (no default, not derived): a coefficient the fit left alone.
Spec optional_number(std::string_view key, double lo, double hi, std::string_view doc,
                     std::function<void(ClosureSet&, std::size_t, const ParamValue&)> bind) {
  Spec p = number(key, lo, hi, doc, std::move(bind));
  p.default_text = "absent: not fitted";
  p.derive = [](const SetScope&) { return std::optional<ParamValue>{}; };
  return p;
}
/// A key that may be absent, read as `absent` says (the field's default value).
Spec with_default(Spec p, std::string_view absent) {
  p.default_text = absent;
  p.derive = [](const SetScope&) { return std::optional<ParamValue>{}; };
  return p;
}
/// A key read by the set's own code (an array): a [min, max] pair or a list of run ids.
Spec special(std::string_view key, double lo, double hi, std::string_view doc) {
  return Spec{key, K::special, units::Dim::dimensionless, {}, lo, hi, doc, {}, "required", {}};
}

#define SET_FIT(field) [](ClosureSet& s, std::size_t, const ParamValue& v) { s.fit->field = v.si; }
#define SET_FIT_INT(field) [](ClosureSet& s, std::size_t, const ParamValue& v) { s.fit->field = static_cast<int>(v.si); }
#define SET_PROV(field) [](ClosureSet& s, std::size_t, const ParamValue& v) { s.fit_provenance->field = v.text; }

Spec integer(std::string_view key, double lo, double hi, std::string_view doc,
             std::function<void(ClosureSet&, std::size_t, const ParamValue&)> bind) {
  return Spec{key, K::integer, units::Dim::dimensionless, {}, lo, hi, doc, {}, "required", std::move(bind)};
}

/// The [min, max] fields of [range], by key.
InputRange* range_field(SetInputRange& r, std::string_view key) {
  if (key == "gap_diameters") return &r.gap_diameters;
  if (key == "flow_rate_m2_per_s") return &r.flow_rate;
  if (key == "rom_shields") return &r.rom_shields;
  if (key == "density_ratio") return &r.density_ratio;
  if (key == "diameter_aperture_ratio") return &r.diameter_aperture;
  if (key == "pp_static_friction") return &r.pp_static_friction;
  if (key == "pp_rolling_friction") return &r.pp_rolling_friction;
  if (key == "pp_restitution") return &r.pp_restitution;
  if (key == "pw_static_friction") return &r.pw_static_friction;
  if (key == "pw_rolling_friction") return &r.pw_rolling_friction;
  if (key == "pw_restitution") return &r.pw_restitution;
  if (key == "repose_confinement") return &r.repose_confinement.emplace();
  if (key == "repose_pp_static_friction") return &r.repose_pp_static_friction.emplace();
  if (key == "repose_pp_rolling_friction") return &r.repose_pp_rolling_friction.emplace();
  return nullptr;
}

/// The array keys of the fitted tables: [range]'s [min, max] pairs, [fit]'s run ids.
void read_array_key(const Spec& p, io::detail::ParamReader<ClosureSet>& r) {
  const toml::node* n = r.node(p.key);
  if (!n) return; // a required one is named by the table's rule
  ClosureSet& s = r.target();
  const toml::array* a = n->as_array();
  if (p.key == "run_ids" || p.key == "held_out_ids" || p.key == "excluded_ids") {
    if (!a) r.fail(p.key, "expected an array of run ids (strings)");
    auto& ids = p.key == "run_ids" ? s.fit->run_ids : p.key == "held_out_ids" ? s.fit->held_out_ids : s.fit->excluded_ids;
    for (const auto& e : *a) {
      if (!e.is_string()) r.fail(p.key, fmt::format("expected strings, got {}", io::detail::text_of(e)));
      ids.push_back(r.string_of(p.key, e));
    }
    return;
  }
  InputRange* field = range_field(*s.range, p.key);
  if (!field) return;
  if (!a || a->size() != 2)
    r.fail(p.key, fmt::format("expected [min, max] (two numbers in {} .. {}), got {}", io::detail::fmt_si(p.min),
                              io::detail::fmt_si(p.max), io::detail::text_of(*n)));
  double v[2];
  for (std::size_t i = 0; i < 2; ++i) {
    const toml::node& e = *a->get(i);
    auto d = e.value<double>();
    if (!d || e.is_boolean() || e.is_string() || !io::detail::in_bounds(*d, p.min, p.max))
      r.fail(p.key, fmt::format("{} = {} is not a number in {} .. {}", i == 0 ? "min" : "max", io::detail::text_of(e),
                                io::detail::fmt_si(p.min), io::detail::fmt_si(p.max)));
    v[i] = *d;
  }
  if (v[0] > v[1]) r.fail(p.key, fmt::format("min {} is above max {}", v[0], v[1]));
  *field = InputRange{v[0], v[1]};
}

} // namespace

const std::vector<BasicTableSpec<ClosureSet>>& closure_set_spec() {
  static const std::vector<Table> spec = {
      table("set", "Identification of the set; every result names it.",
            {text("name", "Set name.", SET_TEXT(name)), text("description", "What the set is.", SET_TEXT(description)),
             text("provenance", "Where its coefficients come from.", SET_TEXT(provenance))}),
      table("settling", "Settling velocity of a grain.",
            {choice("drag_curve", {"brown_lawler", "schiller_naumann", "clift_grace_weber"}, "Single-sphere drag curve.",
                    [](ClosureSet& s, std::size_t, const ParamValue& v) {
                      s.drag_curve = v.text == "brown_lawler"       ? DragCurve::brown_lawler
                                     : v.text == "schiller_naumann" ? DragCurve::schiller_naumann
                                                                    : DragCurve::clift_grace_weber;
                    }),
             flag("wall_factor", "Hindrance of a sphere between the two fracture faces.",
                  [](ClosureSet& s, std::size_t, const ParamValue& v) { s.wall_factor = v.si != 0; })}),
      table("shields", "Threshold of motion: Soulsby-Whitehouse scaled by tan(repose) / tan(reference).",
            {number("reference_friction_angle_deg", kMinFrictionAngleDeg, kMaxReferenceAngleDeg,
                    "Friction angle (deg) of the sand of the Shields curve.",
                    SET_DEG(shields_reference_angle)),
             number("softplus_width", 1e-5, 0.2, "Width of the smooth threshold, Shields units.", SET(shields_width))}),
      table("saltation", "Bedload by saltation (Meyer-Peter & Mueller form).",
            {number("K", 0, 1000, "Prefactor (8: Meyer-Peter & Mueller 1948; 0: none; a DEM-fitted set may need more: docs/design.md section 6).", SET(saltation_K))}),
      table("creep", "Creep of the surface layer (seed Eq. 27).",
            {number("K", 0, 1e3, "Prefactor K_c.", SET(creep_K)),
             choice("weight", {"submerged", "paper"},
                    "Weight of the layer: submerged (rho_s - rho_f) g, or paper (rho_s g, Eq. 27 as printed).",
                    [](ClosureSet& s, std::size_t, const ParamValue& v) {
                      s.creep_weight = v.text == "paper" ? CreepWeight::paper : CreepWeight::submerged;
                    }),
             number("layer_solid_fraction", 0.05, 0.74, "Solid fraction eps-bar of the sheared layer.",
                    SET(creep_layer_fraction)),
             number("c", 1e-3, 100, "Constant c of Eq. 27 (1.5).", SET(creep_c)),
             number("mu_m_scale", 0.01, 10, "mu_m = scale x contacts.pp_static_friction.", SET(creep_mu_m_scale)),
             number("mu_d_scale", 0, 10, "mu_d = scale x contacts.pp_rolling_friction.", SET(creep_mu_d_scale))}),
      table("resuspension", "Entrainment into suspension (Garcia & Parker 1991).",
            {number("A", 0, 1e-3, "Prefactor A (1.3e-7).", SET(entrainment_A)),
             number("scale", 0, 1e3, "Scale factor on the entrainment rate.", SET(entrainment_scale))}),
      table("suspension", "The suspension's vertical structure over the bank (docs/design.md section 2.3.8).",
            {choice("profile", {"cloud", "rouse", "uniform"},
                    "cloud: the suspension's mean height is carried and its profile (uniform cloud with a mixing "
                    "tail) sets the settling flux, ballistic in laminar flow, the exponential equilibrium in "
                    "turbulent flow; rouse: well mixed over the gap, E_s divided by the Rouse ratio c_b / c_mean; "
                    "uniform: well mixed, E_s as the layer mean.",
                    [](ClosureSet& s, std::size_t, const ParamValue& v) {
                      s.suspension_profile = v.text == "cloud"   ? SuspensionProfile::cloud
                                             : v.text == "rouse" ? SuspensionProfile::rouse
                                                                 : SuspensionProfile::uniform;
                    }),
             number("diffusivity_coefficient", 0, 10,
                    "Vertical grain diffusivity eps = coefficient x u*_b x R_h x the flow's turbulent share (0 in "
                    "laminar flow); 0.0683 = kappa / 6, the depth mean of the parabolic eddy diffusivity, Schmidt "
                    "number 1. Used by profile = cloud.",
                    SET(suspension_diffusivity))}),
      table("repose",
            "Angle of repose of the bank: phi_r [deg] = a0 + a1 mu_s + a2 sqrt(mu_r), and in a slot of aperture W "
            "tan phi = tan phi_r + wall_coefficient x mu_w x d / W (docs/design.md 2.3.5).",
            {number("a0_deg", -90, 90, "a0 (deg).", SET(repose_a0)),
             number("a1_deg", -200, 200, "a1 (deg).", SET(repose_a1)),
             number("a2_deg", -500, 500, "a2 (deg).", SET(repose_a2)),
             with_default(number("wall_coefficient", 0, 100,
                                 "c_w: the faces' friction mu_w (contacts.pw_static_friction) steepens a bank between "
                                 "faces W apart by c_w mu_w d / W in tan phi (Taberlet et al. 2003, Phys. Rev. Lett. "
                                 "91, 264301: tan theta = mu + mu_w h / W, h the moving layer's depth, here taken "
                                 "as a multiple of d); fitted from collapse tests in cells of several depths.",
                                 SET(repose_wall)),
                          "0: the law as measured, no confinement term")}),
      table("avalanche",
            "Downhill flux K ramp(|S| - tan phi_r) where the slope S exceeds repose, none at or below it "
            "(docs/design.md 2.3.5).",
            {number("K", 0, 10, "K_a (m^2/s).", SET(avalanche_K)),
             number("onset_width", 1e-4, 1,
                    "w, slope units: the flux rises from 0 at repose over an excess of 2 w (a C2 ramp), then "
                    "as K (excess - w).",
                    SET(avalanche_onset_width))}),
      table("bed_friction",
            "The bank's share of the friction in the channel over it (docs/design.md section 2.2.1).",
            {choice("partition", {"einstein", "mean"},
                    "einstein: the bank's own friction law and roughness, the faces' and the top's theirs, one "
                    "pressure gradient (Einstein's equal-velocity partition, exact laminar duct); mean: the mean "
                    "wall shear of a smooth duct for the bank too (the ROM before the partition).",
                    [](ClosureSet& s, std::size_t, const ParamValue& v) { s.einstein_partition = v.text == "einstein"; }),
             number("grain_roughness_diameters", 0, 20,
                    "Roughness k_s / d of the bank at rest (2.5: Nikuradse's flat bed of grains, Kamphuis 1974).",
                    SET(bank_grain_roughness)),
             number("mobile_roughness", 0, 20,
                    "Growth of k_s / d with the bank's Shields number (5: Wilson 1989, sheet flow; it runs away in a "
                    "gap of a few grains: docs/design.md section 2.2.1).",
                    SET(bank_mobile_roughness))}),
      table("bed", "Bed availability.",
            {number("availability_diameters", 0.1, 100,
                    "Transport fades out as the bank thins below this many grain diameters.",
                    SET(availability_diameters))}),
      table("inlet", "The inlet's hold on the bank (docs/design.md section 2.3.9).",
            {choice("blocking", {"cleared", "wall"},
                    "cleared: a bank cannot block a velocity inlet (a vertical well's line source, a choked "
                    "perforation) that passes faster than the bank's face withstands (Ergun's seepage drag against "
                    "the friction-held weight): the inflow carries the grains piled against its opening into "
                    "suspension; wall: the inlet holds the bank like a closed wall (the ROM before this key).",
                    [](ClosureSet& s, std::size_t, const ParamValue& v) { s.inflow_clears_inlet = v.text == "cleared"; }),
             number("sweep_speed_ratio", 0.01, 100,
                    "Speed of the layer the inflow sweeps off the bank at the inlet, over the inflow's excess over "
                    "what the face withstands, U_in - U_hold (1: the layer moves with the inflow, a kinematic "
                    "bound). It sets the toe's height e = q / (phi_b ratio (U_in - U_hold)); the paper slot's "
                    "unfilled area moved from 8.5 to 11.1 cm^2 between 0.5 and 2 (measured with the softplus avalanche "
                    "onset before 2026-12-25; docs/design.md 2.3.9).",
                    SET(inlet_sweep_ratio)),
             choice("perforation_slurry", {"mixed", "stream"},
                    "mixed: a perforation's slurry joins the suspension mixed over the gap at x = 0; stream: its "
                    "grains fly from the perforation (the jet's exit velocity, relaxing to the jet's velocity at "
                    "their height and to the settling velocity) and land on the bank where their trajectories "
                    "meet it (docs/design.md section 2.3.10). A vertical well is a line source either way.",
                    [](ClosureSet& s, std::size_t, const ParamValue& v) { s.perforation_stream = v.text == "stream"; })}),
      optional_table(
          "fit",
          "A set fitted from DEM runs (propdune calibrate closures): the fitted coefficients' standard errors and "
          "how well the fit did (optional table; the literature sets have none).",
          {optional_number("saltation_K_stderr", 0, 1e6, "(optional) Standard error of saltation.K.",
                           SET_FIT(saltation_K)),
           optional_number("creep_K_stderr", 0, 1e6, "(optional) Standard error of creep.K.", SET_FIT(creep_K)),
           optional_number("reference_friction_angle_deg_stderr", 0, 90,
                           "(optional) Standard error of shields.reference_friction_angle_deg (deg).",
                           SET_FIT(reference_friction_angle_deg)),
           optional_number("repose_a0_deg_stderr", 0, 1e3, "(optional) Standard error of repose.a0_deg.",
                           SET_FIT(repose_a0_deg)),
           optional_number("repose_a1_deg_stderr", 0, 1e3, "(optional) Standard error of repose.a1_deg.",
                           SET_FIT(repose_a1_deg)),
           optional_number("repose_a2_deg_stderr", 0, 1e3, "(optional) Standard error of repose.a2_deg.",
                           SET_FIT(repose_a2_deg)),
           optional_number("repose_wall_coefficient_stderr", 0, 1e3,
                           "(optional) Standard error of repose.wall_coefficient.", SET_FIT(repose_wall_coefficient)),
           number("rms_residual_m2_per_s", 0, 1, "Root mean square flux residual of the fitted runs (m^2/s).",
                  SET_FIT(rms_residual)),
           number("chi2_per_dof", 0, 1e12, "Weighted chi^2 per degree of freedom.", SET_FIT(chi2_per_dof)),
           number("hold_out_rms_m2_per_s", 0, 1, "Root mean square flux error on the held-out runs (m^2/s; 0: none).",
                  SET_FIT(hold_out_rms)),
           number("hold_out_max_relative", 0, 1e12, "Largest relative flux error on the held-out runs.",
                  SET_FIT(hold_out_max_relative)),
           integer("runs_fitted", 1, 1e6, "Runs fitted.", SET_FIT_INT(runs_fitted)),
           integer("runs_held_out", 0, 1e6, "Runs held out (not fitted; their error is hold_out_*).",
                   SET_FIT_INT(runs_held_out)),
           special("run_ids", 0, 0, "Ids of the fitted runs (an array of strings)."),
           special("held_out_ids", 0, 0, "Ids of the held-out runs (an array of strings)."),
           with_default(number("static_base_diameters", 0, 20, // calib::kMaxStaticBaseDiameters (closures sits below calib)
                               "The cells' validity rule: a cell whose transport layer lies less than this many "
                               "grain diameters above its glued floor was excluded.",
                               SET_FIT(static_base_diameters)),
                        "0: no rule"),
           with_default(special("excluded_ids", 0, 0, "Ids of the runs the validity rule excluded (an array of strings)."),
                        "none")},
          {"rms_residual_m2_per_s", "chi2_per_dof", "hold_out_rms_m2_per_s", "hold_out_max_relative", "runs_fitted",
           "runs_held_out", "run_ids", "held_out_ids"}),
      optional_table(
          "range",
          "The range of each input the fitted set's DEM runs covered, each [min, max]; the ROM warns for a case "
          "outside it (optional table).",
          {special("gap_diameters", 0, 1e6, "Open gap over the bed / d."),
           special("flow_rate_m2_per_s", 0, 100, "Flow rate per unit aperture (m^2/s)."),
           special("rom_shields", 0, 1e6, "The ROM's Shields number at the runs' conditions."),
           special("density_ratio", 1, 1e4, "rho_s / rho_f."),
           special("diameter_aperture_ratio", 0, 1, "d / W."),
           special("pp_static_friction", 0, 10, "contacts.pp_static_friction."),
           special("pp_rolling_friction", 0, 10, "contacts.pp_rolling_friction."),
           special("pp_restitution", 0, 1, "contacts.pp_restitution."),
           special("pw_static_friction", 0, 10, "contacts.pw_static_friction."),
           special("pw_rolling_friction", 0, 10, "contacts.pw_rolling_friction."),
           special("pw_restitution", 0, 1, "contacts.pw_restitution."),
           with_default(special("repose_confinement", 0, 10,
                                "(optional) mu_w d / W of the collapse cells the repose law's wall term was fitted on."),
                        "absent: no wall term fitted"),
           with_default(special("repose_pp_static_friction", 0, 10,
                                "(optional) contacts.pp_static_friction of the collapse runs the repose law was fitted on."),
                        "absent: the repose law not fitted"),
           with_default(special("repose_pp_rolling_friction", 0, 10,
                                "(optional) contacts.pp_rolling_friction of the collapse runs the repose law was fitted on."),
                        "absent: the repose law not fitted")},
          {"gap_diameters", "flow_rate_m2_per_s", "rom_shields", "density_ratio", "diameter_aperture_ratio",
           "pp_static_friction", "pp_rolling_friction", "pp_restitution", "pw_static_friction", "pw_rolling_friction",
           "pw_restitution"}),
      optional_table("provenance", "What made a fitted set (optional table).",
                     {text("version", "propdune version of the fit.", SET_PROV(version)),
                      text("git_commit", "Git commit of the build that fitted it (\"unknown\" outside a git tree).",
                           SET_PROV(git_commit)),
                      text("matrix", "The matrix file fitted.", SET_PROV(matrix)),
                      text("date", "When it was fitted (UTC, ISO 8601).", SET_PROV(date))},
                     {"version", "git_commit", "matrix", "date"}),
  };
  return spec;
}

#undef SET_FIT
#undef SET_FIT_INT
#undef SET_PROV

#undef SET
#undef SET_DEG
#undef SET_TEXT

std::string closure_set_reference_markdown() {
  return "\n# Closure-set reference\n\n"
         "A closure set is a TOML file in closures/ (or any path ending in .toml); every key is required but for those "
         "that state their default. Numbers "
         "are bare (the unit is in the key's name where it has one).\n" +
         tables_markdown(closure_set_spec());
}

std::string case_file_reference_markdown() { return case_tables_reference_markdown() + closure_set_reference_markdown(); }

double ClosureSet::repose_angle(const Contacts& k, double diameter_over_aperture) const {
  const double phi_deg = repose_a0 + repose_a1 * k.pp_static_friction + repose_a2 * std::sqrt(k.pp_rolling_friction);
  // A derived value is checked against its range like a given one: a law that puts the case's
  // contacts outside 5 .. 60 deg is refused, not clamped into it unseen.
  if (!(phi_deg >= kMinFrictionAngleDeg && phi_deg <= kMaxFrictionAngleDeg))
    throw InputError(fmt::format(
        "closure set '{}': its repose law (a0_deg + a1_deg mu_s + a2_deg sqrt(mu_r), [repose] {} + {} x {} + {} x "
        "sqrt({})) gives {:.4g} deg for the case's contacts.pp_static_friction = {} and pp_rolling_friction = {}: a "
        "repose angle must lie in {} .. {} deg",
        printable(name), repose_a0, repose_a1, k.pp_static_friction, repose_a2, k.pp_rolling_friction, phi_deg,
        k.pp_static_friction, k.pp_rolling_friction, kMinFrictionAngleDeg, kMaxFrictionAngleDeg));
  const double phi = phi_deg * deg;
  if (!(repose_wall > 0) || !(diameter_over_aperture > 0)) return phi;
  const double tan_phi = std::tan(phi) + repose_wall * k.pw_static_friction * diameter_over_aperture;
  return std::min(std::atan(tan_phi), kMaxFrictionAngleDeg * deg);
}

// The submerged variant buoys the layer's weight in its thickness, delta = rho_f u*^2 /
// (mu_m (rho_s - rho_f) eps g), and keeps g in the shear rate sqrt((mu_m - mu_d) g / (c d)) of
// Eq. 27's rheology, as the seed writes it; a fully buoyant rheology would use
// g (rho_s - rho_f) / rho_s there too (a factor 0.83 on the flux for 3223 kg/m^3 proppant). The
// prefactor K_c, to be fitted from DEM, absorbs either choice.
CreepParams ClosureSet::creep_params(const Case& c) const {
  const double rho_s = c.proppant.density, rho_f = c.fluid.density;
  return CreepParams{creep_K,
                     rho_f,
                     creep_weight == CreepWeight::paper ? rho_s : rho_s - rho_f,
                     creep_layer_fraction,
                     creep_mu_m_scale * c.contacts.pp_static_friction,
                     creep_mu_d_scale * c.contacts.pp_rolling_friction,
                     creep_c,
                     c.proppant.diameter(),
                     c.numerics.gravity};
}

std::filesystem::path closures_dir() { return io::bundled_data_dir("closures", "PROPDUNE_CLOSURES"); }

std::vector<std::string> available_closure_sets() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(closures_dir(), ec))
    if (e.path().extension() == ".toml") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

namespace {
bool set_name_ok(std::string_view name) {
  return !name.empty() && std::all_of(name.begin(), name.end(), [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_' ||
           ch == '-' || ch == '.';
  }) && name.find("..") == std::string_view::npos;
}
std::string available_list() {
  std::string avail;
  for (const auto& n : available_closure_sets()) avail += fmt::format("{}{}", avail.empty() ? "" : ", ", n);
  return avail.empty() ? "none found" : avail;
}
} // namespace

ClosureSet load_closure_set(std::string_view name_or_path) {
  std::filesystem::path file(name_or_path);
  if (file.extension() != ".toml") {
    if (!set_name_ok(name_or_path))
      throw InputError(fmt::format("numerics.closures: '{}' is not a closure-set name (letters, digits, _ - .) nor a "
                                   "path ending in .toml; available: {}",
                                   printable(name_or_path), available_list()));
    file = closures_dir() / (std::string(name_or_path) + ".toml");
  }
  std::error_code ec;
  if (!std::filesystem::exists(file, ec))
    throw InputError(fmt::format("numerics.closures: unknown closure set '{}' (no file {}); available: {}",
                                 printable(name_or_path), printable(file.string()), available_list()));
  const std::string text = io::read_regular_file(file, kMaxSetBytes, "closure set");
  const std::string origin = fmt::format("closure set {}", printable(file.string()));
  toml::table root;
  try {
    root = toml::parse(text, file.string());
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}: malformed TOML at line {}: {}", origin, e.source().begin.line,
                                 printable(e.description())));
  }
  ClosureSet s{};
  s.path = file.string();
  io::detail::check_unknown_tables(root, closure_set_spec(), origin);
  for (const auto& t : closure_set_spec()) {
    const toml::table* tt = io::detail::sub_table(root, t.name, origin);
    if (!tt) {
      if (t.required) throw InputError(fmt::format("{}: missing required table [{}]", origin, t.name));
      continue;
    }
    if (t.name == "fit") s.fit.emplace();
    if (t.name == "range") s.range.emplace();
    if (t.name == "provenance") s.fit_provenance.emplace();
    io::detail::ParamReader<ClosureSet> r(t, tt, std::string(t.name), s, 0, origin, nullptr, {});
    r.read_all(read_array_key);
  }
  return s;
}

bool InputRange::contains(double v) const {
  return io::detail::in_bounds(v, min, max);
}

std::vector<std::string> range_warnings(const ClosureSet& set, const Case& c, const InSlotConditions& at) {
  std::vector<std::string> out;
  if (!set.range) return out;
  const SetInputRange& r = *set.range;
  auto check = [&](std::string_view what, double v, const InputRange& range) {
    if (range.contains(v)) return;
    out.push_back(fmt::format("{} = {:.4g} is outside the range the closure set '{}' was fitted on ({:.4g} .. {:.4g}): "
                              "its laws are extrapolated here",
                              what, v, printable(set.name), range.min, range.max));
  };
  const double d = c.proppant.diameter();
  check("density ratio rho_s / rho_f", c.proppant.density / c.fluid.density, r.density_ratio);
  if (c.slot.aperture > 0) check("d / W", d / c.slot.aperture, r.diameter_aperture);
  check("contacts.pp_static_friction", c.contacts.pp_static_friction, r.pp_static_friction);
  check("contacts.pp_rolling_friction", c.contacts.pp_rolling_friction, r.pp_rolling_friction);
  check("contacts.pp_restitution", c.contacts.pp_restitution, r.pp_restitution);
  check("contacts.pw_static_friction", c.contacts.pw_static_friction, r.pw_static_friction);
  check("contacts.pw_rolling_friction", c.contacts.pw_rolling_friction, r.pw_rolling_friction);
  check("contacts.pw_restitution", c.contacts.pw_restitution, r.pw_restitution);
  if (r.repose_pp_static_friction)
    check("contacts.pp_static_friction (the repose law's collapse runs)", c.contacts.pp_static_friction,
          *r.repose_pp_static_friction);
  if (r.repose_pp_rolling_friction)
    check("contacts.pp_rolling_friction (the repose law's collapse runs)", c.contacts.pp_rolling_friction,
          *r.repose_pp_rolling_friction);
  if (r.repose_confinement && c.slot.aperture > 0)
    check("the repose law's confinement mu_w d / W", c.contacts.pw_static_friction * d / c.slot.aperture,
          *r.repose_confinement);
  // The flow per unit aperture, Q / W, is the cell's flow_rate (it does not depend on the bank).
  for (std::size_t k = 0; k < c.schedule.size(); ++k)
    if (c.schedule[k].rate > 0 && c.slot.aperture > 0)
      check(fmt::format("stage {} flow rate per unit aperture Q/W (m^2/s)", k + 1), c.schedule[k].rate / c.slot.aperture,
            r.flow_rate);
  if (at.gap) check("open gap over the bank / d at the equilibrium height", *at.gap / d, r.gap_diameters);
  if (at.shields) check("the ROM's Shields number at the equilibrium height", *at.shields, r.rom_shields);
  return out;
}

ReposeFit fit_repose(const std::vector<double>& mu_s, const std::vector<double>& mu_r,
                     const std::vector<double>& angle_deg) {
  const std::size_t n = angle_deg.size();
  if (n < 3 || mu_s.size() != n || mu_r.size() != n)
    throw InputError(fmt::format("repose fit: need >= 3 points with mu_s, mu_r, angle (got {})", n));
  // GSL must not abort (its status is checked below); its handles are owned by unique_ptr (freed on
  // every path).
  const GslErrorHandlerOff guard;
  std::unique_ptr<gsl_matrix, decltype(&gsl_matrix_free)> X(gsl_matrix_alloc(n, 3), &gsl_matrix_free);
  std::unique_ptr<gsl_vector, decltype(&gsl_vector_free)> y(gsl_vector_alloc(n), &gsl_vector_free);
  std::unique_ptr<gsl_vector, decltype(&gsl_vector_free)> c(gsl_vector_alloc(3), &gsl_vector_free);
  std::unique_ptr<gsl_matrix, decltype(&gsl_matrix_free)> cov(gsl_matrix_alloc(3, 3), &gsl_matrix_free);
  std::unique_ptr<gsl_multifit_linear_workspace, decltype(&gsl_multifit_linear_free)> w(
      gsl_multifit_linear_alloc(n, 3), &gsl_multifit_linear_free);
  if (!X || !y || !c || !cov || !w) throw SolverError(fmt::format("repose fit: cannot allocate the GSL fit of {} points", n));
  for (std::size_t i = 0; i < n; ++i) {
    gsl_matrix_set(X.get(), i, 0, 1.0);
    gsl_matrix_set(X.get(), i, 1, mu_s[i]);
    gsl_matrix_set(X.get(), i, 2, std::sqrt(mu_r[i]));
    gsl_vector_set(y.get(), i, angle_deg[i]);
  }
  double chisq = 0;
  const int status = gsl_multifit_linear(X.get(), y.get(), c.get(), cov.get(), &chisq, w.get());
  ReposeFit f{gsl_vector_get(c.get(), 0), gsl_vector_get(c.get(), 1), gsl_vector_get(c.get(), 2),
              std::sqrt(chisq / double(n))};
  if (status) throw SolverError(fmt::format("repose fit: gsl_multifit_linear failed ({})", gsl_strerror(status)));
  return f;
}

} // namespace propdune::closures
