// What xvert_fc_emulator's options name, loaded and checked before the FC
// boots: the controller (BNC, NDI, INDI), its parameters from the gain
// preset and the vehicle, the configuration's hash, and the --m0-time table.
// The gains' dt_s must be the rig's loop period: the laws' filters and
// integrators are discretised at dt_s, and stepped at another rate they
// would run wrong, silently (rt_sim refuses a preset that differs, as here).
// A table must be the one of the controller it delays. Each refusal is one
// line on stderr, and the program exits 2.
#pragma once

#include <string>

#include "emulator_options.hpp"
#include "m0_time.hpp"
#include "xvert/ctrl/flight_controller.hpp"

namespace xvert::emulator {

struct EmulatorSetup {
  ctrl::ControllerKind kind = ctrl::ControllerKind::kIndi;
  ctrl::FlightControllerParams params;
  std::string config_hash;
  M0Time m0_time;
};

// False (the reason printed) when an option is refused.
bool LoadEmulatorSetup(const EmulatorOptions& o, EmulatorSetup* s);

}  // namespace xvert::emulator
