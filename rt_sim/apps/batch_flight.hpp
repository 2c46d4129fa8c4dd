// What every flight of xvert_batch shares, onto one flight's setup: sensor
// noise on or off, and the command path given on the command line (the
// link's delay model, the FC's compute time, how a command takes effect;
// closed_loop.hpp, SilSetup).
#pragma once

#include "xvert/sim/closed_loop.hpp"

namespace xvert::batch {

inline void ApplyBatchSettings(const sim::SilSetup& path, bool noise, sim::SilSetup* s) {
  s->noise = noise;
  s->delay = path.delay;
  s->fc_compute = path.fc_compute;
  s->apply = path.apply;
}

}  // namespace xvert::batch
