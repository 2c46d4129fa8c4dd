// Assembling a closed-loop run from the configuration files, and writing its
// time series. Host-side glue shared by the batch runner, the tests and the
// tuning tools.
#pragma once

#include <cstdint>
#include <string>

#include "xvert/sim/closed_loop.hpp"
#include "xvert/sim/config_io.hpp"
#include "xvert/sim/trim.hpp"
#include "xvert/sim/wind_io.hpp"

namespace xvert::sim {

// The plant flies vehicle_path; the flight controller's model (mass,
// inertia, propeller and motor constants, the hover trim it feed-forwards)
// comes from fc_vehicle_path, the FC's knowledge of the vehicle, which need
// not be the truth. Empty: the same file, the FC knows the plant exactly
// (ARCHITECTURE.md, "Plant and the controller's model").
struct ExperimentConfig {
  std::string vehicle_path;
  std::string gains_path;
  std::string maneuver_path;
  std::string fc_vehicle_path{};
  // The air the plant flies in (config/wind/*.yaml); empty: still air, the
  // paper's assumption.
  std::string wind_path{};
};

// Paths of the shipped configuration under a source tree.
ExperimentConfig DefaultExperimentConfig(const std::string& root);

struct LoadedExperiment {
  VehicleParams vehicle;  // the plant's truth
  SensorParams sensors;
  ManeuverParams maneuver;
  GainPreset gains;
  HoverTrim trim;         // the plant's hover trim
  VehicleParams fc_vehicle;  // what the FC believes (== vehicle by default)
  HoverTrim fc_trim;         // the trim of fc_vehicle, which the FC's model holds
  bool fc_matches_plant = true;  // fc_vehicle came from the plant's own file
  WindParams wind;               // still air unless a wind file was given
  std::string config_hash;
};

// Throws ConfigError (one line naming file, key and value) on bad input.
LoadedExperiment LoadExperiment(const ExperimentConfig& c);

// The flight-controller parameters for one controller from a loaded
// experiment, its model made from fc_vehicle and fc_trim (never from the
// plant's); NDI and INDI invert the preset's configured G diagonal.
ctrl::FlightControllerParams MakeFlightControllerParams(const LoadedExperiment& e, ctrl::ControllerKind kind);

SilSetup MakeSilSetup(const LoadedExperiment& e, ctrl::ControllerKind kind, std::uint64_t seed);

// One row per step; columns documented in rt_sim/README.md ("Outputs of the
// batch runner").
void WriteRunCsv(const std::string& path, const SilResult& r, ctrl::ControllerKind kind);

}  // namespace xvert::sim
