// xvert_batch: flies the benchmark maneuver (4.2) in SIL with BNC, NDI and
// INDI (200 Hz, sensor noise on, seeded), prints Table 1 with our numbers
// beside the paper's, writes each run's time series to CSV and draws the
// equivalents of Figures 9 and 10.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "xvert/sim/experiment.hpp"
#include "xvert/sim/paper_tables.hpp"

namespace {

using xvert::ctrl::ControllerKind;
namespace sim = xvert::sim;


void PrintRow(const char* label, const std::array<double, 3>& rms, double rms_mean, const std::array<double, 3>& mu,
              double mu_mean) {
  std::printf("  %-11s %8.4f %8.4f %8.4f %8.4f   %8.4f %8.4f %8.4f %8.4f\n", label, rms[0], rms[1], rms[2], rms_mean,
              mu[0], mu[1], mu[2], mu_mean);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Fly the benchmark maneuver in SIL with BNC, NDI and INDI and compare with the paper's Table 1"};
  const std::string root = XVERT_SOURCE_DIR;
  sim::ExperimentConfig cfg = sim::DefaultExperimentConfig(root);
  std::string out_dir = root + "/out/batch";
  std::vector<std::string> controllers{"BNC", "NDI", "INDI"};
  std::uint64_t seed = 1;
  int seeds = 1;
  bool no_plots = false, no_noise = false;
  double delay_ms = 0.0, delay_loss = 0.0;
  app.add_option("--vehicle", cfg.vehicle_path, "vehicle and sensor parameters (Appendix A)");
  app.add_option("--gains", cfg.gains_path, "gain preset (config/gains/*.yaml)");
  app.add_option("--maneuver", cfg.maneuver_path, "maneuver timing (config/maneuver_*.yaml)");
  app.add_option("--controllers", controllers, "controllers to fly")->delimiter(',');
  app.add_option("--seed", seed, "first noise seed");
  app.add_option("--seeds", seeds, "number of seeds to average (seed, seed+1, ...)")->check(CLI::Range(1, 1000));
  app.add_option("--out", out_dir, "output folder for CSV and PNG files");
  app.add_flag("--no-plots", no_plots, "do not draw the figures");
  app.add_flag("--no-noise", no_noise, "noise-free sensors");
  app.add_option("--delay-ms", delay_ms, "replay a constant command delay (the command of step k applied from t_k + delay)")
      ->check(CLI::Range(0.0, 1000.0));
  app.add_option("--delay-loss", delay_loss, "fraction of commands lost on the way")->check(CLI::Range(0.0, 0.99));
  CLI11_PARSE(app, argc, argv);

  sim::LoadedExperiment e;
  try {
    e = sim::LoadExperiment(cfg);
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "xvert_batch: %s\n", ex.what());
    return 2;
  }
  const sim::DelayModel delay = delay_ms > 0.0 || delay_loss > 0.0
                                    ? sim::DelayModel::Constant(delay_ms * 1e-3, delay_loss)
                                    : sim::DelayModel::None();
  std::vector<ControllerKind> kinds;
  for (const auto& c : controllers) {
    ControllerKind k;
    if (!xvert::ctrl::ParseControllerKind(c.c_str(), &k)) {
      std::fprintf(stderr, "xvert_batch: --controllers: unknown controller '%s' (BNC, NDI, INDI)\n", c.c_str());
      return 2;
    }
    kinds.push_back(k);
  }
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "xvert_batch: --out '%s': %s\n", out_dir.c_str(), ec.message().c_str());
    return 2;
  }

  std::printf("xvert_batch: SIL, maneuver '%s' (%.0f s), gains '%s' (Ts = %.3f s), noise %s, seed %llu%s, config %s\n",
              e.maneuver.name.c_str(), e.maneuver.end_time_s, e.gains.name.c_str(), double(e.gains.dt_s),
              no_noise ? "off" : "on", static_cast<unsigned long long>(seed),
              seeds > 1 ? (" (+" + std::to_string(seeds - 1) + " more, averaged)").c_str() : "", e.config_hash.c_str());
  if (delay.enabled()) std::printf("command path: %s (replayed in the closed loop)\n", delay.Describe().c_str());
  std::printf("trim: Omega_0 %.3f rad/s (paper %.3f), tau_t0 %.4f (paper %.3f), Omega_max %.3f rad/s (paper %.3f)\n",
              e.trim.omega0_radps, sim::paper::kOmega0, e.trim.tau_t0, sim::paper::kTauT0, e.trim.omega_max_radps,
              sim::paper::kOmegaMax);

  struct Outcome {
    ControllerKind kind;
    sim::TrackingMetrics m;
    bool flew;
    double min_h;
    double factor;
  };
  std::vector<Outcome> outcomes;
  std::vector<std::string> csvs;
  for (ControllerKind k : kinds) {
    sim::TrackingMetrics sum{};
    bool flew = true;
    double min_h = 1e300;
    for (int i = 0; i < seeds; ++i) {
      sim::SilSetup s = sim::MakeSilSetup(e, k, seed + static_cast<std::uint64_t>(i));
      s.noise = !no_noise;
      s.record = i == 0;
      s.delay = delay;
      const sim::SilResult r = sim::RunSil(s);
      flew = flew && r.finite && !r.touched_ground_in_flight;
      min_h = std::min(min_h, r.min_height_in_flight_m);
      for (int c = 0; c < 3; ++c) {
        sum.rms_q[static_cast<size_t>(c)] += r.metrics.rms_q[static_cast<size_t>(c)] / seeds;
        sum.mu[static_cast<size_t>(c)] += r.metrics.mu[static_cast<size_t>(c)] / seeds;
      }
      sum.rms_q_mean += r.metrics.rms_q_mean / seeds;
      sum.mu_mean += r.metrics.mu_mean / seeds;
      if (i == 0) {
        const std::string path = out_dir + "/sil_" + xvert::ctrl::ToString(k) + ".csv";
        sim::WriteRunCsv(path, r, k);
        csvs.push_back(path);
      }
    }
    // Speed: the same flight without the per-step log, as tuning runs it;
    // best of three to keep other processes' noise out of the figure.
    double best = 1e300;
    for (int i = 0; i < 3; ++i) {
      sim::SilSetup s = sim::MakeSilSetup(e, k, seed);
      s.noise = !no_noise;
      s.record = false;
      s.delay = delay;
      const auto t0 = std::chrono::steady_clock::now();
      const sim::SilResult r = sim::RunSil(s);
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      if (r.steps == 0) break;
    }
    outcomes.push_back({k, sum, flew, min_h, e.maneuver.end_time_s / best});
  }

  // The paper's table for this gain preset: simulation (Table 1), HITL
  // (Table 2) or experimental flight (Tables 3 and 4).
  const auto* table = &sim::paper::kTable1;
  const char* table_name = "Table 1 (simulation)";
  if (e.gains.name == "hitl") {
    table = &sim::paper::kTable2;
    table_name = "Table 2 (HITL)";
  } else if (e.gains.name == "exp") {
    table = &sim::paper::kTables34;
    table_name = "Tables 3 and 4 (experimental flight)";
  }
  std::printf("\nSIL, %s maneuver, metrics over %.0f s <= t <= %.0f s: ours beside the paper's %s.\n",
              e.maneuver.name.c_str(), e.maneuver.metric_start_s, e.maneuver.metric_end_s, table_name);
  std::printf("  %-11s %8s %8s %8s %8s   %8s %8s %8s %8s\n", "Cont.", "RMS_q1", "RMS_q2", "RMS_q3", "RMS_q", "mu_da",
              "mu_de", "mu_tr", "mu_u");
  for (const Outcome& o : outcomes) {
    const std::string name = xvert::ctrl::ToString(o.kind);
    PrintRow((name + " ours").c_str(), o.m.rms_q, o.m.rms_q_mean, o.m.mu, o.m.mu_mean);
    for (const auto& row : *table) {
      if (name == row.controller) PrintRow((name + " paper").c_str(), row.rms_q, row.rms_q_mean, row.mu, row.mu_mean);
    }
  }
  std::printf("\n");
  bool all_ok = true;
  for (const Outcome& o : outcomes) {
    std::printf("%-4s flew the whole maneuver without touching the ground: %s (lowest point in flight %.2f m); "
                "%.0f x faster than real time\n",
                xvert::ctrl::ToString(o.kind), o.flew ? "yes" : "NO", o.min_h, o.factor);
    all_ok = all_ok && o.flew;
  }
  const Outcome* indi = nullptr;
  for (const Outcome& o : outcomes)
    if (o.kind == ControllerKind::kIndi) indi = &o;
  if (indi) {
    const double paper_indi = (*table)[2].mu_mean;
    for (const Outcome& o : outcomes) {
      if (o.kind == ControllerKind::kIndi) continue;
      const double paper_other = (*table)[o.kind == ControllerKind::kBnc ? 0 : 1].mu_mean;
      std::printf("INDI mean mu / %s mean mu = %.3f (paper %.3f)\n", xvert::ctrl::ToString(o.kind),
                  indi->m.mu_mean / o.m.mu_mean, paper_indi / paper_other);
    }
  }
  for (const auto& p : csvs) std::printf("wrote %s\n", p.c_str());

  if (!no_plots && !csvs.empty()) {
    std::string cmd = "/usr/bin/python3 '" + root + "/scripts/plot_batch.py' --out '" + out_dir + "'";
    for (const auto& p : csvs) cmd += " '" + p + "'";
    std::fflush(stdout);
    const int rc = std::system(cmd.c_str());
    if (rc != 0) std::fprintf(stderr, "xvert_batch: plotting failed (exit %d); the CSV files are complete\n", rc);
  }
  return all_ok ? 0 : 1;
}
