#include "emulator_setup.hpp"

#include <cmath>
#include <cstdio>

#include "xvert/rig/rig_config.hpp"
#include "xvert/sim/config_io.hpp"
#include "xvert/sim/simulator.hpp"

namespace xvert::emulator {
namespace {

// The parameters of s->kind from the experiment's files, at the rig's rate.
bool LoadParams(const EmulatorOptions& o, EmulatorSetup* s) {
  try {
    const sim::LoadedExperiment e = sim::LoadExperiment(o.cfg);
    s->params = sim::MakeFlightControllerParams(e, s->kind);
    s->config_hash = e.config_hash;
    const rig::RigParams rig = rig::LoadRig(o.rig_path);
    const double gains_rate = 1.0 / sim::PeriodFromFloat(e.gains.dt_s);
    if (std::fabs(gains_rate - rig.rate_hz) > 1e-6 * rig.rate_hz) {
      std::fprintf(stderr,
                   "xvert_fc_emulator: %s: dt_s = %g s (%g Hz) does not match the rig's loop rate %g Hz (%s, "
                   "loop.rate_hz)\n",
                   o.cfg.gains_path.c_str(), double(e.gains.dt_s), gains_rate, rig.rate_hz, o.rig_path.c_str());
      return false;
    }
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "xvert_fc_emulator: %s\n", ex.what());
    return false;
  }
  return true;
}

bool LoadTable(const EmulatorOptions& o, EmulatorSetup* s) {
  if (o.m0_time_path.empty()) return true;
  std::string err;
  if (!LoadM0Time(o.m0_time_path, &s->m0_time, &err)) {
    std::fprintf(stderr, "xvert_fc_emulator: --m0-time: %s\n", err.c_str());
    return false;
  }
  if (s->m0_time.controller != ctrl::ToString(s->kind)) {
    std::fprintf(stderr, "xvert_fc_emulator: --m0-time: %s is the table of %s, not of --controller %s\n",
                 o.m0_time_path.c_str(), s->m0_time.controller.c_str(), ctrl::ToString(s->kind));
    return false;
  }
  return true;
}

}  // namespace

bool LoadEmulatorSetup(const EmulatorOptions& o, EmulatorSetup* s) {
  if (!ctrl::ParseControllerKind(o.controller.c_str(), &s->kind)) {
    std::fprintf(stderr, "xvert_fc_emulator: --controller: unknown controller '%s' (BNC, NDI, INDI)\n",
                 o.controller.c_str());
    return false;
  }
  return LoadParams(o, s) && LoadTable(o, s);
}

}  // namespace xvert::emulator
