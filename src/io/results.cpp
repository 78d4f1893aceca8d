// Result files: the JSON helpers every level uses (see results.hpp).
#include "propdune/io/results.hpp"

#include <nlohmann/json.hpp>

namespace propdune::io {

using nlohmann::json;

namespace {
json opt(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
} // namespace

json resolved_json(const Case& c) {
  json j = json::array();
  for (const auto& p : c.resolved)
    j.push_back({{"key", p.key}, {"value", p.value}, {"unit", p.unit}, {"source", source_name(p.source)},
                 {"given", p.as_given}});
  return j;
}

json metrics_json(const DuneMetrics& m) {
  return {{"crest_height_m", m.crest_height},
          {"crest_fraction_of_H", m.crest_fraction},
          {"crest_x_up_m", m.crest_x_up},
          {"crest_x_down_m", m.crest_x_down},
          {"build_angle_deg", opt(m.build_angle_deg)},
          {"drawdown_angle_deg", opt(m.drawdown_angle_deg)},
          {"unfilled_area_m2", m.unfilled_area},
          {"unfilled_fraction", m.unfilled_fraction},
          {"dune_length_m", m.dune_length},
          {"placed_volume_m3", m.placed_volume},
          {"placed_mass_kg", m.placed_mass}};
}

DuneMetrics metrics_from_json(const json& j) {
  auto angle = [](const json& v) { return v.is_null() ? std::nullopt : std::optional<double>(v.get<double>()); };
  DuneMetrics m{};
  m.crest_height = j.at("crest_height_m").get<double>();
  m.crest_fraction = j.at("crest_fraction_of_H").get<double>();
  m.crest_x_up = j.at("crest_x_up_m").get<double>();
  m.crest_x_down = j.at("crest_x_down_m").get<double>();
  m.build_angle_deg = angle(j.at("build_angle_deg"));
  m.drawdown_angle_deg = angle(j.at("drawdown_angle_deg"));
  m.unfilled_area = j.at("unfilled_area_m2").get<double>();
  m.unfilled_fraction = j.at("unfilled_fraction").get<double>();
  m.dune_length = j.at("dune_length_m").get<double>();
  m.placed_volume = j.at("placed_volume_m3").get<double>();
  m.placed_mass = j.at("placed_mass_kg").get<double>();
  return m;
}

} // namespace propdune::io
