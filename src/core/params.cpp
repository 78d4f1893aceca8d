// The declaration of every case-file key (see params.hpp): bounds are physical or practical
// limits in SI; the doc line is what the generated reference and `propdune check` show; bind is
// the Case field the value sets; derive says how a key the file omits is made; the rules of a
// table are its cross-key limits, with their messages.
#include "propdune/core/params.hpp"

#include <algorithm>
#include <filesystem>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "propdune/core/case.hpp"
#include "propdune/core/contact_defaults.hpp"
#include "propdune/core/rayleigh_time.hpp"

// Declarations name only the fields they need; the others take their defaults.
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"

namespace propdune {

namespace {

using units::Dim;
using K = ParamKind;
using Scope = ParamScope<Case>;
using Broken = Rule::Broken;

void assign(double& f, const ParamValue& v) { f = v.si; }
void assign(int& f, const ParamValue& v) { f = static_cast<int>(v.si); }
void assign(long& f, const ParamValue& v) { f = static_cast<long>(v.si); }
void assign(bool& f, const ParamValue& v) { f = v.si != 0; }
void assign(std::string& f, const ParamValue& v) { f = v.text; }

// The Case field a key sets (`i`: the stage of a [[schedule]] table).
#define TO(field) [](Case& c, std::size_t i, const ParamValue& v) { (void)i; assign(c.field, v); }
// A derived value: an SI expression of the case read so far (`c`) and the table's values (`s`).
#define DERIVE(expr)                                                                                                  \
  [](const Scope& s) -> std::optional<ParamValue> {                                                                  \
    const Case& c = s.target;                                                                                          \
    (void)c;                                                                                                           \
    return ParamValue{(expr)};                                                                                         \
  }
// A key the run derives (from the experiment it is): echoed as derived, left unset.
#define BY_THE_RUN(how)                                                                                               \
  [](const Scope&) -> std::optional<ParamValue> { return ParamValue{0.0, {}, how, Source::derived, false}; }

std::string fmt_si(double v) { return fmt::format("{:.6g}", v); }
std::optional<Broken> broken(std::string message) { return Broken{{}, std::move(message)}; }

/// Largest grain: the largest class upper bound when known, else the largest class diameter.
double largest_diameter(const Case& c) { return c.proppant.sizes.largest_diameter(); }

const contact_defaults::Wall& wall_of(const Case& c) { return contact_defaults::wall(c.contacts.wall_material); }
std::string wall_how(const Case& c) {
  const auto& w = wall_of(c);
  return fmt::format("seed {} ({}, {})", w.source, w.surface, c.contacts.medium);
}

/// The DEM step the engine derives: dem.time_step_fraction of the Rayleigh time of the smallest grain.
std::optional<ParamValue> derived_dem_step(const Scope& s) {
  const Case& c = s.target;
  const auto& sz = c.proppant.sizes;
  const auto& lows = sz.lower.empty() ? sz.diameter : sz.lower;
  if (lows.empty()) return ParamValue{0.0, {}, {}, Source::derived, false};
  const double r_min = 0.5 * *std::min_element(lows.begin(), lows.end());
  return ParamValue{c.dem.time_step_fraction *
                    rayleigh_time(c.proppant.density, c.dem.young_modulus, c.dem.poisson_ratio, r_min)};
}

} // namespace

const std::vector<TableSpec>& case_file_spec() {
  static const std::vector<TableSpec> spec = {
      {"case", false, false, "Identification of the case.",
       {
           {"name", K::text, Dim::dimensionless, {}, 0, 0, "Case name used in result files.", {},
            "the file name without .toml", TO(name),
            [](const Scope& s) -> std::optional<ParamValue> {
              std::string stem = std::filesystem::path(s.target.source_file).stem().string();
              return ParamValue{0.0, stem.empty() ? "case" : stem};
            }},
           {"description", K::text, Dim::dimensionless, {}, 0, 0, "Free description.", {}, "", TO(description)},
       }},
      {"slot", false, true, "The fracture slot (one wing): x along it, z up, y across the aperture.",
       {
           {"length", K::quantity, Dim::length, {}, 1e-3, 1e4, "Slot length L along x (inlet at x = 0).", {}, {},
            TO(slot.length)},
           {"height", K::quantity, Dim::length, {}, 1e-3, 1e3, "Slot height H.", {}, {}, TO(slot.height)},
           {"aperture", K::quantity, Dim::length, {}, 1e-4, 0.1, "Aperture (width) W between the faces.", {}, {},
            TO(slot.aperture)},
           {"wall_roughness", K::quantity, Dim::length, 0.0, 0.0, 1e-2,
            "Equivalent sand roughness k_s of the fracture faces (0: smooth).", {}, {}, TO(slot.wall_roughness)},
           {"well", K::choice, Dim::dimensionless, {}, 0, 0,
            "vertical: inlet over the full height; horizontal: inlet through perforations ([[perforation]] "
            "tables, or the one of perforation_size and perforation_height).",
            {"vertical", "horizontal"}, {},
            [](Case& c, std::size_t, const ParamValue& v) {
              c.slot.well = v.text == "vertical" ? WellType::vertical : WellType::horizontal;
            }},
           {"perforation_size", K::quantity, Dim::length, 6e-3, 1e-4, 1.0,
            "Side of the (square) perforation, horizontal well (seed 3.1.3: 6 mm); the default size of "
            "[[perforation]] tables.", {}, {},
            TO(slot.perforation_size)},
           {"perforation_height", K::quantity, Dim::length, {}, 0.0, 1e3,
            "Height of the perforation centre above the slot bottom, horizontal well with one perforation "
            "(not with [[perforation]] tables).", {}, "H / 2",
            TO(slot.perforation_height), DERIVE(0.5 * c.slot.height)},
       },
       {
           {"wall_roughness < aperture / 2", "wall_roughness", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Slot& sl = s.target.slot;
              if (sl.wall_roughness < 0.5 * sl.aperture) return {};
              return broken(fmt::format("roughness {} m must be below half the aperture ({} m)",
                                        fmt_si(sl.wall_roughness), fmt_si(0.5 * sl.aperture)));
            }},
           {"horizontal well: perforation_size <= height", "perforation_size", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Slot& sl = s.target.slot;
              if (sl.well != WellType::horizontal || sl.perforation_size <= sl.height || s.has_table("perforation"))
                return {};
              return broken(fmt::format("perforation {} m is larger than the slot height {} m",
                                        fmt_si(sl.perforation_size), fmt_si(sl.height)));
            }},
           {"horizontal well: perforation_size / 2 <= perforation_height <= height - perforation_size / 2",
            "perforation_height", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Slot& sl = s.target.slot;
              const double half = 0.5 * sl.perforation_size;
              if (sl.well != WellType::horizontal || s.has_table("perforation") ||
                  (sl.perforation_height >= half && sl.perforation_height <= sl.height - half))
                return {};
              return broken(fmt::format("perforation centre {} m must lie in {} .. {} m (inside the slot)",
                                        fmt_si(sl.perforation_height), fmt_si(half), fmt_si(sl.height - half)));
            }},
       }},
      {"perforation", true, false,
       "Horizontal well: the perforations of a cluster (or a lab slot's inlet ports), one "
       "[[perforation]] table each, all at the inlet x = 0; without them the well has the one "
       "perforation of slot.perforation_size and slot.perforation_height. A vertical well has none "
       "(its inlet is the full height).",
       {
           {"height", K::quantity, Dim::length, {}, 0.0, 1e3, "Height of the perforation centre above the slot bottom.",
            {}, {}, TO(slot.perforations[i].height)},
           {"size", K::quantity, Dim::length, {}, 1e-4, 1.0, "Side of the (square) perforation.", {},
            "slot.perforation_size", TO(slot.perforations[i].size), DERIVE(c.slot.perforation_size)},
           {"share", K::quantity, Dim::dimensionless, {}, 1e-6, 1.0,
            "Share of each stage's rate through this perforation; give it for every perforation or for none.", {},
            "equal: 1 / (number of perforations)", TO(slot.perforations[i].share),
            DERIVE(1.0 / static_cast<double>(c.slot.perforations.size()))},
       },
       {
           {"only for a horizontal well", "height", true,
            [](const Scope& s) -> std::optional<Broken> {
              if (s.target.slot.well == WellType::horizontal) return {};
              return broken("[[perforation]] tables need slot.well = \"horizontal\" (a vertical well's inlet is "
                            "the full height)");
            }},
           {"not with slot.perforation_height", "height", true,
            [](const Scope& s) -> std::optional<Broken> {
              for (const ResolvedParam& r : s.target.resolved)
                if (r.key == "slot.perforation_height" && r.source == Source::file)
                  return broken("give the perforations either as slot.perforation_height (one) or as [[perforation]] "
                                "tables, not both");
              return {};
            }},
           {"size <= slot.height", "size", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Slot& sl = s.target.slot;
              const Perforation& p = sl.perforations[s.index];
              if (p.size <= sl.height) return {};
              return broken(fmt::format("perforation {} m is larger than the slot height {} m", fmt_si(p.size),
                                        fmt_si(sl.height)));
            }},
           {"size / 2 <= height <= slot.height - size / 2", "height", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Slot& sl = s.target.slot;
              const Perforation& p = sl.perforations[s.index];
              const double half = 0.5 * p.size;
              if (p.height >= half && p.height <= sl.height - half) return {};
              return broken(fmt::format("perforation centre {} m must lie in {} .. {} m (inside the slot)",
                                        fmt_si(p.height), fmt_si(half), fmt_si(sl.height - half)));
            }},
       }},
      {"fluid", false, false, "The carrying fluid (slickwater: water-thin, Newtonian).",
       {
           {"density", K::quantity, Dim::density, 1000.0, 500.0, 2500.0, "Fluid density.", {}, {}, TO(fluid.density)},
           {"viscosity", K::quantity, Dim::viscosity, 1e-3, 1e-4, 10.0, "Dynamic viscosity.", {}, {},
            TO(fluid.viscosity)},
       }},
      {"proppant", false, true,
       "The proppant. Give its size by exactly one of: diameter, mesh, or [[proppant.sieve]] groups.",
       {
           {"density", K::quantity, Dim::density, {}, 1000.0, 8000.0, "Grain (particle) density rho_s.", {}, {},
            TO(proppant.density)},
           {"sieve_correction", K::choice, Dim::dimensionless, {}, 0, 0,
            "Sieve-to-actual diameter of [[proppant.sieve]] groups: paper-eq6 (seed Eq. 6, d_a = 0.9525 d_s + "
            "0.1253 in mm) or none.",
            {"paper-eq6", "none"}},
           {"mesh", K::special, Dim::dimensionless, {}, 0, 0,
            "API mesh designation: 12/20, 16/30, 20/40, 30/50, 40/70, 70/140 or 100; diameter = "
            "geometric mean of the two sieve openings."},
           {"sieve", K::special, Dim::dimensionless, {}, 0, 0,
            "Array of tables {lower, upper, mass_fraction}: sieve groups (seed Tables 2-3). The ROM "
            "uses their Sauter mean diameter."},
           {"diameter", K::quantity, Dim::length, {}, 1e-5, 1e-2,
            "Single grain diameter; derived from mesh or sieve groups (and range-checked) when they are given.", {},
            "the mesh's geometric mean, or the Sauter mean of the sieve groups",
            [](Case& c, std::size_t, const ParamValue& v) {
              if (v.source != Source::file) return; // derived: the mesh or sieve code set the sizes
              c.proppant.sizes = monodisperse(v.si);
              c.proppant.description = fmt::format("{:.4g} mm", v.si * 1e3);
            },
            [](const Scope& s) -> std::optional<ParamValue> {
              const Case& c = s.target;
              const ParamValue* from = s.value("mesh") ? s.value("mesh") : s.value("sieve");
              if (!from || c.proppant.sizes.diameter.empty()) return {};
              return ParamValue{c.proppant.diameter(), {}, from->how};
            }},
           {"packing_fraction", K::quantity, Dim::dimensionless, 0.6, 0.3, 0.74,
            "Solid fraction phi_b of a settled bank.", {}, {}, TO(proppant.packing_fraction)},
           {"bulk_density", K::quantity, Dim::density, {}, 300.0, 6000.0,
            "Bulk density of the dry proppant (for sand-ratio concentrations).", {}, "packing_fraction x density",
            TO(proppant.bulk_density), DERIVE(c.proppant.packing_fraction * c.proppant.density)},
       },
       {
           {"exactly one of diameter, mesh or [[proppant.sieve]]", "", true,
            [](const Scope& s) -> std::optional<Broken> {
              const int given = int(s.given("diameter")) + int(s.given("mesh")) + int(s.given("sieve"));
              if (given == 1) return {};
              std::string which;
              for (const char* k : {"diameter", "mesh", "sieve"})
                if (s.given(k)) which += fmt::format("{}'proppant.{}'", which.empty() ? "" : " and ", k);
              return broken(fmt::format("proppant size: give exactly one of 'proppant.diameter', 'proppant.mesh' or "
                                        "[[proppant.sieve]] groups; {}",
                                        given ? "got " + which : "none given"));
            }},
           {"density > fluid.density", "density", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Case& c = s.target;
              if (c.proppant.density > c.fluid.density) return {};
              return broken(fmt::format("grain density {} kg/m^3 must exceed the fluid density {} kg/m^3",
                                        fmt_si(c.proppant.density), fmt_si(c.fluid.density)));
            }},
           {"bulk_density < density", "bulk_density", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Proppant& p = s.target.proppant;
              if (p.bulk_density < p.density) return {};
              return broken(fmt::format("bulk density {} kg/m^3 must be below the grain density {} kg/m^3",
                                        fmt_si(p.bulk_density), fmt_si(p.density)));
            }},
           {"slot.aperture > the largest grain diameter (with a [slot])", "slot.aperture", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Case& c = s.target;
              const double d = largest_diameter(c);
              if (!s.has_table("slot") || c.slot.aperture > d) return {};
              return broken(fmt::format("{} m must exceed the largest grain diameter {} m", fmt_si(c.slot.aperture),
                                        fmt_si(d)));
            }},
           {"slot.height > 10 grain diameters (with a [slot])", "slot.height", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Case& c = s.target;
              const double d = largest_diameter(c);
              if (!s.has_table("slot") || c.slot.height > 10 * d) return {};
              return broken(fmt::format("{} m must exceed 10 grain diameters ({} m)", fmt_si(c.slot.height),
                                        fmt_si(10 * d)));
            }},
       }},
      {"contacts", false, false,
       "Contact parameters, proppant-proppant (pp) and proppant-wall (pw); defaults: seed Table 6, or "
       "seed Table 1 when wall_material is given (include/propdune/core/contact_defaults.hpp). Restitution is "
       "used by the DEM only: the ROM's closures do not depend on it.",
       {
           {"wall_material", K::choice, Dim::dimensionless, {}, 0, 0,
            "Wall material whose seed Table 1 values become the pw defaults: table6 (seed Table 6: "
            "plexiglass in slickwater, mu_r 0.005), plexiglass or shale (Table 1).",
            {"table6", "plexiglass", "shale"}, {}, TO(contacts.wall_material)},
           {"medium", K::choice, Dim::dimensionless, {}, 0, 0,
            "Medium of the restitution defaults: slickwater (pp 0.21, Table 1 x 0.4) or air (the lab "
            "tests: pp 0.53 after Mack et al., Table 1 in air).",
            {"slickwater", "air"}, {}, TO(contacts.medium)},
           {"pp_restitution", K::quantity, Dim::dimensionless, {}, 0.01, 1.0, "Restitution e, pp.", {},
            "0.21 in slickwater, 0.53 in air", TO(contacts.pp_restitution),
            [](const Scope& s) -> std::optional<ParamValue> {
              const Contacts& k = s.target.contacts;
              return ParamValue{k.medium == "air" ? contact_defaults::pp_restitution_air
                                                  : contact_defaults::pp_restitution_slickwater,
                                {}, fmt::format("seed 2.2 ({})", k.medium)};
            }},
           {"pp_static_friction", K::quantity, Dim::dimensionless, contact_defaults::pp_static_friction, 0.0, 2.0,
            "Static friction mu_s, pp.", {}, {}, TO(contacts.pp_static_friction)},
           {"pp_rolling_friction", K::quantity, Dim::dimensionless, contact_defaults::pp_rolling_friction, 0.0, 1.0,
            "Rolling friction mu_r, pp.", {}, {}, TO(contacts.pp_rolling_friction)},
           {"pw_restitution", K::quantity, Dim::dimensionless, {}, 0.01, 1.0, "Restitution e, pw.", {},
            "wall_material and medium: 0.24 (Table 6); plexiglass 0.6 air / 0.24; shale 0.36 / 0.144",
            TO(contacts.pw_restitution),
            [](const Scope& s) -> std::optional<ParamValue> {
              const Case& c = s.target;
              return ParamValue{contact_defaults::restitution_in(c.contacts.medium, wall_of(c).e_air), {}, wall_how(c)};
            }},
           {"pw_static_friction", K::quantity, Dim::dimensionless, {}, 0.0, 2.0, "Static friction mu_s, pw.", {},
            "0.1944 (Table 6, plexiglass); shale 0.84", TO(contacts.pw_static_friction),
            [](const Scope& s) -> std::optional<ParamValue> {
              return ParamValue{wall_of(s.target).mu_s, {}, wall_how(s.target)};
            }},
           {"pw_rolling_friction", K::quantity, Dim::dimensionless, {}, 0.0, 1.0, "Rolling friction mu_r, pw.", {},
            "0.005 (Table 6); plexiglass 6.5e-4; shale 0.24", TO(contacts.pw_rolling_friction),
            [](const Scope& s) -> std::optional<ParamValue> {
              return ParamValue{wall_of(s.target).mu_r, {}, wall_how(s.target)};
            }},
       }},
      {"schedule", true, true,
       "Pump schedule: one [[schedule]] table per stage, pumped in order (pad, ramps, flush). "
       "Give the rate by exactly one of rate or inlet_velocity.",
       {
           {"name", K::text, Dim::dimensionless, {}, 0, 0, "Stage name.", {}, "stage-<n>", TO(schedule[i].name),
            [](const Scope& s) -> std::optional<ParamValue> {
              return ParamValue{0.0, fmt::format("stage-{}", s.index + 1)};
            }},
           {"duration", K::quantity, Dim::time, {}, 1e-6, 1e7, "Stage duration.", {}, {}, TO(schedule[i].duration)},
           {"inlet_velocity", K::quantity, Dim::velocity, {}, 0.0, 50.0,
            "Mean slurry velocity through the inlet (full height x aperture for a vertical well, the "
            "perforations' total area for a horizontal one); rate = velocity x inlet area.", {},
            "absent: rate is given", {},
            [](const Scope&) -> std::optional<ParamValue> { return {}; }},
           {"rate", K::quantity, Dim::flow_rate, {}, 0.0, 10.0,
            "Slurry rate entering this slot (one wing), e.g. \"20 bpm\", \"3 m3/min\".", {},
            "inlet_velocity x inlet area", TO(schedule[i].rate),
            [](const Scope& s) -> std::optional<ParamValue> {
              const ParamValue* v = s.value("inlet_velocity");
              if (!v) return {};
              return ParamValue{v->si * s.target.slot.inlet_area(), {}, "inlet_velocity x inlet area"};
            }},
           {"concentration", K::concentration, Dim::dimensionless, 0.0, 0.0, 0.6,
            "Proppant concentration: volume fraction (\"0.1\", \"10 %\"), ppa (\"2 ppa\"), mass per "
            "fluid volume (\"240 kg/m3\") or sand ratio (\"20 % sand ratio\"); below packing_fraction."},
       },
       {
           {"exactly one of rate or inlet_velocity", "rate", true,
            [](const Scope& s) -> std::optional<Broken> {
              if (s.given("rate") != s.given("inlet_velocity")) return {};
              return broken("give exactly one of 'rate' (flow rate) or 'inlet_velocity'");
            }},
           {"rate / (aperture x height) <= 20 m/s (the empty slot's mean velocity)", "rate", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Case& c = s.target;
              const double rate = c.schedule[s.index].rate;
              const double U0 = rate / (c.slot.aperture * c.slot.height);
              if (U0 <= 20.0) return {};
              return Broken{s.given("rate") ? "rate" : "inlet_velocity",
                            fmt::format("rate {} m^3/s means {} m/s over the empty slot ({} m x {} m): allowed up to "
                                        "20 m/s",
                                        fmt_si(rate), fmt_si(U0), fmt_si(c.slot.height), fmt_si(c.slot.aperture))};
            }},
           {"horizontal well: share x rate / area <= 150 m/s through every perforation", "rate", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Case& c = s.target;
              const double rate = c.schedule[s.index].rate;
              if (c.slot.well != WellType::horizontal) return {};
              for (std::size_t k = 0; k < c.slot.perforations.size(); ++k) {
                const Perforation& p = c.slot.perforations[k];
                const double area = p.area(c.slot.aperture), u = p.share * rate / area;
                if (u <= 150.0) continue;
                return Broken{s.given("rate") ? "rate" : "inlet_velocity",
                              fmt::format("rate {} m^3/s puts {} m^3/s through perforation {} ({} m^2): a {} m/s "
                                          "jet, allowed up to 150 m/s; a cluster passes such a rate through several "
                                          "holes: give more or larger [[perforation]] tables",
                                          fmt_si(rate), fmt_si(p.share * rate), k + 1, fmt_si(area), fmt_si(u))};
              }
              return {};
            }},
           {"0 <= concentration < min(0.6, proppant.packing_fraction)", "concentration", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Case& c = s.target;
              const ParamValue* v = s.value("concentration");
              const double vf = c.schedule[s.index].concentration;
              const double cmax = std::min(0.6, c.proppant.packing_fraction);
              if (!v || (vf >= 0.0 && vf < cmax)) return {};
              return broken(fmt::format("{} = volume fraction {} is out of range: allowed 0 .. {} (below the "
                                        "packing fraction {})",
                                        v->text, fmt_si(vf), fmt_si(cmax), fmt_si(c.proppant.packing_fraction)));
            }},
       }},
      {"dem", false, false,
       "DEM engine settings (propdune dem ... and calibrate ...). Physical inputs; the engine derives the "
       "stiffness, damping and time step and reports them.",
       {
           {"young_modulus", K::quantity, Dim::pressure, 5e6, 1e5, 1e12,
            "Young's modulus of the grains. Default: a reduced modulus (issue benchmark); the seed's step "
            "(5e-6 s = 21 % of the Rayleigh time of 1.4 mm grains) implies about 8e7 Pa at nu = 0.25.", {}, {},
            TO(dem.young_modulus)},
           {"poisson_ratio", K::quantity, Dim::dimensionless, 0.25, 0.0, 0.49, "Poisson ratio of the grains.", {}, {},
            TO(dem.poisson_ratio)},
           {"wall_young_modulus", K::quantity, Dim::pressure, {}, 1e5, 1e12, "Young's modulus of the walls.", {},
            "young_modulus (reduced like the grains)", TO(dem.wall_young_modulus), DERIVE(c.dem.young_modulus)},
           {"wall_poisson_ratio", K::quantity, Dim::dimensionless, 0.3, 0.0, 0.49, "Poisson ratio of the walls.", {},
            {}, TO(dem.wall_poisson_ratio)},
           {"time_step_fraction", K::quantity, Dim::dimensionless, 0.2, 0.001, 1.0,
            "Time step as a fraction of the Rayleigh time of the smallest grain (seed: 0.21; a warning "
            "above 0.3).", {}, {}, TO(dem.time_step_fraction)},
           {"rolling_model", K::choice, Dim::dimensionless, {}, 0, 0,
            "Rolling resistance: constant-torque (seed Eq. 23), epsd (elastic-plastic spring-dashpot, Ai "
            "et al. 2011) or none.",
            {"constant-torque", "epsd", "none"}, {}, TO(dem.rolling_model)},
           {"rolling_damping", K::quantity, Dim::dimensionless, 0.3, 0.0, 1.0,
            "Viscous damping ratio eta_r of the epsd rolling model.", {}, {}, TO(dem.rolling_damping)},
           {"skin", K::quantity, Dim::dimensionless, 0.2, 0.01, 2.0,
            "Verlet-list skin as a fraction of the smallest grain diameter.", {}, {}, TO(dem.skin)},
           {"threads", K::integer, Dim::dimensionless, 0.0, 0.0, 256.0,
            "OpenMP threads of the force loop (0: all cores).", {}, {}, TO(dem.threads)},
           {"seed", K::integer, Dim::dimensionless, 1.0, 0.0, static_cast<double>(DemSettings::max_seed),
            "Random seed (sizes, positions).", {}, {}, TO(dem.seed)},
           {"vtk", K::boolean, Dim::dimensionless, 1.0, 0, 1, "Write VTK files (particles, walls) for ParaView.", {},
            {}, TO(dem.vtk)},
           {"output_interval", K::quantity, Dim::time, {}, 1e-6, 1e5,
            "Simulated time between VTK frames and time-series rows.", {}, "the experiment's duration / 50",
            TO(dem.output_interval), BY_THE_RUN("the experiment's duration / 50")},
           {"checkpoint_interval", K::quantity, Dim::time, {}, 1e-5, 1e5,
            "Simulated time between checkpoints (a killed run resumes from the last).", {},
            "the experiment's duration / 10", TO(dem.checkpoint_interval),
            BY_THE_RUN("the experiment's duration / 10")},
       }},
      {"cfd", false, false,
       "Coupled CFD-DEM slot run (propdune dem slot, propdune compare): the aperture-averaged fluid grid, the "
       "coupling and the outputs. The grains use [dem]; profiles are written every numerics.output_interval.",
       {
           {"cell_size", K::quantity, Dim::length, 2.5e-3, 1e-4, 1.0,
            "Fluid cell size in x, and in z unless cfd.cell_height is given (unresolved CFD-DEM: larger than the grains; the grid is rounded to whole "
            "cells of the slot).", {}, {}, TO(cfd.cell_size)},
           {"cell_height", K::quantity, Dim::length, {}, 1e-5, 1.0,
            "Fluid cell height in z (rounded to whole rows of the slot). Finer than a grain only with "
            "cfd.grain_weights = \"sphere-slices\": the near-bed resolution of the bedload cell.", {}, "cfd.cell_size",
            TO(cfd.cell_height), DERIVE(c.cfd.cell_size)},
           {"grain_weights", K::choice, Dim::dimensionless, {}, 0, 0,
            "How a grain's volume, its fluid velocity and the drag's reaction are spread over the rows: bilinear "
            "at its centre (cells larger than the grains) or the exact slices of its sphere (rows finer than a "
            "grain; cfd/coupling.hpp).", {"bilinear", "sphere-slices"}, {}, TO(cfd.grain_weights)},
           {"inlet_fluid", K::choice, Dim::dimensionless, {}, 0, 0,
            "The fluid through the inlet face each step: Q less the volume of the grains the step placed in the "
            "inlet box (balanced: the slurry's volume rate is Q in every step), or the slurry's fluid part "
            "(1 - c) Q (mean: each step's placement jolts the whole slot's fluid, a pressure gradient of "
            "+-2e4 Pa/m from step to step on the seed's slot; cfd/slot_run.hpp).",
            {"balanced", "mean"}, {}, TO(cfd.inlet_fluid)},
           {"time_step", K::quantity, Dim::time, 5e-4, 1e-6, 0.1,
            "CFD time step, which is also the coupling interval (seed: 5e-4 s).", {}, {}, TO(cfd.time_step)},
           {"dem_time_step", K::quantity, Dim::time, {}, 1e-8, 1e-3,
            "DEM time step (seed: 5e-6 s); rounded down to a whole number of steps per CFD step.", {},
            "dem.time_step_fraction x the Rayleigh time of the smallest grain", TO(cfd.dem_time_step),
            derived_dem_step},
           {"turbulence", K::choice, Dim::dimensionless, {}, 0, 0,
            "k-epsilon (standard, seed 3.1.1, with the slot-face production of depth-averaged models) or laminar.",
            {"k-epsilon", "laminar"}, {}, TO(cfd.turbulence)},
           {"drag", K::choice, Dim::dimensionless, {}, 0, 0,
            "Gidaspow drag as the seed's Eq. 25 (switch at eps_f = 0.8) or blended (Huilin & Gidaspow 2003).",
            {"gidaspow", "gidaspow-blended"}, {}, TO(cfd.drag)},
           {"smoothing_passes", K::integer, Dim::dimensionless, 1.0, 0.0, 20.0,
            "Passes of the conservative filter that smooths the grains' volume fraction over neighbouring cells.",
            {}, {}, TO(cfd.smoothing_passes)},
           {"max_solid_fraction", K::quantity, Dim::dimensionless, 0.7, 0.5, 0.74,
            "Cap of the cell solid fraction (bilinear deposition can overshoot the packing locally).", {}, {},
            TO(cfd.max_solid_fraction)},
           {"wall_jrc", K::quantity, Dim::dimensionless, 0.0, 0.0, 20.0,
            "Barton JRC of the two fracture faces, mated (0: smooth; seed Fig. 14: 10). The faces are DEM "
            "height-field walls; the fluid stays aperture-averaged.", {}, {}, TO(cfd.wall_jrc)},
           {"wall_rolloff_length", K::quantity, Dim::length, 0.1, 0.0, 10.0,
            "Roll-off length of the rough profile (0: self-affine up to the slot length; 0.1 m: Barton's "
            "profile length).", {}, {}, TO(cfd.wall_rolloff_length)},
           {"profile_bin", K::quantity, Dim::length, {}, 1e-5, 1.0,
            "Width of the x bins of the bed profile taken from the grains.", {}, "2 x the mass-mean diameter",
            TO(cfd.profile_bin), DERIVE(2 * c.proppant.sizes.mass_mean())},
           {"end_time", K::quantity, Dim::time, {}, 1e-6, 1e8, "Stop the run here (s of injection).", {},
            "the schedule's total duration", TO(cfd.end_time), DERIVE(c.total_duration())},
           {"max_particles", K::integer, Dim::dimensionless, 300000.0, 10.0, 1e8,
            "Stop with an error when the slot would hold more grains (guards against a case too large).", {}, {},
            TO(cfd.max_particles)},
       },
       {
           {"dem_time_step <= time_step (when given)", "dem_time_step", false,
            [](const Scope& s) -> std::optional<Broken> {
              const CfdSettings& f = s.target.cfd;
              if (!s.given("dem_time_step") || f.dem_time_step <= f.time_step) return {};
              return broken(fmt::format("{} s exceeds cfd.time_step = {} s: allowed up to the CFD step",
                                        fmt_si(f.dem_time_step), fmt_si(f.time_step)));
            }},
           {"cell_height <= slot.height / 3", "cell_height", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Case& c = s.target;
              if (!s.given("cell_height") || c.cfd.cell_height <= c.slot.height / 3) return {}; // else cell_size's rule
              return broken(fmt::format("{} m leaves fewer than 3 rows over the slot height {} m: allowed up to {} m",
                                        fmt_si(c.cfd.cell_height), fmt_si(c.slot.height), fmt_si(c.slot.height / 3)));
            }},
           {"the rows (cell_height rounded to whole rows) >= the largest grain / 20 (sphere-slices)", "cell_height", false,
            [](const Scope& s) -> std::optional<Broken> {
              // The slot run rounds the height to whole rows (slot_run.cpp); a grain's stencil holds
              // 24 rows (cfd::GrainStencil::max_rows), 20 slices and the two partial end rows.
              const Case& c = s.target;
              const double rows = std::max(3.0, std::round(c.slot.height / c.cfd.cell_height));
              const double dz = c.slot.height / rows, d = largest_diameter(c);
              if (c.cfd.grain_weights != "sphere-slices" || d <= 20 * dz) return {};
              return broken(fmt::format("{} m (rounded to rows of {} m{}) splits the largest grain ({} m) into more than "
                                        "20 slices: allowed from {} m (cfd.grain_weights = \"sphere-slices\")",
                                        fmt_si(c.cfd.cell_height), fmt_si(dz),
                                        s.given("cell_height") ? "" : "; cell_height not given: cfd.cell_size",
                                        fmt_si(d), fmt_si(d / 20)));
            }},
           {"cell_size <= slot.length / 3, and <= slot.height / 3 unless cell_height is given", "cell_size", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Case& c = s.target;
              const double lim = s.given("cell_height") ? c.slot.length / 3 : std::min(c.slot.length, c.slot.height) / 3;
              if (c.cfd.cell_size <= lim) return {};
              if (s.given("cell_height"))
                return broken(fmt::format("{} m leaves fewer than 3 columns along the slot length {} m: allowed up to {} m",
                                          fmt_si(c.cfd.cell_size), fmt_si(c.slot.length), fmt_si(lim)));
              return broken(fmt::format("{} m leaves fewer than 3 cells over the slot height {} m: allowed up to {} m",
                                        fmt_si(c.cfd.cell_size), fmt_si(c.slot.height), fmt_si(lim)));
            }},
       }},
      {"tilt", false, false,
       "Virtual tilt test (seed 2.1.1, Fig. 1): four grains glued under a glass plate on a plane tilted "
       "slowly; the sliding angle gives mu_s = tan(alpha).",
       {
           {"plate_mass", K::quantity, Dim::mass, 2e-4, 1e-7, 1.0, "Mass of the glass plate carrying the four grains.",
            {}, {}, TO(tilt.plate_mass)},
           {"start_angle", K::quantity, Dim::angle, 0.0, 0.0, 1.4, "Tilt at the start.", {}, {}, TO(tilt.start_angle)},
           {"end_angle", K::quantity, Dim::angle, 0.7853981633974483, 0.01, 1.5, "Tilt at the end of the ramp.", {},
            {}, TO(tilt.end_angle)},
           {"ramp_time", K::quantity, Dim::time, 30.0, 1e-3, 1e4,
            "Time of the ramp from start_angle to end_angle (default: 1.5 deg/s).", {}, {}, TO(tilt.ramp_time)},
           {"slide_distance", K::quantity, Dim::dimensionless, 0.1, 1e-3, 10.0,
            "Sliding is declared when the block has moved this many grain diameters down the plane.", {}, {},
            TO(tilt.slide_distance)},
       },
       {
           {"end_angle > start_angle", "end_angle", false,
            [](const Scope& s) -> std::optional<Broken> {
              const TiltTest& t = s.target.tilt;
              if (t.end_angle > t.start_angle) return {};
              return broken(fmt::format("{} rad must exceed start_angle {} rad", fmt_si(t.end_angle),
                                        fmt_si(t.start_angle)));
            }},
       }},
      {"roll", false, false,
       "Virtual rolling test (seed 2.1.2, Figs 2-3): three grains between two plates; the lower plate is "
       "pulled at constant speed, the upper one is held by a force sensor.",
       {
           {"plate_mass", K::quantity, Dim::mass, 1e-3, 1e-6, 10.0,
            "Mass of the upper plate (its weight loads the grains).", {}, {}, TO(roll.plate_mass)},
           {"plate_speed", K::quantity, Dim::velocity, 0.01, 1e-6, 1.0,
            "Speed of the pulled lower plate. The grains must roll faster than one step of the full "
            "constant rolling torque turns them (mu_r F_n R dt / I); the run warns otherwise.", {}, {},
            TO(roll.plate_speed)},
           {"duration", K::quantity, Dim::time, 0.3, 1e-3, 1e3,
            "Time the lower plate is pulled (the sensor force is averaged over its second half).", {}, {},
            TO(roll.duration)},
       }},
      {"bounce", false, false,
       "Virtual bounce test (seed 2.1.3, Fig. 4): a grain dropped from H on a plate at 45 deg; its landing "
       "points at two depths below the impact give e through Eqs 2-4.",
       {
           {"drop_height", K::quantity, Dim::length, 0.1, 1e-3, 10.0, "Drop height H above the impact point.", {}, {},
            TO(bounce.drop_height)},
           {"plate_angle", K::quantity, Dim::angle, 0.7853981633974483, 0.1, 1.4, "Angle of the plate (seed: 45 deg).",
            {}, {}, TO(bounce.plate_angle)},
           {"depth1", K::quantity, Dim::length, 0.05, 1e-3, 10.0,
            "Depth H1 of the first landing plane below the impact.", {}, {}, TO(bounce.depth1)},
           {"depth2", K::quantity, Dim::length, 0.1, 1e-3, 10.0,
            "Depth H2 of the second landing plane (> depth1).", {}, {}, TO(bounce.depth2)},
       },
       {
           {"depth2 > depth1", "depth2", false,
            [](const Scope& s) -> std::optional<Broken> {
              const BounceTest& b = s.target.bounce;
              if (b.depth2 > b.depth1) return {};
              return broken(fmt::format("{} m must exceed depth1 = {} m (two distinct landing planes)",
                                        fmt_si(b.depth2), fmt_si(b.depth1)));
            }},
       }},
      {"repose", false, false,
       "Virtual collapse test (seed 2.2, Fig. 5): a column of grains behind a gate in a plexiglass cell; the "
       "gate is removed and the pile comes to rest; alpha = atan(H/L) (Eq. 5) and a line fit of the surface. "
       "The cell's defaults grow with the largest grain.",
       {
           {"column_height", K::quantity, Dim::length, 0.02, 1e-3, 1.0, "Settled height of the column (seed: 0.02 m).",
            {}, {}, TO(repose.column_height)},
           {"column_width", K::quantity, Dim::length, {}, 1e-3, 1.0, "Width of the column along x, behind the gate.",
            {}, "max(0.02 m, 3 x the largest grain)", TO(repose.column_width),
            DERIVE(std::max(0.02, 3 * largest_diameter(c)))},
           {"cell_depth", K::quantity, Dim::length, {}, 1e-3, 1.0,
            "Depth of the cell along y between the plexiglass faces (a thin cell keeps the run short).", {},
            "max(4 mm, 2 x the largest grain)", TO(repose.cell_depth), DERIVE(std::max(4e-3, 2 * largest_diameter(c)))},
           {"cell_length", K::quantity, Dim::length, {}, 2e-3, 2.0, "Length of the cell floor along x (run-out room).",
            {}, "max(0.08 m, 2 x column_width)", TO(repose.cell_length),
            DERIVE(std::max(0.08, 2 * c.repose.column_width))},
           {"settle_time", K::quantity, Dim::time, 0.12, 0.0, 100.0, "Time the column settles before the gate goes.",
            {}, {}, TO(repose.settle_time)},
           {"max_time", K::quantity, Dim::time, 1.5, 0.01, 1000.0, "Longest time after the gate is removed.", {}, {},
            TO(repose.max_time)},
           {"rest_speed", K::quantity, Dim::velocity, 5e-3, 1e-6, 1.0,
            "The pile is at rest when 99 % of the grains translate slower (spin is not counted: twist is undamped).",
            {}, {}, TO(repose.rest_speed)},
           {"solid_fraction", K::quantity, Dim::dimensionless, 0.58, 0.3, 0.7,
            "Settled solid fraction used to size the column's mass.", {}, {}, TO(repose.solid_fraction)},
       },
       {
           {"cell_depth >= 2 x the largest grain", "cell_depth", false,
            [](const Scope& s) -> std::optional<Broken> {
              const double dmax = largest_diameter(s.target);
              const double v = s.target.repose.cell_depth;
              if (v >= 2 * dmax) return {};
              return broken(fmt::format("{} m must hold at least two of the largest grains ({} m)", fmt_si(v),
                                        fmt_si(2 * dmax)));
            }},
           {"column_width >= 3 x the largest grain", "column_width", false,
            [](const Scope& s) -> std::optional<Broken> {
              const double dmax = largest_diameter(s.target);
              const double v = s.target.repose.column_width;
              if (v >= 3 * dmax) return {};
              return broken(fmt::format("{} m must be at least three of the largest grains ({} m)", fmt_si(v),
                                        fmt_si(3 * dmax)));
            }},
           {"cell_length >= 2 x column_width", "cell_length", false,
            [](const Scope& s) -> std::optional<Broken> {
              const ReposeTest& p = s.target.repose;
              if (p.cell_length >= 2 * p.column_width) return {};
              return broken(fmt::format("{} m leaves no run-out room: allowed from 2 x column_width = {} m",
                                        fmt_si(p.cell_length), fmt_si(2 * p.column_width)));
            }},
       }},
      {"bedload", false, false,
       "Periodic bedload cell (propdune dem bedload; calib/bedload.hpp): a section of the slot, periodic along x, "
       "a bed of grains on a floor of glued grains between the two faces (slot.aperture, the grain-wall contacts), "
       "the open gap over it up to the slot top, sheared by the column-averaged flow. Defaults grow with the grain.",
       {
           {"length", K::quantity, Dim::length, {}, 1e-5, 1.0, "Periodic length L along x.", {},
            "40 x the largest grain", TO(bedload.length), DERIVE(40 * largest_diameter(c))},
           {"bed_depth", K::quantity, Dim::length, {}, 1e-5, 0.5,
            "Depth of the mobile bed once settled, above the glued floor layer.", {}, "6 x the mass-mean diameter",
            TO(bedload.bed_depth), DERIVE(6 * c.proppant.sizes.mass_mean())},
           {"gap", K::quantity, Dim::length, {}, 1e-5, 0.5,
            "Open gap over the settled bed up to the slot top (the ROM's H - h).", {}, "5 x the mass-mean diameter",
            TO(bedload.gap), DERIVE(5 * c.proppant.sizes.mass_mean())},
           {"drive", K::choice, Dim::dimensionless, {}, 0, 0,
            "What drives the flow: a flow rate per unit aperture or a pressure gradient.",
            {"flow-rate", "pressure-gradient"}, {}, TO(bedload.drive)},
           {"flow_rate", K::quantity, Dim::flow_rate_per_width, {}, 0.0, 100.0,
            "Flow rate per unit aperture, m^2/s (the ROM's U (H - h) over a bank; drive = flow-rate).", {},
            "0.3 m/s x slot.height (the seed's slot flow, Table 7, squeezed over the bank)", TO(bedload.flow_rate),
            DERIVE(0.3 * c.slot.height)},
           {"pressure_gradient", K::quantity, Dim::pressure_gradient, 0.0, 0.0, 1e7,
            "Driving pressure gradient -dp/dx (drive = pressure-gradient).", {}, {}, TO(bedload.pressure_gradient)},
           {"settle_time", K::quantity, Dim::time, 0.3, 0.01, 100.0, "Time the rained-in bed settles with no flow.",
            {}, {}, TO(bedload.settle_time)},
           {"spin_up", K::quantity, Dim::time, 0.5, 0.0, 1000.0,
            "Time with the drive on before the averaging starts (the bed adjusts).", {}, {}, TO(bedload.spin_up)},
           {"duration", K::quantity, Dim::time, 2.0, 1e-3, 1e4, "Averaging window after the spin-up.", {}, {},
            TO(bedload.duration)},
           {"batches", K::integer, Dim::dimensionless, 10.0, 2.0, 1000.0,
            "Batch means of the flux over the averaging window (its standard error).", {}, {}, TO(bedload.batches)},
           {"coupling_interval", K::quantity, Dim::time, 2e-4, 1e-6, 1e-2,
            "Fluid time step = coupling interval (the fluid is implicit; the grains' drag relaxes in ~1e-2 s).", {}, {},
            TO(bedload.coupling_interval)},
           {"cells_per_diameter", K::quantity, Dim::dimensionless, 4.0, 1.0, 20.0,
            "Fluid cells per mass-mean diameter over the height.", {}, {}, TO(bedload.cells_per_diameter)},
           {"cessation", K::boolean, Dim::dimensionless, 0.0, 0, 1,
            "After the steady run, step the drive down until transport stops (the cessation threshold theta_c).", {},
            {}, TO(bedload.cessation)},
           {"cessation_factor", K::quantity, Dim::dimensionless, 0.85, 0.3, 0.99, "Drive multiplier per step.", {}, {},
            TO(bedload.cessation_factor)},
           {"cessation_step", K::quantity, Dim::time, 0.5, 0.01, 100.0,
            "Time per step of the cessation run (its first fifth not averaged).", {}, {}, TO(bedload.cessation_step)},
           {"cessation_flux", K::quantity, Dim::dimensionless, 1e-3, 1e-7, 1.0,
            "q_s / sqrt(R g d^3) below which transport has stopped.", {}, {}, TO(bedload.cessation_flux)},
           {"cessation_max_steps", K::integer, Dim::dimensionless, 30.0, 1.0, 1000.0, "Most steps of the cessation run.",
            {}, {}, TO(bedload.cessation_max_steps)},
       },
       {
           {"length >= 4 x the largest grain", "length", false,
            [](const Scope& s) -> std::optional<Broken> {
              const double dmax = largest_diameter(s.target);
              const double v = s.target.bedload.length;
              if (v >= 4 * dmax) return {};
              return broken(fmt::format("{} m is too short for a periodic cell: allowed from 4 x the largest grain "
                                        "({} m)", fmt_si(v), fmt_si(4 * dmax)));
            }},
           {"gap >= 1 largest grain", "gap", false,
            [](const Scope& s) -> std::optional<Broken> {
              const double dmax = largest_diameter(s.target);
              const double v = s.target.bedload.gap;
              if (v >= dmax) return {};
              return broken(fmt::format("{} m leaves no open gap: allowed from the largest grain ({} m)", fmt_si(v),
                                        fmt_si(dmax)));
            }},
           {"bed_depth >= 2 largest grains", "bed_depth", false,
            [](const Scope& s) -> std::optional<Broken> {
              const double dmax = largest_diameter(s.target);
              const double v = s.target.bedload.bed_depth;
              if (v >= 2 * dmax) return {};
              return broken(fmt::format("{} m is not a bed: allowed from 2 x the largest grain ({} m)", fmt_si(v),
                                        fmt_si(2 * dmax)));
            }},
       }},
      {"numerics", false, false, "Discretisation and solver settings.",
       {
           {"cells", K::integer, Dim::dimensionless, 250.0, 4.0, 200000.0, "Finite volumes along x.", {}, {},
            TO(numerics.cells)},
           {"rel_tol", K::quantity, Dim::dimensionless, 1e-4, 1e-10, 1e-2, "CVODE relative tolerance.", {}, {},
            TO(numerics.rel_tol)},
           {"output_interval", K::quantity, Dim::time, {}, 1e-6, 1e7, "Time between written profiles.", {},
            "total duration / 10", TO(numerics.output_interval),
            [](const Scope& s) -> std::optional<ParamValue> {
              if (s.target.schedule.empty()) return {}; // a DEM experiment: no profiles
              return ParamValue{s.target.total_duration() / 10.0};
            }},
           {"closures", K::text, Dim::dimensionless, {}, 0, 0,
            "Closure set: a name in closures/ (default, paper, ...) or a path to a .toml (relative to the case "
            "file's folder).", {}, "default", TO(numerics.closure_set)},
           {"gravity", K::quantity, Dim::acceleration, 9.81, 1.0, 30.0, "Gravitational acceleration.", {}, {},
            TO(numerics.gravity)},
           {"stop_at_equilibrium", K::boolean, Dim::dimensionless, 0.0, 0, 1,
            "End the run when the bank reaches equilibrium.", {}, {}, TO(numerics.stop_at_equilibrium)},
           {"equilibrium_tolerance", K::quantity, Dim::dimensionless, 0.01, 1e-6, 0.5,
            "Equilibrium event: crest growth rate below this fraction of h_eq / t_eq (instant estimate).", {}, {},
            TO(numerics.equilibrium_tolerance)},
           {"max_steps", K::integer, Dim::dimensionless, 500000.0, 100.0, 1e9,
            "CVODE step limit per solver call (each output interval is integrated in 20 calls).", {}, {},
            TO(numerics.max_steps)},
       },
       {
           {"output_interval >= 1e-5 x the schedule's total duration (at most 1e5 profiles)", "output_interval",
            false,
            [](const Scope& s) -> std::optional<Broken> {
              const Case& c = s.target;
              const double T = c.total_duration(), dt = c.numerics.output_interval;
              if (c.schedule.empty() || dt >= T * 1e-5 * (1 - 1e-9)) return {};
              return broken(fmt::format("{} s gives more than 1e5 profiles over the {} s schedule: allowed {} .. {} s",
                                        fmt_si(dt), fmt_si(T), fmt_si(T * 1e-5), fmt_si(1e7)));
            }},
           {"profiles x cells <= 2e7 values", "output_interval", false,
            [](const Scope& s) -> std::optional<Broken> {
              const Case& c = s.target;
              const Numerics& n = c.numerics;
              if (c.schedule.empty()) return {};
              // Written: t = 0, the interval grid and every stage end (upper bound: they may coincide).
              const double stages = static_cast<double>(c.schedule.size());
              const double profiles = std::floor(c.total_duration() / n.output_interval) + 1 + stages;
              if (profiles * n.cells <= 2e7) return {};
              const double room = 2e7 / n.cells - 1 - stages; // interval profiles left under the cap
              return broken(fmt::format(
                  "{} s gives {:.3g} profiles of {} cells ({:.3g} values) over the {} s schedule of {} stages (a "
                  "profile at every interval and every stage end): allowed up to 2e7 values, i.e. {}",
                  fmt_si(n.output_interval), profiles, n.cells, profiles * n.cells, fmt_si(c.total_duration()),
                  c.schedule.size(),
                  room >= 1 ? fmt::format("output_interval >= {} s", fmt_si(c.total_duration() / room))
                            : fmt::format("fewer stages or cells ({} stages x {} cells alone exceed it)",
                                          c.schedule.size(), n.cells)));
            }},
       }},
  };
  return spec;
}

