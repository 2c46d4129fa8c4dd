#include "xvert/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "xvert/sim/integrator.hpp"
#include "xvert/sim/trim.hpp"

namespace xvert::sim {

ctrl::Reference SensedStep::ReferenceFloat() const {
  ctrl::Reference out;
  out.u_mps = static_cast<float>(ref.u_mps);
  out.pd_m = static_cast<float>(ref.pd_m);
  out.q = {static_cast<float>(ref.q[0]), static_cast<float>(ref.q[1]), static_cast<float>(ref.q[2]),
           static_cast<float>(ref.q[3])};
  return out;
}

Simulator::Simulator(const SimulatorSetup& s)
    : model_(s.vehicle),
      initial_(RestingOnGround(s.vehicle)),
      sensors_(s.sensors, s.seed, s.noise),
      maneuver_(s.maneuver),
      dt_s_(s.dt_s),
      max_substep_s_(s.max_substep_s),
      substeps_(std::max(1, static_cast<int>(std::ceil(s.dt_s / s.max_substep_s - 1e-9)))),
      n_(static_cast<std::int64_t>(std::floor(s.maneuver.end_time_s / s.dt_s + 1e-9)) + 1),
      rep_n_(std::max<std::int64_t>(1, std::llround(s.maneuver.end_time_s / s.dt_s))),
      repeat_(s.repeat_maneuver),
      x_(initial_),
      prepared_(model_.Prepare(applied_)),
      wind_(s.wind, s.seed) {}

void Simulator::UpdateWind() {
  // The wind of the period that starts now, from the state at its start,
  // held over it (wind.hpp).
  if (!wind_.enabled()) return;
  const Eigen::Vector3d v_ned = BodyToNed(x_.segment<4>(StateIndex::kQ)) * x_.segment<3>(StateIndex::kV);
  wind_ned_ = wind_.Step(time_s(), dt_s_, x_.segment<3>(StateIndex::kP), v_ned).total;
}

const SensedStep& Simulator::Sense() {
  if (repeat_ && k_ > 0 && k_ % rep_n_ == 0) {
    // A new flight: back on the pad (simulator.hpp, repeat_maneuver).
    x_ = initial_;
    applied_ = PlantInput{};
    prepared_ = model_.Prepare(applied_);
  }
  sensed_.k = k_;
  sensed_.t_s = time_s();
  prepared_.wind_ned = wind_ned_;  // with the input, the wind of the previous period
  sensed_dx_ = model_.Derivative(x_, prepared_, &sensed_.forces);
  sensed_dx_valid_ = true;
  sensed_.z = sensors_.Sample(x_, sensed_.forces.specific_force_b);
  // A repetition is rep_n_ steps; its reference time is counted in steps so
  // that every repetition sees the same samples as the first.
  sensed_.ref = maneuver_.At(repeat_ ? static_cast<double>(k_ % rep_n_) * dt_s_ : sensed_.t_s);
  return sensed_;
}

const StateVector* Simulator::SensedDerivativeFor(const PlantInput& u) const {
  // Bit for bit the same input (a -0 is not a 0 here) in the same wind at
  // the same state: Sense()'s derivative is the first RK4 stage's.
  return sensed_dx_valid_ && std::memcmp(&u, &applied_, sizeof(PlantInput)) == 0 &&
                 std::memcmp(wind_ned_.data(), prepared_.wind_ned.data(), 3 * sizeof(double)) == 0
             ? &sensed_dx_
             : nullptr;
}

void Simulator::Apply(const PlantInput& u) {
  UpdateWind();
  const StateVector* k1 = SensedDerivativeFor(u);
  if (!k1) prepared_ = model_.Prepare(u);
  applied_ = u;
  prepared_.wind_ned = wind_ned_;
  x_ = Rk4Step(model_, x_, prepared_, dt_s_, substeps_, k1);
  sensed_dx_valid_ = false;
  ++k_;
}

void Simulator::ApplyPieces(const InputPiece* pieces, std::size_t n) {
  if (n == 1) {
    Apply(pieces[0].u);
    return;
  }
  UpdateWind();
  for (std::size_t i = 0; i < n; ++i) {
    const double len = (i + 1 < n ? pieces[i + 1].begin_s : dt_s_) - pieces[i].begin_s;
    const int sub = std::max(1, static_cast<int>(std::ceil(len / max_substep_s_ - 1e-9)));
    const StateVector* k1 = i == 0 ? SensedDerivativeFor(pieces[0].u) : nullptr;
    if (!k1) prepared_ = model_.Prepare(pieces[i].u);
    prepared_.wind_ned = wind_ned_;
    x_ = Rk4Step(model_, x_, prepared_, len, sub, k1);
  }
  sensed_dx_valid_ = false;
  applied_ = pieces[n - 1].u;
  ++k_;
}

}  // namespace xvert::sim
