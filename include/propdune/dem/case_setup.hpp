#pragma once
// The DEM engine set up from a case: materials 0 (grains) and 1 (walls), the grain-grain and
// grain-wall contacts, the time step from the Rayleigh time of the smallest grain, the neighbour
// list skin, the thread count; and the record of the resolved inputs a checkpoint keeps. Used by
// the calibration experiments (calib) and the CFD-DEM slot run (cfd) alike.
#include <string>
#include <string_view>
#include <vector>

#include "propdune/core/case.hpp"
#include "propdune/dem/system.hpp"

namespace propdune::dem {

/// What the engine derived from the case's physical inputs.
struct DerivedNumerics {
  double dt = 0;            // s
  double rayleigh_time = 0; // s, of the smallest grain
  double skin = 0;          // m
  int threads = 1;
  std::vector<std::string> warnings;
};

/// Materials 0 (grains) and 1 (walls), contacts pp and pw, time step and list settings of a case.
struct EngineSetup {
  Settings settings;
  std::vector<Material> materials;
  ContactSpec pp, pw;
  double rolling_damping = 0.3; // eta_r of the EPSD rolling model (dem.rolling_damping)
  DerivedNumerics derived;
  System make_system() const;
};
EngineSetup engine_setup(const Case& c, double smallest_radius);

/// The resolved case as a checkpoint records it (dem::CaseRecord: the keys and values of
/// Case::resolved) for the run `run` ("tilt", "roll", "bounce", "repose", "slot"): a resume is
/// refused when any of them differs. Left out: the tables of the other experiments (they do not
/// enter this run), and the keys a resumed run may change without changing its results
/// (dem.threads: the thread count; dem.checkpoint_interval: when the next checkpoints are written;
/// case.name and case.description: labels).
CaseRecord checkpoint_record(const Case& c, std::string_view run);

} // namespace propdune::dem
