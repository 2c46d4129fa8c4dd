// Fixed-step classical Runge-Kutta 4 with internal sub-steps; the
// quaternion is renormalised after every sub-step. The input is held
// constant over the step (zero-order hold, as the servos and ESCs see it).
#pragma once

#include "xvert/sim/model.hpp"

namespace xvert::sim {

inline void NormaliseQuaternion(StateVector& x) {
  auto q = x.segment<4>(StateIndex::kQ);
  const double n = q.norm();
  if (n > 0.0) q /= n;
}

// k1_first: the derivative at x0 with u, when the caller has it already
// (Simulator: the one Sense() evaluated); the same value Derivative gives.
// u.wind_ned: the air's velocity, held over the step like the input
// (wind.hpp).
inline StateVector Rk4Step(const VehicleModel& model, const StateVector& x0, const PreparedInput& u, double dt_s,
                           int substeps, const StateVector* k1_first = nullptr) {
  StateVector x = x0;
  const double h = dt_s / substeps;
  for (int i = 0; i < substeps; ++i) {
    const StateVector k1 = (i == 0 && k1_first) ? *k1_first : model.Derivative(x, u);
    const StateVector k2 = model.Derivative(x + 0.5 * h * k1, u);
    const StateVector k3 = model.Derivative(x + 0.5 * h * k2, u);
    const StateVector k4 = model.Derivative(x + h * k3, u);
    x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    NormaliseQuaternion(x);
  }
  return x;
}

inline StateVector Rk4Step(const VehicleModel& model, const StateVector& x0, const PlantInput& input, double dt_s,
                           int substeps, const Eigen::Vector3d& wind_ned = Eigen::Vector3d::Zero()) {
  PreparedInput u = model.Prepare(input);
  u.wind_ned = wind_ned;
  return Rk4Step(model, x0, u, dt_s, substeps);
}

}  // namespace xvert::sim
