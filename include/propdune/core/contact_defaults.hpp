#pragma once
// The seed's contact parameters (Energies 2020, 13(8), 2099): Table 1 (lab tests, in air, per wall
// material), Table 6 (the CFD-DEM runs: plexiglass in slickwater), the slickwater restitution
// factor (2.1.3, refs 34-36) and the proppant-proppant restitution (2.2). One table, used by the
// case-file defaults ([contacts], core/params.cpp) and by the lab reduction (calib/lab_reduction).
#include <string_view>

namespace propdune::contact_defaults {

/// "The coefficient of restitution in slickwater is 40% of the value in the air" (seed 2.1.3).
inline constexpr double slickwater_restitution_factor = 0.4;

/// Proppant-proppant restitution: 0.53 in air (after Mack et al., seed 2.2), 0.21 in slickwater
/// (seed Table 6).
inline constexpr double pp_restitution_air = 0.53;
inline constexpr double pp_restitution_slickwater = 0.21;
/// Proppant-proppant friction of seed Table 6.
inline constexpr double pp_static_friction = 0.6;
inline constexpr double pp_rolling_friction = 0.05;

/// Proppant-wall values of one wall material: restitution in air, static and rolling friction.
struct Wall {
  std::string_view material; // as in the case file's contacts.wall_material
  std::string_view source;   // "Table 6" or "Table 1"
  std::string_view surface;  // what the wall is
  double e_air, mu_s, mu_r;
};

/// The wall materials, in the order of contacts.wall_material's choices (the first is the default).
inline constexpr Wall walls[] = {
    {"table6", "Table 6", "plexiglass", 0.6, 0.1944, 0.005},
    {"plexiglass", "Table 1", "plexiglass", 0.6, 0.1944, 6.5e-4},
    {"shale", "Table 1", "shale", 0.36, 0.84, 0.24},
};

/// The entry of `material` (the Table 6 entry for an unknown name).
constexpr const Wall& wall(std::string_view material) {
  for (const Wall& w : walls)
    if (w.material == material) return w;
  return walls[0];
}

/// Restitution in a medium ("air" or "slickwater") from the value in air.
constexpr double restitution_in(std::string_view medium, double e_air) {
  return medium == "air" ? e_air : slickwater_restitution_factor * e_air;
}

} // namespace propdune::contact_defaults
