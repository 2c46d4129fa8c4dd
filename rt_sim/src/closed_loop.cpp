#include "xvert/sim/closed_loop.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <random>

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
  SimulatorSetup plant{s.vehicle, s.sensors, s.maneuver, PeriodFromFloat(s.fc.dt_s), s.seed, s.noise, s.max_substep_s};
  plant.wind = s.wind;
  Simulator sim(plant);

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
  struct Command {
    ctrl::Actuators act;
    ctrl::ControlInputs u;
  };
  using Timeline = CommandTimeline<Command, 1024>;
  auto timeline = std::make_unique<Timeline>(s.apply);
  std::vector<Timeline::Segment> segments(Timeline::kMaxSegments);
  std::array<InputPiece, 8> pieces_small;
  std::vector<InputPiece> pieces_large;
  const bool delayed = s.delay.enabled();
  const bool computing = s.fc_compute.enabled();
  std::mt19937_64 delay_rng(s.delay_seed);
  std::mt19937_64 compute_rng(s.fc_compute_seed);
  const double dt = sim.dt_s();

  for (size_t k = 0; k < n; ++k) {
    const SensedStep& st = sim.Sense();
    // As the real FC starts: at hover attitude, its altitude from its first
    // sonar reading (as the emulator and the firmware do).
    if (k == 0) fc.Reset({0.70710678f, 0.0f, 0.70710678f, 0.0f}, static_cast<float>(st.z.sonar_m));
    const ctrl::FlightControllerOutput out = fc.Step(st.z.ToFloat(), st.ReferenceFloat());
    const StateVector& x = sim.state();

    double arrive_s = st.t_s;
    bool lost = false;
    if (computing) arrive_s += s.fc_compute.Draw(compute_rng).delay_s;
    if (delayed) {
      const DelayModel::Sample d = s.delay.Draw(delay_rng);
      lost = d.lost;
      arrive_s += d.delay_s;
    }
    if (lost) {
      ++res.commands_lost;
    } else if (!timeline->Add(static_cast<std::int64_t>(k), st.t_s, arrive_s, {out.actuators, out.u})) {
      ++res.commands_lost;  // more than 1024 in flight: a delay of over 5 s at 200 Hz
    }
    const std::size_t nseg = timeline->Period(st.t_s, dt, segments.data());
    InputPiece* pieces = pieces_small.data();
    if (nseg > pieces_small.size()) {
      pieces_large.resize(nseg);
      pieces = pieces_large.data();
    }
    for (std::size_t i = 0; i < nseg; ++i) {
      const ctrl::Actuators& a = segments[i].payload.act;
      // Before any command arrives the motors are off and the elevons centred.
      pieces[i].begin_s = segments[i].begin_s;
      pieces[i].u = segments[i].has_command
                        ? PlantInput{a.delta_right_rad, a.delta_left_rad, a.tau_right, a.tau_left}
                        : PlantInput{};
    }
    const Timeline::Segment& last = segments[nseg - 1];
    const ctrl::Actuators applied_act = last.has_command ? last.payload.act : ctrl::Actuators{};
    const ctrl::ControlInputs applied_u = last.has_command ? last.payload.u : ctrl::ControlInputs{};
    const std::int64_t applied_seq = last.has_command ? last.seq : -1;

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

    sim.ApplyPieces(pieces, nseg);
    ++res.steps;
    if (!sim.state().allFinite()) {
      res.finite = false;
      break;
    }
  }
  res.commands_stale = static_cast<int>(timeline->stale());
  res.metrics = ComputeMetrics(t_log, q_log, qref_log, u_log, s.maneuver.metric_start_s, s.maneuver.metric_end_s);
  return res;
}

}  // namespace xvert::sim
