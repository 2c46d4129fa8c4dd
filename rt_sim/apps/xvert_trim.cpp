// xvert_trim: hover trim (38)-(40), Omega_max, and the control-effectiveness
// matrix G three ways (the paper's printed (48), formula (47) with our
// parameters, and the model linearised numerically), beside the paper.
// With --dispersions: the hover throttle tau_t,0 of each dispersed airframe
// of (file, seed, index), as xvert_batch and xvert_hil_tune draw them, and
// how many cannot hover at all (tau_t,0 > 1: the thrust at full throttle is
// below the weight) or only with little to spare.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "xvert/sim/config_io.hpp"
#include "xvert/sim/dispersion.hpp"
#include "xvert/sim/dispersion_io.hpp"
#include "xvert/sim/experiment.hpp"
#include "xvert/sim/paper_tables.hpp"
#include "xvert/sim/trim.hpp"

namespace sim = xvert::sim;

static void PrintMatrix(const char* title, const Eigen::Matrix3d& g) {
  std::printf("%s\n", title);
  for (int i = 0; i < 3; ++i) std::printf("    [%10.3f %10.3f %10.3f]\n", g(i, 0), g(i, 1), g(i, 2));
}

// The hover throttle of n dispersed airframes (the file comment).
static int PrintDispersedTrims(const std::string& vehicle, const std::string& dispersions, int n,
                               std::uint64_t seed) {
  sim::ExperimentConfig c = sim::DefaultExperimentConfig(XVERT_SOURCE_DIR);
  c.vehicle_path = vehicle;
  std::vector<double> tau;
  int cannot = 0, little = 0;
  try {
    const sim::LoadedExperiment e = sim::LoadExperiment(c);
    const sim::DispersionSet set = sim::LoadDispersions(dispersions, e.vehicle, e.sensors, e.wind);
    std::printf("Hover throttle of %d dispersed airframes (%s, seed %llu); nominal tau_t0 %.4f\n", n,
                dispersions.c_str(), static_cast<unsigned long long>(seed), e.trim.tau_t0);
    std::printf("  %6s %10s %14s\n", "sample", "tau_t0", "Omega_0/max");
    for (const sim::PlantSample& s : sim::DrawPlants(set, e.vehicle, e.sensors, seed, n, e.wind)) {
      const sim::HoverTrim t = sim::DispersedHoverTrim(set, s, e.vehicle, e.sensors, e.wind);
      tau.push_back(t.tau_t0);
      cannot += t.tau_t0 > 1.0;
      little += t.tau_t0 > 0.9;
      if (t.tau_t0 > 0.9)
        std::printf("  %6d %10.4f %14.4f%s\n", s.index, t.tau_t0, t.omega0_radps / t.omega_max_radps,
                    t.tau_t0 > 1.0 ? "  cannot hover" : "");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "xvert_trim: %s\n", e.what());
    return 2;
  }
  std::sort(tau.begin(), tau.end());
  const auto q = [&](double p) { return tau[std::min(tau.size() - 1, static_cast<std::size_t>(p * double(tau.size())))]; };
  std::printf("  (only the airframes above 0.9 are listed)\n");
  std::printf("tau_t0: min %.4f  p50 %.4f  p95 %.4f  max %.4f\n", tau.front(), q(0.5), q(0.95), tau.back());
  std::printf("cannot hover (tau_t0 > 1): %d of %d (%.1f %%); tau_t0 > 0.9: %d (%.1f %%)\n", cannot, n,
              100.0 * cannot / n, little, 100.0 * little / n);
  return 0;
}

