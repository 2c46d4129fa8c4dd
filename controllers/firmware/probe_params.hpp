// The flight-controller parameters both firmware probes run with: defaults
// everywhere, plus the vehicle values Configure() cannot default (Appendix A
// of the paper). Probe-only: the real firmware gets its parameters from the
// generated xvert_fc_params.hpp.
#pragma once

#include "xvert/ctrl/flight_controller.hpp"

namespace xvert::firmware {

inline ctrl::FlightControllerParams ProbeParams(ctrl::ControllerKind kind) {
  ctrl::FlightControllerParams p;
  p.kind = kind;
  p.model.k_thrust = 1.0166e-6f;
  p.model.k_torque = 7.867e-9f;
  p.model.bnc_cx_m2 = 0.0122f;
  p.model.bnc_cy_m2 = 0.0034f;
  p.model.inertia_kgm2.m[0][0] = 3.0e-3f;
  p.model.inertia_kgm2.m[1][1] = 6.2e-4f;
  p.model.inertia_kgm2.m[2][2] = 3.5e-3f;
  p.model.inertia_kgm2.m[0][2] = -14e-6f;
  p.model.inertia_kgm2.m[2][0] = -14e-6f;
  return p;
}

}  // namespace xvert::firmware
