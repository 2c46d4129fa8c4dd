// A Monte Carlo campaign's flights: one controller on one plant (nominal or
// a dispersed sample) with the flight controller's model as loaded or with
// one of its entries scaled against the plant's (a mismatch sweep), and the
// flights spread over the cores. Host-side glue for xvert_batch
// (rt_sim/README.md, "Monte Carlo").
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "xvert/sim/dispersion.hpp"
#include "xvert/sim/experiment.hpp"

namespace xvert::sim {

// Which of the flight controller's model entries a sweep scales.
enum class FcScaleParam : std::uint8_t {
  kNone,
  kG,        // the control effectiveness G (48) that NDI and INDI invert
  kInertia,  // J_uav (its inverse too), in every law
  kMass,     // m_uav, in the velocity law
};
const char* ToString(FcScaleParam p);
bool ParseFcScaleParam(const std::string& name, FcScaleParam* out);

// "PARAM:LO:HI:N": N factors from LO to HI, evenly spaced in log (both ends
// included; N = 1 gives LO). False with a reason in *error.
bool ParseFcScaleSweep(const std::string& spec, FcScaleParam* param, std::vector<double>* factors,
                       std::string* error);

// What one flight is: the plant (sample nullptr: nominal) and the factor on
// the FC's model entry. Scaling a model entry by 1 leaves it bit-identical.
SilSetup MakeCampaignSetup(const LoadedExperiment& e, ctrl::ControllerKind kind, const DispersionSet* set,
                           const PlantSample* sample, FcScaleParam param, double factor, std::uint64_t noise_seed);

struct FlightOutcome {
  double rms_q = 0.0;  // mean over the axes, (62)
  double mu = 0.0;     // mean over the inputs, (63)
  bool touched_ground = false;  // in flight, or the state diverged
  double min_height_m = 0.0;
  double first_contact_s = -1.0;  // first ground contact in flight (-1: none)
};
FlightOutcome Summarise(const SilResult& r);

// fn(i) for every i in [0, n), on `threads` threads (0: one per core), each
// taking the next index: fn must write only its own result, which is then
// independent of the number of threads.
void ParallelFor(std::size_t n, unsigned threads, const std::function<void(std::size_t)>& fn);

}  // namespace xvert::sim
