#include "xvert/sim/closed_loop.hpp"

#include <algorithm>
#include <cmath>

#include "xvert/sim/simulator.hpp"

#include <random>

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
  res.flight_start_s = flight_from;
  res.flight_end_s = flight_to;

  // The command path: commands in flight, by arrival time (delay replay).
  struct InFlight {
    std::int64_t k;
    double arrive_s;
    ctrl::Actuators act;
    ctrl::ControlInputs u;
  };
  const bool delayed = s.delay.enabled();
  std::vector<InFlight> in_flight;
  in_flight.reserve(64);
  std::mt19937_64 delay_rng(s.delay_seed);
  std::int64_t applied_seq = -1;
  ctrl::Actuators applied_act{};
  ctrl::ControlInputs applied_u{};

  for (size_t k = 0; k < n; ++k) {
    const SensedStep& st = sim.Sense();
    const ctrl::FlightControllerOutput out = fc.Step(st.z.ToFloat(), st.ReferenceFloat());
    const StateVector& x = sim.state();

    if (!delayed) {
      applied_seq = static_cast<std::int64_t>(k);
      applied_act = out.actuators;
      applied_u = out.u;
    } else {
      const DelayModel::Sample d = s.delay.Draw(delay_rng);
      if (d.lost) {
        ++res.commands_lost;
      } else {
        in_flight.push_back({static_cast<std::int64_t>(k), st.t_s + d.delay_s, out.actuators, out.u});
      }
      // Everything arrived by now; the newest of it is applied (an older
      // command arriving late never replaces a newer one).
      for (size_t i = 0; i < in_flight.size();) {
        if (in_flight[i].arrive_s <= st.t_s + 1e-12) {
          if (in_flight[i].k > applied_seq) {
            applied_seq = in_flight[i].k;
            applied_act = in_flight[i].act;
            applied_u = in_flight[i].u;
          }
          in_flight[i] = in_flight.back();
          in_flight.pop_back();
        } else {
          ++i;
        }
      }
    }

    if (st.t_s >= flight_from && st.t_s <= flight_to) {
      res.min_height_in_flight_m = std::min(res.min_height_in_flight_m, st.forces.lowest_point_height_m);
      if (st.forces.contacts > 0 && !res.touched_ground_in_flight) {
        res.touched_ground_in_flight = true;
        res.first_contact_in_flight_s = st.t_s;
        if (s.stop_on_contact_in_flight) break;
      }
    }
    const Quat q = x.segment<4>(StateIndex::kQ);
    t_log.push_back(st.t_s);
    q_log.push_back({q[0], q[1], q[2], q[3]});
    qref_log.push_back({st.ref.q[0], st.ref.q[1], st.ref.q[2], st.ref.q[3]});
    u_log.push_back({applied_u.delta_a_rad, applied_u.delta_e_rad, applied_u.tau_r});
    if (s.record) {
      StepRecord r;
      r.t_s = st.t_s;
      r.x = x;
      r.ref = st.ref;
      r.z = st.z;
      r.est = out.estimate;
      r.act = applied_act;
      r.u = applied_u;
      r.contacts = st.forces.contacts;
      r.lowest_point_height_m = st.forces.lowest_point_height_m;
      r.applied_seq = applied_seq;
      res.log.push_back(r);
    }

    // Before any command arrives the motors are off and the elevons centred.
    sim.Apply({applied_act.delta_right_rad, applied_act.delta_left_rad, applied_act.tau_right,
               applied_act.tau_left});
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
