// Dispersions of the plant for a Monte Carlo campaign: which parameters of
// the simulated vehicle and its sensors may differ from the nominal ones,
// by which distribution, and a seeded Latin hypercube that draws the
// dispersed plants. The flight controller's model is never dispersed: the
// campaign measures how a controller built for the nominal vehicle flies
// vehicles that are not it (ARCHITECTURE.md, "Plant and the controller's
// model"). The file format is rt_sim/README.md, "Monte Carlo".
//
// Pure: no files, clocks or threads. Every draw is a function of (the
// dispersions, seed, number of samples, index) alone.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "xvert/sim/vehicle_params.hpp"
#include "xvert/sim/wind.hpp"

namespace xvert::sim {

// One scalar of the plant that a dispersion may move. get() reads its
// nominal value; set() writes a value into a copy of the nominal vehicle
// (once per sample, on the nominal copy: see the notes in dispersion.cpp
// for the few that are not plain fields). The physical range [lo, hi] (an
// end open unless *_closed) is what every value drawn must lie in.
struct DispersedParameter {
  const char* name;  // dotted, after the sections of config/xvert.yaml
  const char* unit;
  // The wind's entries (wind.*) act on the --wind file's parameters.
  double (*get)(const VehicleParams&, const SensorParams&, const WindParams&);
  void (*set)(VehicleParams*, SensorParams*, WindParams*, double value);
  double lo;
  bool lo_closed;
  double hi;
  bool hi_closed;
};

// Every parameter a dispersion file may name, in a fixed order.
std::span<const DispersedParameter> DispersedParameters();
// Index into DispersedParameters(), -1 if unknown.
int FindDispersedParameter(const std::string& name);

enum class DistributionKind : std::uint8_t {
  kNormal,        // nominal + N(0, a^2), truncated at +-kTruncationSigma
  kUniform,       // nominal + U(-a, a)
  kScaleNormal,   // nominal * N(1, a^2), truncated at +-kTruncationSigma
  kScaleUniform,  // nominal * U(a, b)
};
const char* ToString(DistributionKind k);

// A normal is truncated so that a sample can never leave the checked range.
inline constexpr double kTruncationSigma = 3.0;

struct Dispersion {
  int parameter = -1;  // index into DispersedParameters()
  DistributionKind kind = DistributionKind::kNormal;
  double a = 0.0;  // sigma (normal, scale_normal), half width (uniform), low (scale_uniform)
  double b = 0.0;  // high (scale_uniform)
};

struct DispersionSet {
  std::string source;  // the file it was read from, for reports
  std::vector<Dispersion> items;
};

// The value at the quantile u in [0, 1) of d about the nominal value.
double DispersedValue(const Dispersion& d, double nominal, double u);
// The smallest and largest value d can give about the nominal value.
void DispersionRange(const Dispersion& d, double nominal, double* lo, double* hi);
// Empty when that range lies in the parameter's physical range, else why
// not (e.g. "reaches -0.01 at -3 sigma; must be > 0").
std::string CheckPhysical(const Dispersion& d, double nominal);

// The standard normal's quantile function, |result| finite for u in (0, 1).
double NormalQuantile(double u);

// A column of a Latin hypercube of n samples: n quantiles in [0, 1), one in
// each stratum [k/n, (k+1)/n), in an order drawn from (seed, name). Keyed by
// the parameter's name rather than its position, so that adding a
// parameter to a file leaves the draws of the others as they were.
std::vector<double> LatinHypercubeColumn(std::uint64_t seed, const std::string& name, int n);

struct PlantSample {
  int index = 0;
  std::uint64_t noise_seed = 0;  // the sensor noise of this sample's flights
  std::vector<double> values;    // one per item of the set, in its order
};

// The n dispersed plants of (set, seed): sample i is the same whatever
// else is computed, in whatever order.
std::vector<PlantSample> DrawPlants(const DispersionSet& set, const VehicleParams& vehicle,
                                    const SensorParams& sensors, std::uint64_t seed, int n,
                                    const WindParams& wind = WindParams{});

// The nominal vehicle and sensors with one sample's values set.
// wind nullptr: the set must not disperse the wind (its entries are then
// applied to a scratch copy and have no effect).
void ApplyPlantSample(const DispersionSet& set, const PlantSample& s, VehicleParams* vehicle, SensorParams* sensors,
                      WindParams* wind = nullptr);

// The noise seed of sample `index` of a campaign seeded with `seed`.
std::uint64_t SampleNoiseSeed(std::uint64_t seed, int index);

}  // namespace xvert::sim
