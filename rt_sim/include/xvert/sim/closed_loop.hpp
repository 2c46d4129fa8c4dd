// The batch closed loop (SIL, as fast as possible, no DDS): plant, sensors,
// reference and the portable flight controller, stepped at the controller's
// sample time. Used by the benchmark runner, the tests and (later) tuning.
//
// Step k: sample the sensors at x_k (specific force with the input applied
// over the previous step), compute the command from (z_k, y_ref(t_k)), and
// hold it over [t_k, t_k+1) while the plant integrates (zero-order hold).
#pragma once

#include <cstdint>
#include <vector>

#include "xvert/ctrl/flight_controller.hpp"
#include "xvert/sim/command_timeline.hpp"
#include "xvert/sim/delay_model.hpp"
#include "xvert/sim/maneuver.hpp"
#include "xvert/sim/metrics.hpp"
#include "xvert/sim/model.hpp"
#include "xvert/sim/sensors.hpp"
#include "xvert/sim/wind.hpp"

namespace xvert::sim {

struct StepRecord {
  double t_s = 0.0;
  StateVector x = StateVector::Zero();
  ReferenceSample ref;
  SensorReading z;
  ctrl::Estimate est;
  ctrl::Actuators act;
  ctrl::ControlInputs u;
  int contacts = 0;
  double lowest_point_height_m = 0.0;
  // The step whose command the plant held at the end of this step (this
  // step's own without a delay model); -1 before any command arrived.
  std::int64_t applied_seq = -1;
};

struct SilSetup {
  VehicleParams vehicle;
  SensorParams sensors;
  ManeuverParams maneuver;
  ctrl::FlightControllerParams fc;  // its dt_s is the loop period
  std::uint64_t seed = 1;
  bool noise = true;
  double max_substep_s = 0.0025;    // plant RK4 sub-step bound
  bool record = true;               // keep the per-step log
  // The command path's delay, replayed: the command computed at step k
  // reaches the plant at t_k + fc_compute + delay (or never: lost) and is
  // in force from then (apply = kArrival, inside the step) or from the
  // first step at or after then (kNextFrame), until a newer one takes
  // effect (command_timeline.hpp). fc_compute is the flight controller's
  // own step time (a real MCU's, not an infinitely fast one's); delay is
  // the link's. None of both: applied at t_k, as the paper's simulation.
  DelayModel delay;
  std::uint64_t delay_seed = 7;
  DelayModel fc_compute;  // its loss is ignored: a step always ends
  std::uint64_t fc_compute_seed = 11;
  ApplyMode apply = ApplyMode::kArrival;
  // End the run at the first ground contact in flight (tuning: a crashed
  // flight's metrics are not needed, only when it crashed).
  bool stop_on_contact_in_flight = false;
  // The air's motion (wind.hpp); off: still air, the paper's assumption.
  WindParams wind{};
};

struct SilResult {
  std::vector<StepRecord> log;      // empty when !record
  TrackingMetrics metrics;
  bool finite = true;               // the state stayed finite throughout
  bool touched_ground_in_flight = false;  // contact between climb end and landing
  double min_height_in_flight_m = 0.0;    // lowest contact point over that span
  double first_contact_in_flight_s = -1.0;  // when it first touched (-1: never)
  double flight_start_s = 0.0;            // that span: climb end ...
  double flight_end_s = 0.0;              // ... to landing
  int steps = 0;
  int commands_lost = 0;                  // commands the delay model lost
  int commands_stale = 0;                 // arrived after a newer one took effect: never applied
};

// Returns an error string in `error` (and an empty result) when the flight
// controller rejects its parameters.
SilResult RunSil(const SilSetup& setup, const char** error = nullptr);

}  // namespace xvert::sim