int main(int argc, char** argv) {
  CLI::App app{"Hover trim and control effectiveness of the X-Vert model, beside the paper's figures"};
  std::string vehicle = std::string(XVERT_SOURCE_DIR) + "/config/xvert.yaml";
  std::string dispersions;
  int samples = 200;
  std::uint64_t dispersion_seed = 1;
  app.add_option("--vehicle", vehicle, "vehicle parameters (Appendix A)");
  app.add_option("--dispersions", dispersions, "the hover throttle of each dispersed airframe of this file instead");
  app.add_option("--samples", samples, "with --dispersions: airframes")->check(CLI::Range(1, 1000000));
  app.add_option("--dispersion-seed", dispersion_seed, "with --dispersions: the campaign's seed");
  CLI11_PARSE(app, argc, argv);
  if (!dispersions.empty()) return PrintDispersedTrims(vehicle, dispersions, samples, dispersion_seed);
  sim::VehicleParams p;
  try {
    p = sim::LoadVehicle(vehicle);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "xvert_trim: %s\n", e.what());
    return 2;
  }
  const sim::VehicleModel model(p);
  const sim::HoverTrim t = sim::SolveHoverTrim(model);
  auto pct = [](double ours, double paper) { return 100.0 * (ours - paper) / paper; };
  std::printf("Hover trim (38)-(40) and Omega_max (3.3), induced velocity from (14) with the %s thrust\n",
              p.induced_velocity_thrust == sim::InducedVelocityThrust::kTotal ? "total" : "per-rotor");
  std::printf("  %-28s %12s %12s %9s\n", "", "ours", "paper", "diff");
  std::printf("  %-28s %12.3f %12.3f %8.3f%%\n", "Omega_0 [rad/s]", t.omega0_radps, sim::paper::kOmega0,
              pct(t.omega0_radps, sim::paper::kOmega0));
  std::printf("  %-28s %12.4f %12.3f %8.3f%%\n", "tau_t0 [-]", t.tau_t0, sim::paper::kTauT0,
              pct(t.tau_t0, sim::paper::kTauT0));
  std::printf("  %-28s %12.3f %12.3f %8.3f%%\n", "Omega_max [rad/s]", t.omega_max_radps, sim::paper::kOmegaMax,
              pct(t.omega_max_radps, sim::paper::kOmegaMax));
  std::printf("  %-28s %12.4f\n", "thrust per rotor [N]", t.thrust_per_rotor_n);
  std::printf("  %-28s %12.4f\n", "slipstream drag per side [N]", t.drag_per_side_n);
  std::printf("  %-28s %12.3f\n", "V_ind,0 [m/s]", t.v_ind0_mps);
  std::printf("  %-28s %12.3f\n", "V_slip,0 [m/s]", t.v_slip0_mps);
  std::printf("  %-28s %12.4f\n", "r_slip,0 [m]", t.r_slip0_m);
  std::printf("  %-28s %12.6f\n", "BNC c_x (53) [m^2]", t.bnc_cx_m2);
  std::printf("  %-28s %12.6f\n", "BNC c_y (53) [m^2]", t.bnc_cy_m2);
  const Eigen::Vector3d gp = sim::PaperGDiagonal();
  std::printf("\nControl effectiveness G, d(wdot)/d[delta_a, delta_e, tau_r] [rad/s^2 per rad or per unit]\n");
  std::printf("  %-34s %10s %10s %10s\n", "", "G11", "G22", "G33");
  std::printf("  %-34s %10.3f %10.3f %10.3f\n", "paper (48), used by NDI and INDI", gp.x(), gp.y(), gp.z());
  std::printf("  %-34s %10.3f %10.3f %10.3f\n", "(47) with our parameters", t.g_formula47(0, 0), t.g_formula47(1, 1),
              t.g_formula47(2, 2));
  std::printf("  %-34s %10.3f %10.3f %10.3f\n", "model linearised at hover", t.g_numeric(0, 0), t.g_numeric(1, 1),
              t.g_numeric(2, 2));
  PrintMatrix("  full G, model linearised at hover:", t.g_numeric);
  PrintMatrix("  full G, (47) with our parameters:", t.g_formula47);
  return 0;
}
