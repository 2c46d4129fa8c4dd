// xvert_trim: hover trim (38)-(40), Omega_max, and the control-effectiveness
// matrix G three ways (the paper's printed (48), formula (47) with our
// parameters, and the model linearised numerically), beside the paper.
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "xvert/sim/config_io.hpp"
#include "xvert/sim/paper_tables.hpp"
#include "xvert/sim/trim.hpp"

namespace sim = xvert::sim;

static void PrintMatrix(const char* title, const Eigen::Matrix3d& g) {
  std::printf("%s\n", title);
  for (int i = 0; i < 3; ++i) std::printf("    [%10.3f %10.3f %10.3f]\n", g(i, 0), g(i, 1), g(i, 2));
}

int main(int argc, char** argv) {
  CLI::App app{"Hover trim and control effectiveness of the X-Vert model, beside the paper's figures"};
  std::string vehicle = std::string(XVERT_SOURCE_DIR) + "/config/xvert.yaml";
  app.add_option("--vehicle", vehicle, "vehicle parameters (Appendix A)");
  CLI11_PARSE(app, argc, argv);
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