#undef TO
#undef DERIVE
#undef BY_THE_RUN

const TableSpec& table_spec(std::string_view table) {
  for (const auto& t : case_file_spec())
    if (t.name == table) return t;
  throw std::logic_error(fmt::format("undeclared case-file table [{}]", table));
}

const ParamSpec& param_spec(std::string_view table, std::string_view key) {
  for (const auto& p : table_spec(table).params)
    if (p.key == key) return p;
  throw std::logic_error(fmt::format("undeclared case-file key {}.{}", table, key));
}

std::string_view source_name(Source s) {
  switch (s) {
  case Source::file: return "file";
  case Source::default_value: return "default";
  case Source::derived: return "derived";
  }
  return "?";
}

namespace params_detail {
std::string kind_text(ParamKind kind, units::Dim dim, const std::vector<std::string_view>& choices) {
  switch (kind) {
  case K::quantity: return fmt::format("quantity [{}]", units::si_unit(dim));
  case K::integer: return "integer";
  case K::boolean: return "boolean";
  case K::choice: {
    std::string s = "one of";
    for (auto c : choices) s += fmt::format(" `{}`", c);
    return s;
  }
  case K::text: return "string";
  case K::concentration: return "concentration";
  case K::special: return "see description";
  }
  return "?";
}
std::string default_text(ParamKind kind, const std::optional<double>& default_si,
                         const std::vector<std::string_view>& choices, std::string_view derived, bool derives) {
  if (derived == "required") return "required"; // a key without a default (closure sets)
  if (kind == K::choice) return std::string(choices.front()) + " (first)";
  if (kind == K::boolean && default_si) return *default_si != 0 ? "true" : "false";
  if (default_si) return fmt::format("{:g}", *default_si);
  if (derives && !derived.empty()) return fmt::format("derived: {}", derived);
  if (kind == K::text) return derived.empty() ? "empty" : fmt::format("`{}`", derived);
  if (kind == K::special) return "see description";
  return "required";
}
std::string range_text(ParamKind kind, double min, double max) {
  if (kind == K::quantity || kind == K::integer || kind == K::concentration)
    return fmt::format("{:g} .. {:g}", min, max);
  return "";
}
} // namespace params_detail

std::string case_tables_reference_markdown() {
  std::string md =
      "# Case-file reference\n\n"
      "Generated by `propdune reference` from the parameter declarations (src/core/params.cpp and, for "
      "closure sets, src/closures/closure_set.cpp); do not edit by hand.\n\n"
      "A quantity is a bare number in SI or a string `\"<number> <unit>\"`; the accepted units are "
      "listed in [units.md](units.md). Ranges are in SI and inclusive (to a relative 1e-9 of each bound). "
      "Unknown keys are errors. Text values (names, descriptions, choices) must not hold control "
      "characters or invalid UTF-8. A derived value is checked against its range like a given one, and "
      "`propdune check` echoes it with the source `derived`. The checks under a table are its cross-key "
      "rules.\n";
  md += tables_markdown(case_file_spec());
  return md;
}

} // namespace propdune
