#include "xvert/sim/campaign.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <thread>

namespace xvert::sim {

const char* ToString(FcScaleParam p) {
  switch (p) {
    case FcScaleParam::kNone: return "none";
    case FcScaleParam::kG: return "g";
    case FcScaleParam::kInertia: return "inertia";
    case FcScaleParam::kMass: return "mass";
  }
  return "?";
}

bool ParseFcScaleParam(const std::string& name, FcScaleParam* out) {
  for (FcScaleParam p : {FcScaleParam::kG, FcScaleParam::kInertia, FcScaleParam::kMass}) {
    if (name == ToString(p)) {
      *out = p;
      return true;
    }
  }
  return false;
}

bool ParseFcScaleSweep(const std::string& spec, FcScaleParam* param, std::vector<double>* factors,
                       std::string* error) {
  const std::size_t colon = spec.find(':');
  double lo = 0.0, hi = 0.0;
  int n = 0;
  char tail = 0;
  if (colon == std::string::npos || !ParseFcScaleParam(spec.substr(0, colon), param) ||
      std::sscanf(spec.c_str() + colon + 1, "%lf:%lf:%d%c", &lo, &hi, &n, &tail) != 3) {
    *error = "expected PARAM:LO:HI:N with PARAM one of g, inertia, mass";
    return false;
  }
  if (!(lo > 0.0) || !(hi >= lo) || n < 1 || n > 1000 || (n == 1 && hi != lo)) {
    *error = "need 0 < LO <= HI and 1 <= N <= 1000 (N = 1 only when LO = HI)";
    return false;
  }
  factors->clear();
  for (int i = 0; i < n; ++i) {
    const double f = n == 1 ? lo : lo * std::pow(hi / lo, static_cast<double>(i) / (n - 1));
    factors->push_back(i == n - 1 ? hi : f);
  }
  return true;
}

SilSetup MakeCampaignSetup(const LoadedExperiment& e, ctrl::ControllerKind kind, const DispersionSet* set,
                           const PlantSample* sample, FcScaleParam param, double factor, std::uint64_t noise_seed) {
  SilSetup s = MakeSilSetup(e, kind, noise_seed);
  if (set != nullptr && sample != nullptr) ApplyPlantSample(*set, *sample, &s.vehicle, &s.sensors, &s.wind);
  ctrl::ControlModel& m = s.fc.model;
  const float k = static_cast<float>(factor);
  switch (param) {
    case FcScaleParam::kNone: break;
    case FcScaleParam::kG:
      for (int i = 0; i < 3; ++i) m.g_diag[i] *= k;
      break;
    case FcScaleParam::kInertia:
      for (auto& row : m.inertia_kgm2.m)
        for (float& x : row) x *= k;
      m.Finalise();
      break;
    case FcScaleParam::kMass: m.mass_kg *= k; break;
  }
  return s;
}

FlightOutcome Summarise(const SilResult& r) {
  FlightOutcome o;
  o.rms_q = r.metrics.rms_q_mean;
  o.mu = r.metrics.mu_mean;
  o.touched_ground = r.touched_ground_in_flight || !r.finite;
  o.min_height_m = r.min_height_in_flight_m;
  o.first_contact_s = r.first_contact_in_flight_s;
  if (!r.finite) o.rms_q = o.mu = std::nan("");
  return o;
}

void ParallelFor(std::size_t n, unsigned threads, const std::function<void(std::size_t)>& fn) {
  const unsigned workers =
      std::max(1u, std::min<unsigned>(threads == 0 ? std::thread::hardware_concurrency() : threads,
                                      static_cast<unsigned>(std::max<std::size_t>(n, 1))));
  std::atomic<std::size_t> next{0};
  std::vector<std::thread> pool;
  for (unsigned w = 0; w < workers; ++w) {
    pool.emplace_back([&] {
      for (std::size_t i = next++; i < n; i = next++) fn(i);
    });
  }
  for (auto& t : pool) t.join();
}

}  // namespace xvert::sim
