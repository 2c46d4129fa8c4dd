// Google Benchmarks of the simulation core: one model evaluation, one full
// 200 Hz step (RK4 integration + sensors + estimators + controller), and the
// 85 s batch flight of each controller with its real-time factor.
#include <benchmark/benchmark.h>

#include <string>

#include "xvert/sim/experiment.hpp"
#include "xvert/sim/integrator.hpp"

namespace {

namespace sim = xvert::sim;
namespace ctrl = xvert::ctrl;

const sim::LoadedExperiment& Experiment() {
  static const sim::LoadedExperiment e =
      sim::LoadExperiment(sim::DefaultExperimentConfig(std::string(XVERT_SOURCE_DIR)));
  return e;
}

// A state in flight, slightly off hover, so that every term of the model works.
sim::StateVector FlyingState() {
  const auto& e = Experiment();
  sim::StateVector x = sim::HoverState(e.trim.omega0_radps);
  x.segment<3>(sim::StateIndex::kV) << 0.3, 0.4, -0.2;
  x.segment<3>(sim::StateIndex::kW) << 0.05, -0.1, 0.02;
  return x;
}

void BM_ModelDerivative(benchmark::State& state) {
  const auto& e = Experiment();
  const sim::VehicleModel model(e.vehicle);
  const sim::PreparedInput u = model.Prepare({0.05, -0.02, e.trim.tau_t0, e.trim.tau_t0});
  sim::StateVector x = FlyingState();
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    sim::StateVector dx = model.Derivative(x, u);
    benchmark::DoNotOptimize(dx);
  }
}
BENCHMARK(BM_ModelDerivative);

// One control period as the batch loop runs it.
void BM_FullStep(benchmark::State& state) {
  const auto& e = Experiment();
  const auto kind = static_cast<ctrl::ControllerKind>(state.range(0));
  const sim::VehicleModel model(e.vehicle);
  sim::SensorModel sensors(e.sensors, 1);
  ctrl::FlightController fc;
  fc.Configure(sim::MakeFlightControllerParams(e, kind));
  ctrl::Reference ref;
  ref.pd_m = -2.0f;
  const double dt = e.gains.dt_s;
  const sim::StateVector x0 = FlyingState();
  sim::StateVector x = x0;
  sim::PlantInput applied{0.0, 0.0, e.trim.tau_t0, e.trim.tau_t0};
  int k = 0;
  for (auto _ : state) {
    sim::ForceBreakdown fb;
    model.Derivative(x, applied, &fb);
    const sim::SensorReading z = sensors.Sample(x, fb.specific_force_b);
    const ctrl::FlightControllerOutput out = fc.Step(z.ToFloat(), ref);
    applied = {out.actuators.delta_right_rad, out.actuators.delta_left_rad, out.actuators.tau_right,
               out.actuators.tau_left};
    x = sim::Rk4Step(model, x, applied, dt, 2);
    if (++k == 2000) {  // stay near hover for a representative mix
      x = x0;
      k = 0;
    }
    benchmark::DoNotOptimize(x);
  }
  state.SetLabel(ctrl::ToString(kind));
}
BENCHMARK(BM_FullStep)->Arg(0)->Arg(1)->Arg(2);

// The whole 85 s benchmark flight without the per-step log, as tuning runs it.
void BM_BatchFlight(benchmark::State& state) {
  const auto& e = Experiment();
  const auto kind = static_cast<ctrl::ControllerKind>(state.range(0));
  sim::SilSetup s = sim::MakeSilSetup(e, kind, 1);
  s.record = false;
  for (auto _ : state) {
    const sim::SilResult r = sim::RunSil(s);
    benchmark::DoNotOptimize(r.metrics.rms_q_mean);
  }
  // Simulated seconds per wall second: the real-time factor.
  state.counters["x_real_time"] =
      benchmark::Counter(e.maneuver.end_time_s, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(ctrl::ToString(kind));
}
BENCHMARK(BM_BatchFlight)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
