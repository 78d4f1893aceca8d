// The JSON of a bedload cell's result (calib/bedload_json.hpp). One table of the scalar fields
// (key, member) serves both directions, so a field cannot be written and forgotten on reading.
#include "propdune/calib/bedload_json.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>

#include "propdune/core/error.hpp"

namespace propdune::calib {

using nlohmann::json;

namespace {

// The scalar fields, SI; the unit is in the key.
constexpr std::array<std::pair<const char*, double BedloadResult::*>, 28> kScalars{{
    {"length_m", &BedloadResult::length},
    {"aperture_m", &BedloadResult::aperture},
    {"height_m", &BedloadResult::height},
    {"grain_diameter_m", &BedloadResult::grain_diameter},
    {"density_ratio", &BedloadResult::density_ratio},
    {"flow_rate_m2_per_s", &BedloadResult::flow_rate},
    {"pressure_gradient_pa_per_m", &BedloadResult::pressure_gradient},
    {"bed_surface_m", &BedloadResult::bed_surface},
    {"gap_m", &BedloadResult::gap},
    {"packed_height_m", &BedloadResult::packed_height},
    {"packed_gap_m", &BedloadResult::packed_gap},
    {"bed_shear_pa", &BedloadResult::bed_shear},
    {"bed_fluid_shear_pa", &BedloadResult::bed_fluid_shear},
    {"total_drag_shear_pa", &BedloadResult::total_drag_shear},
    {"u_star_m_per_s", &BedloadResult::u_star},
    {"shields", &BedloadResult::shields},
    {"flux_m2_per_s", &BedloadResult::flux},
    {"flux_stderr_m2_per_s", &BedloadResult::flux_stderr},
    {"flux_star", &BedloadResult::flux_star},
    {"flux_first_half_m2_per_s", &BedloadResult::flux_first_half},
    {"flux_second_half_m2_per_s", &BedloadResult::flux_second_half},
    {"transport_layer_bottom_m", &BedloadResult::transport_layer_bottom},
    {"transport_layer_top_m", &BedloadResult::transport_layer_top},
    {"transport_layer_m", &BedloadResult::transport_layer},
    {"averaging_time_s", &BedloadResult::averaging_time},
    {"theta_c", &BedloadResult::theta_c},
    {"theta_c_uncertainty", &BedloadResult::theta_c_uncertainty},
    {"wall_seconds", &BedloadResult::wall_seconds},
}};

constexpr std::array<std::pair<const char*, std::vector<double> BedloadProfiles::*>, 5> kProfiles{{
    {"z_m", &BedloadProfiles::z},
    {"solid_fraction", &BedloadProfiles::solid_fraction},
    {"grain_velocity_m_per_s", &BedloadProfiles::grain_velocity},
    {"fluid_velocity_m_per_s", &BedloadProfiles::fluid_velocity},
    {"flux_density_m_per_s", &BedloadProfiles::flux_density},
}};

constexpr std::array<std::pair<const char*, double CessationStep::*>, 4> kSteps{{
    {"drive", &CessationStep::drive},
    {"shields", &CessationStep::shields},
    {"flux_m2_per_s", &CessationStep::flux},
    {"flux_star", &CessationStep::flux_star},
}};

/// A JSON number for a double: non-finite values (a failed measurement) are null, which the reader
/// refuses by name rather than silently reading as 0.
json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

const json& member(const json& j, const std::string& where, const char* key) {
  if (!j.is_object()) throw InputError(fmt::format("bedload result: {} is not a JSON object", where));
  const auto it = j.find(key);
  if (it == j.end()) throw InputError(fmt::format("bedload result: {}missing key '{}'", where.empty() ? "" : where + ": ", key));
  return *it;
}

double finite(const json& j, const std::string& where, const char* key) {
  const json& v = member(j, where, key);
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    throw InputError(fmt::format("bedload result: {}'{}' is not a finite number (got {})",
                                 where.empty() ? "" : where + ": ", key, printable(v.dump())));
  return v.get<double>();
}

template <class Int> Int count(const json& j, const char* key) {
  const json& v = member(j, "", key);
  if (!v.is_number_integer() || v.get<long long>() < 0 ||
      static_cast<unsigned long long>(v.get<long long>()) > static_cast<unsigned long long>(std::numeric_limits<Int>::max()))
    throw InputError(fmt::format("bedload result: '{}' is not a non-negative integer (got {})", key, printable(v.dump())));
  return static_cast<Int>(v.get<long long>());
}

} // namespace

json bedload_result_to_json(const BedloadResult& r) {
  json j = json::object();
  for (const auto& [key, field] : kScalars) j[key] = number(r.*field);
  j["batches"] = r.batches;
  j["cessation_reached"] = r.cessation_reached;
  j["mobile_grains"] = r.mobile_grains;
  j["floor_grains"] = r.floor_grains;
  j["steps"] = r.steps;
  json prof = json::object();
  for (const auto& [key, field] : kProfiles) {
    json a = json::array();
    for (double v : r.profiles.*field) a.push_back(number(v));
    prof[key] = std::move(a);
  }
  j["profiles"] = std::move(prof);
  json steps = json::array();
  for (const auto& s : r.cessation) {
    json o = json::object();
    for (const auto& [key, field] : kSteps) o[key] = number(s.*field);
    steps.push_back(std::move(o));
  }
  j["cessation"] = std::move(steps);
  return j;
}

BedloadResult bedload_result_from_json(const json& j) {
  if (!j.is_object()) throw InputError("bedload result: not a JSON object");
  BedloadResult r;
  for (const auto& [key, field] : kScalars) r.*field = finite(j, "", key);
  r.batches = count<int>(j, "batches");
  const json& reached = member(j, "", "cessation_reached");
  if (!reached.is_boolean())
    throw InputError(fmt::format("bedload result: 'cessation_reached' is not true or false (got {})",
                                 printable(reached.dump())));
  r.cessation_reached = reached.get<bool>();
  r.mobile_grains = count<std::size_t>(j, "mobile_grains");
  r.floor_grains = count<std::size_t>(j, "floor_grains");
  r.steps = count<long>(j, "steps");
  const json& prof = member(j, "", "profiles");
  std::size_t n = 0;
  for (std::size_t k = 0; k < kProfiles.size(); ++k) {
    const auto& [key, field] = kProfiles[k];
    const json& a = member(prof, "profiles", key);
    if (!a.is_array()) throw InputError(fmt::format("bedload result: profiles: '{}' is not an array", key));
    if (k == 0) n = a.size();
    if (a.size() != n)
      throw InputError(fmt::format("bedload result: profiles: '{}' has {} values, '{}' {}", key, a.size(),
                                   kProfiles[0].first, n));
    auto& out = r.profiles.*field;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!a[i].is_number() || !std::isfinite(a[i].get<double>()))
        throw InputError(fmt::format("bedload result: profiles: '{}'[{}] is not a finite number (got {})", key, i,
                                     printable(a[i].dump())));
      out.push_back(a[i].get<double>());
    }
  }
  const json& steps = member(j, "", "cessation");
  if (!steps.is_array()) throw InputError("bedload result: 'cessation' is not an array");
  for (std::size_t i = 0; i < steps.size(); ++i) {
    CessationStep s;
    const std::string where = fmt::format("cessation[{}]", i);
    for (const auto& [key, field] : kSteps) s.*field = finite(steps[i], where, key);
    r.cessation.push_back(s);
  }
  return r;
}

} // namespace propdune::calib
