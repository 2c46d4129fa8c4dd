// The dispersion file of a Monte Carlo campaign (config/dispersions/*.yaml;
// format in rt_sim/README.md, "Monte Carlo"): which parameters of the plant
// are uncertain and by which distribution about the nominal vehicle.
// Strict like every configuration file: an unknown parameter, a missing or
// second distribution, a spread that can reach a non-physical value (a
// negative mass, a positive damping derivative) or a file with nothing to
// disperse stops with one line naming the file, line and key.
#pragma once

#include <string>

#include "xvert/sim/config_io.hpp"
#include "xvert/sim/dispersion.hpp"

namespace xvert::sim {

// The nominal vehicle and sensors are what the spreads are taken about and
// checked against. Throws ConfigError.
// wind: the nominal wind (the --wind file's; still air by default), about
// which the wind.* entries spread.
DispersionSet LoadDispersions(const std::string& path, const VehicleParams& vehicle, const SensorParams& sensors,
                              const WindParams& wind = WindParams{});

}  // namespace xvert::sim
