#include "xvert/sim/closed_loop.hpp"

#include <algorithm>
#include <cmath>

#include "xvert/sim/integrator.hpp"
#include "xvert/sim/trim.hpp"

namespace xvert::sim {

namespace {

ctrl::Reference ToFloat(const ReferenceSample& r) {
  ctrl::Reference out;
  out.u_mps = static_cast<float>(r.u_mps);
  out.pd_m = static_cast<float>(r.pd_m);
  out.q = {static_cast<float>(r.q[0]), static_cast<float>(r.q[1]), static_cast<float>(r.q[2]),
           static_cast<float>(r.q[3])};
  return out;
}

}  // namespace

SilResult RunSil(const SilSetup& s, const char** error) {
  SilResult res;
  ctrl::FlightController fc;
  if (const char* e = fc.Configure(s.fc)) {
    if (error) *error = e;
    res.finite = false;
    return res;
  }
  const VehicleModel model(s.vehicle);
  SensorModel sensors(s.sensors, s.seed, s.noise);
  const Maneuver maneuver(s.maneuver);

  const double dt = s.fc.dt_s;
  const int substeps = std::max(1, static_cast<int>(std::ceil(dt / s.max_substep_s - 1e-9)));
  const int n = static_cast<int>(std::floor(s.maneuver.end_time_s / dt + 1e-9)) + 1;

  StateVector x = RestingOnGround(s.vehicle);
  bool echo = false;
  const double range0 = sensors.TrueRange(x, &echo);
  fc.Reset({0.70710678f, 0.0f, 0.70710678f, 0.0f}, static_cast<float>(range0));

  std::vector<double> t_log;
  std::vector<std::array<double, 4>> q_log, qref_log;
  std::vector<std::array<double, 3>> u_log;
  t_log.reserve(static_cast<size_t>(n));
  q_log.reserve(static_cast<size_t>(n));
  qref_log.reserve(static_cast<size_t>(n));
  u_log.reserve(static_cast<size_t>(n));
  if (s.record) res.log.reserve(static_cast<size_t>(n));

  const double flight_from = maneuver.ClimbEndTime();
  const double flight_to = s.maneuver.landing_time_s;
  res.min_height_in_flight_m = 1e300;
  PlantInput applied{};
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    ForceBreakdown fb;
    model.Derivative(x, applied, &fb);
    const SensorReading z = sensors.Sample(x, fb.specific_force_b);
    const ReferenceSample ref = maneuver.At(t);
    const ctrl::FlightControllerOutput out = fc.Step(z.ToFloat(), ToFloat(ref));

    if (t >= flight_from && t <= flight_to) {
      res.min_height_in_flight_m = std::min(res.min_height_in_flight_m, fb.lowest_point_height_m);
      if (fb.contacts > 0) res.touched_ground_in_flight = true;
    }
    const Quat q = x.segment<4>(StateIndex::kQ);
    t_log.push_back(t);
    q_log.push_back({q[0], q[1], q[2], q[3]});
    qref_log.push_back({ref.q[0], ref.q[1], ref.q[2], ref.q[3]});
    u_log.push_back({out.u.delta_a_rad, out.u.delta_e_rad, out.u.tau_r});
    if (s.record) {
      StepRecord r;
      r.t_s = t;
      r.x = x;
      r.ref = ref;
      r.z = z;
      r.est = out.estimate;
      r.act = out.actuators;
      r.u = out.u;
      r.contacts = fb.contacts;
      r.lowest_point_height_m = fb.lowest_point_height_m;
      res.log.push_back(r);
    }

    applied = {out.actuators.delta_right_rad, out.actuators.delta_left_rad, out.actuators.tau_right,
               out.actuators.tau_left};
    x = Rk4Step(model, x, applied, dt, substeps);
    ++res.steps;
    if (!x.allFinite()) {
      res.finite = false;
      break;
    }
  }
  res.metrics = ComputeMetrics(t_log, q_log, qref_log, u_log, s.maneuver.metric_start_s, s.maneuver.metric_end_s);
  return res;
}

}  // namespace xvert::sim
