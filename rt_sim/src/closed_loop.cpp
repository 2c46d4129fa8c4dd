#include "xvert/sim/closed_loop.hpp"

#include <algorithm>
#include <cmath>

#include "xvert/sim/simulator.hpp"

namespace xvert::sim {

SilResult RunSil(const SilSetup& s, const char** error) {
  SilResult res;
  ctrl::FlightController fc;
  if (const char* e = fc.Configure(s.fc)) {
    if (error) *error = e;
    res.finite = false;
    return res;
  }
  Simulator sim({s.vehicle, s.sensors, s.maneuver, PeriodFromFloat(s.fc.dt_s), s.seed, s.noise, s.max_substep_s});
  fc.Reset({0.70710678f, 0.0f, 0.70710678f, 0.0f}, static_cast<float>(sim.InitialSonarRange()));

  const auto n = static_cast<size_t>(sim.total_steps());
  std::vector<double> t_log;
  std::vector<std::array<double, 4>> q_log, qref_log;
  std::vector<std::array<double, 3>> u_log;
  t_log.reserve(n);
  q_log.reserve(n);
  qref_log.reserve(n);
  u_log.reserve(n);
  if (s.record) res.log.reserve(n);

  const double flight_from = sim.maneuver().ClimbEndTime();
  const double flight_to = s.maneuver.landing_time_s;
  res.min_height_in_flight_m = 1e300;
  for (size_t k = 0; k < n; ++k) {
    const SensedStep& st = sim.Sense();
    const ctrl::FlightControllerOutput out = fc.Step(st.z.ToFloat(), st.ReferenceFloat());
    const StateVector& x = sim.state();

    if (st.t_s >= flight_from && st.t_s <= flight_to) {
      res.min_height_in_flight_m = std::min(res.min_height_in_flight_m, st.forces.lowest_point_height_m);
      if (st.forces.contacts > 0) res.touched_ground_in_flight = true;
    }
    const Quat q = x.segment<4>(StateIndex::kQ);
    t_log.push_back(st.t_s);
    q_log.push_back({q[0], q[1], q[2], q[3]});
    qref_log.push_back({st.ref.q[0], st.ref.q[1], st.ref.q[2], st.ref.q[3]});
    u_log.push_back({out.u.delta_a_rad, out.u.delta_e_rad, out.u.tau_r});
    if (s.record) {
      StepRecord r;
      r.t_s = st.t_s;
      r.x = x;
      r.ref = st.ref;
      r.z = st.z;
      r.est = out.estimate;
      r.act = out.actuators;
      r.u = out.u;
      r.contacts = st.forces.contacts;
      r.lowest_point_height_m = st.forces.lowest_point_height_m;
      res.log.push_back(r);
    }

    sim.Apply({out.actuators.delta_right_rad, out.actuators.delta_left_rad, out.actuators.tau_right,
               out.actuators.tau_left});
    ++res.steps;
    if (!sim.state().allFinite()) {
      res.finite = false;
      break;
    }
  }
  res.metrics = ComputeMetrics(t_log, q_log, qref_log, u_log, s.maneuver.metric_start_s, s.maneuver.metric_end_s);
  return res;
}

}  // namespace xvert::sim
