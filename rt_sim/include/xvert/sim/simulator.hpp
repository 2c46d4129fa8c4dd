// The simulated side of one control period, without clocks or threads: the
// plant, its sensors and the reference generator, stepped by whoever owns
// the loop (the batch runner, or the real-time node).
//
//   Sense()   samples z_k at x_k (specific force with the input held over
//             the previous period) and y_ref(t_k)
//   Apply(u)  integrates x_k -> x_k+1 with u held (zero-order hold)
//   ApplyPieces(p, n)
//             the same with the input piecewise constant over the period
//             (commands taking effect at their arrival: command_timeline.hpp)
//
// Construction allocates; Sense() and Apply() do not (real-time safe).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "xvert/ctrl/types.hpp"
#include "xvert/sim/maneuver.hpp"
#include "xvert/sim/model.hpp"
#include "xvert/sim/sensors.hpp"
#include "xvert/sim/wind.hpp"

namespace xvert::sim {

// The loop period as a double, from a float sample time: rounded to the
// nanosecond, so that 0.005f gives 0.005 and step k is stamped k * 0.005
// exactly enough for the metric windows and the reference's stage edges.
inline double PeriodFromFloat(float dt_s) { return std::round(static_cast<double>(dt_s) * 1e9) * 1e-9; }

struct SimulatorSetup {
  VehicleParams vehicle;
  SensorParams sensors;
  ManeuverParams maneuver;
  double dt_s = 0.005;            // control period
  std::uint64_t seed = 1;
  bool noise = true;
  double max_substep_s = 0.0025;  // plant RK4 sub-step bound
  // Soak runs: the reference starts the maneuver again every end_time_s
  // (t_ref = t mod end_time_s), so that hours are flown as back-to-back
  // repetitions of it. Each repetition is a new flight: the plant is put
  // back where the first one started, resting on its tail at the origin
  // with the same heading (as an operator puts the vehicle back on its pad
  // between flights), and the flight controller is re-armed (the node gives
  // each repetition a new run id). Otherwise the heading the estimator
  // cannot observe (no magnetometer) drifts from one flight to the next and
  // so does the tracking. The sensors' noise carries on: every flight has
  // its own.
  bool repeat_maneuver = false;
  // The air's motion (wind.hpp): off by default, still air as in the paper.
  // Its turbulence seed is mixed with `seed`. Held over each period.
  WindParams wind{};
};

// What one Sense() produced.
struct SensedStep {
  std::int64_t k = 0;
  double t_s = 0.0;
  SensorReading z;
  ReferenceSample ref;
  ForceBreakdown forces;  // at x_k with the held input

  ctrl::Reference ReferenceFloat() const;
};

// The input from begin_s (seconds after the period's start) to the next
// piece's begin_s, or to the period's end.
struct InputPiece {
  double begin_s = 0.0;
  PlantInput u{};
};

class Simulator {
 public:
  explicit Simulator(const SimulatorSetup& s);

  const SensedStep& Sense();
  void Apply(const PlantInput& u);
  // pieces[0].begin_s is 0 and begin_s increases. Each piece is integrated
  // in RK4 sub-steps of at most max_substep_s; one piece is exactly Apply().
  void ApplyPieces(const InputPiece* pieces, std::size_t n);

  std::int64_t step() const { return k_; }
  double time_s() const { return static_cast<double>(k_) * dt_s_; }
  // Number of steps of the maneuver, t = 0 .. end_time_s inclusive.
  std::int64_t total_steps() const { return n_; }
  // Steps per repetition when the maneuver repeats (end_time_s / dt_s).
  std::int64_t repetition_steps() const { return rep_n_; }
  bool repeats() const { return repeat_; }
  // The repetition that step k belongs to (0 when the maneuver does not repeat).
  std::int64_t repetition() const { return repeat_ ? k_ / rep_n_ : 0; }
  double dt_s() const { return dt_s_; }
  const StateVector& state() const { return x_; }
  const PlantInput& applied() const { return applied_; }
  const Maneuver& maneuver() const { return maneuver_; }
  const VehicleModel& model() const { return model_; }
  // The wind held over the last period integrated (zero in still air).
  const WindSample& wind() const { return wind_.last(); }

 private:
  VehicleModel model_;
  StateVector initial_;
  SensorModel sensors_;
  Maneuver maneuver_;
  double dt_s_;
  double max_substep_s_;
  int substeps_;
  std::int64_t n_;
  std::int64_t rep_n_;
  bool repeat_;
  const StateVector* SensedDerivativeFor(const PlantInput& u) const;

  std::int64_t k_ = 0;
  StateVector x_;
  PlantInput applied_{};
  PreparedInput prepared_;  // applied_ clamped, with its elevon terms (Sense's input)
  // The derivative Sense() evaluated at x_ with prepared_, while x_ has not
  // moved since: the first RK4 stage of a period that begins with the same
  // input (under arrival, every period whose command arrives inside it).
  StateVector sensed_dx_ = StateVector::Zero();
  bool sensed_dx_valid_ = false;
  SensedStep sensed_;
  WindModel wind_;
  Eigen::Vector3d wind_ned_ = Eigen::Vector3d::Zero();  // held over the current period
  void UpdateWind();
};

}  // namespace xvert::sim
