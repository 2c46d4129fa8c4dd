// xvert_batch: flies the benchmark maneuver (4.2) in SIL with BNC, NDI and
// INDI (200 Hz, sensor noise on, seeded), prints Table 1 with our numbers
// beside the paper's, writes each run's time series to CSV and draws the
// equivalents of Figures 9 and 10.
//
// With a command path (--delay-ms, --delay, --fc-compute) it replays that
// delay in the closed loop; --sweep-delay-ms A:B:STEP flies every constant
// delay from A to B and writes the metrics against the delay as a CSV.
// --fc-vehicle gives the flight controller a model of another vehicle than
// the plant; --dispersions FILE --samples N flies a Monte Carlo campaign of
// dispersed plants and --sweep-fc-scale PARAM:LO:HI:N the FC's model scaled
// against the plant's (batch_campaign.hpp).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <atomic>
#include <filesystem>
#include <future>
#include <thread>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "batch_campaign.hpp"
#include "batch_flight.hpp"
#include "plot_script.hpp"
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

struct Mean {
  sim::TrackingMetrics m{};
  bool flew = true;
  double min_h = 1e300;
  int lost = 0;
};

// The mean metrics of `seeds` flights from `seed` on, each with the command
// path of `path`; the first flight's log into *first when given.
Mean Fly(const sim::LoadedExperiment& e, ControllerKind k, std::uint64_t seed, int seeds, const sim::SilSetup& path,
         bool noise, sim::SilResult* first = nullptr) {
  Mean out;
  for (int i = 0; i < seeds; ++i) {
    sim::SilSetup s = sim::MakeSilSetup(e, k, seed + static_cast<std::uint64_t>(i));
    xvert::batch::ApplyBatchSettings(path, noise, &s);
    s.record = first != nullptr && i == 0;
    sim::SilResult r = sim::RunSil(s);
    out.flew = out.flew && r.finite && !r.touched_ground_in_flight;
    out.min_h = std::min(out.min_h, r.min_height_in_flight_m);
    out.lost += r.commands_lost;
    for (int c = 0; c < 3; ++c) {
      out.m.rms_q[static_cast<size_t>(c)] += r.metrics.rms_q[static_cast<size_t>(c)] / seeds;
      out.m.mu[static_cast<size_t>(c)] += r.metrics.mu[static_cast<size_t>(c)] / seeds;
    }
    out.m.rms_q_mean += r.metrics.rms_q_mean / seeds;
    out.m.mu_mean += r.metrics.mu_mean / seeds;
    if (first != nullptr && i == 0) *first = std::move(r);
  }
  return out;
}

// "A:B:STEP" in ms -> the delays A, A + STEP, ... <= B (+ a rounding margin).
bool ParseSweep(const std::string& spec, std::vector<double>* out_ms) {
  double a = 0.0, b = 0.0, step = 0.0;
  char tail = 0;
  if (std::sscanf(spec.c_str(), "%lf:%lf:%lf%c", &a, &b, &step, &tail) != 3) return false;
  if (!(a >= 0.0) || !(b >= a) || !(step > 0.0) || (b - a) / step > 100000) return false;
  for (long i = 0;; ++i) {
    const double d = a + static_cast<double>(i) * step;
    if (d > b + 1e-9 * step) break;
    out_ms->push_back(d);
  }
  return true;
}

// The command line, as given.
struct Args {
  explicit Args(const std::string& root_dir)
      : root(root_dir), cfg(sim::DefaultExperimentConfig(root_dir)), out_dir(root_dir + "/out/batch") {}
  std::string root;
  sim::ExperimentConfig cfg;
  std::string out_dir;
  std::vector<std::string> controllers{"BNC", "NDI", "INDI"};
  std::uint64_t seed = 1;
  int seeds = 1;
  bool no_plots = false, no_noise = false, exact = false;
  double delay_ms = 0.0, delay_loss = 0.0;
  std::string delay_spec, compute_spec, apply_name = "arrival", sweep_spec;
  xvert::batch::CampaignOptions mc;
};

// The flights: the experiment's files, the controllers, seeds and outputs.
void DeclareFlights(CLI::App& app, Args* a) {
  app.add_option("--vehicle", a->cfg.vehicle_path, "the plant: vehicle and sensor parameters (Appendix A)");
  app.add_option("--fc-vehicle", a->cfg.fc_vehicle_path,
                 "the vehicle as the flight controller knows it: its model (default: --vehicle, the plant)");
  app.add_option("--gains", a->cfg.gains_path, "gain preset (config/gains/*.yaml)");
  app.add_option("--maneuver", a->cfg.maneuver_path, "maneuver timing (config/maneuver_*.yaml)");
  app.add_option("--wind", a->cfg.wind_path,
                 "the air the plant flies in: steady wind, Dryden turbulence, gusts (config/wind/*.yaml; default: "
                 "still air, the paper's assumption)");
  app.add_option("--controllers", a->controllers, "controllers to fly")->delimiter(',');
  app.add_option("--seed", a->seed, "first noise seed");
  app.add_option("--seeds", a->seeds, "number of seeds to average (seed, seed+1, ...)")->check(CLI::Range(1, 1000));
  app.add_option("--out", a->out_dir, "output folder for CSV and PNG files");
  app.add_flag("--no-plots", a->no_plots, "do not draw the figures");
  app.add_flag("--no-noise", a->no_noise, "noise-free sensors");
  app.add_flag("--exact", a->exact, "also print each controller's metrics to the last bit (%.17g)");
}

// The command path replayed in the closed loop, and the delay sweep.
void DeclareCommandPath(CLI::App& app, Args* a) {
  app.add_option("--delay-ms", a->delay_ms, "replay a constant command delay (the command of step k applied from t_k + delay)")
      ->check(CLI::Range(0.0, 1000.0));
  app.add_option("--delay-loss", a->delay_loss, "fraction of commands lost on the way")->check(CLI::Range(0.0, 0.99));
  app.add_option("--delay", a->delay_spec,
                 "the link's delay model, ms: constant:D | uniform:LO:HI | normal:MEAN:SD | empirical:FILE "
                 "(instead of --delay-ms)");
  app.add_option("--fc-compute", a->compute_spec,
                 "the flight controller's own step time, ms, same forms (a real MCU: the command leaves it that "
                 "long after the frame)");
  app.add_option("--apply", a->apply_name,
                 "how a command takes effect: arrival (at its arrival instant, inside the step) or next_frame (at "
                 "the first frame at or after it)")
      ->check(CLI::IsMember({"arrival", "next_frame"}));
  app.add_option("--sweep-delay-ms", a->sweep_spec,
                 "A:B:STEP: fly each constant link delay from A to B ms and write delay_sweep.csv in --out");
}

// The Monte Carlo campaign and the FC-model sweep (batch_campaign.hpp).
void DeclareCampaign(CLI::App& app, Args* a) {
  xvert::batch::CampaignOptions& mc = a->mc;
  app.add_option("--dispersions", mc.dispersions_path,
                 "Monte Carlo: fly --samples plants dispersed as this file says (config/dispersions/*.yaml) with "
                 "every controller; the FC's model stays the nominal one");
  app.add_option("--samples", mc.samples, "Monte Carlo: number of dispersed plants (Latin hypercube)")
      ->check(CLI::Range(1, 100000));
  app.add_option("--sweep-fc-scale", mc.sweep_spec,
                 "PARAM:LO:HI:N: scale the FC's model entry PARAM (g, inertia, mass) against the plant's by N "
                 "factors from LO to HI (log-spaced); with --dispersions, over the dispersed plants");
  app.add_option("--sample-index", mc.sample_index,
                 "Monte Carlo: fly only this sample (0-based) of the --samples drawn, with every controller, and "
                 "write its time series and plots")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--threads", mc.threads, "Monte Carlo and sweeps: parallel flights (0: one per core)");
}

bool Campaign(const Args& a) { return !a.mc.dispersions_path.empty() || !a.mc.sweep_spec.empty(); }

// The modes that do not go together; false (said on stderr) when given.
bool CheckModes(const Args& a) {
  if (!a.mc.dispersions_path.empty() && a.mc.samples == 0) {
    std::fprintf(stderr, "xvert_batch: --dispersions needs --samples N\n");
    return false;
  }
  if (a.mc.dispersions_path.empty() && a.mc.samples > 0) {
    std::fprintf(stderr, "xvert_batch: --samples needs --dispersions FILE\n");
    return false;
  }
  if (Campaign(a) && (!a.sweep_spec.empty() || a.seeds > 1)) {
    std::fprintf(stderr, "xvert_batch: --dispersions and --sweep-fc-scale take neither --sweep-delay-ms nor --seeds "
                         "(each plant has its own noise seed, from --seed)\n");
    return false;
  }
  return true;
}

// The command path's settings, for every flight, and the sweep's delays;
// false (said on stderr) on a bad one.
bool CommandPath(const Args& a, sim::SilSetup* path, std::vector<double>* sweep_ms) {
  (void)sim::ParseApplyMode(a.apply_name, &path->apply);
  if (!a.delay_spec.empty() && a.delay_ms > 0.0) {
    std::fprintf(stderr, "xvert_batch: give --delay or --delay-ms, not both\n");
    return false;
  }
  std::string spec_error;
  if (!a.delay_spec.empty()) {
    if (!sim::DelayModel::FromSpec(a.delay_spec, a.delay_loss, &path->delay, &spec_error)) {
      std::fprintf(stderr, "xvert_batch: --delay: %s\n", spec_error.c_str());
      return false;
    }
  } else if (a.delay_ms > 0.0 || a.delay_loss > 0.0) {
    path->delay = sim::DelayModel::Constant(a.delay_ms * 1e-3, a.delay_loss);
  }
  if (!a.compute_spec.empty() && !sim::DelayModel::FromSpec(a.compute_spec, 0.0, &path->fc_compute, &spec_error)) {
    std::fprintf(stderr, "xvert_batch: --fc-compute: %s\n", spec_error.c_str());
    return false;
  }
  if (!a.sweep_spec.empty() && !ParseSweep(a.sweep_spec, sweep_ms)) {
    std::fprintf(stderr, "xvert_batch: --sweep-delay-ms '%s': expected A:B:STEP in ms, 0 <= A <= B, STEP > 0\n",
                 a.sweep_spec.c_str());
    return false;
  }
  return true;
}

// The controllers to fly, and the output folder made; false (said on
// stderr) on an unknown controller or a folder that cannot be made.
bool ControllersAndOut(const Args& a, std::vector<ControllerKind>* kinds) {
  for (const auto& c : a.controllers) {
    ControllerKind k;
    if (!xvert::ctrl::ParseControllerKind(c.c_str(), &k)) {
      std::fprintf(stderr, "xvert_batch: --controllers: unknown controller '%s' (BNC, NDI, INDI)\n", c.c_str());
      return false;
    }
    kinds->push_back(k);
  }
  std::error_code ec;
  std::filesystem::create_directories(a.out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "xvert_batch: --out '%s': %s\n", a.out_dir.c_str(), ec.message().c_str());
    return false;
  }
  return true;
}

// What is flown: the experiment, the command path, the air, the trim.
void PrintSetting(const Args& a, const sim::LoadedExperiment& e, const sim::SilSetup& path) {
  std::printf("xvert_batch: SIL, maneuver '%s' (%.0f s), gains '%s' (Ts = %.3f s), noise %s, seed %llu%s, config %s\n",
              e.maneuver.name.c_str(), e.maneuver.end_time_s, e.gains.name.c_str(), double(e.gains.dt_s),
              a.no_noise ? "off" : "on", static_cast<unsigned long long>(a.seed),
              a.seeds > 1 ? (" (+" + std::to_string(a.seeds - 1) + " more, averaged)").c_str() : "", e.config_hash.c_str());
  if (path.delay.enabled() || path.fc_compute.enabled())
    std::printf("command path: link %s, FC compute %s, commands take effect: %s (replayed in the closed loop)\n",
                path.delay.Describe().c_str(), path.fc_compute.Describe().c_str(), sim::ToString(path.apply));
  if (e.wind.enabled()) {
    const sim::WindParams& w = e.wind;
    std::printf("wind (%s): steady NED [%.2f, %.2f, %.2f] m/s", a.cfg.wind_path.c_str(), w.steady_ned_mps.x(),
                w.steady_ned_mps.y(), w.steady_ned_mps.z());
    if (w.turbulence.enabled) {
      const sim::DrydenScales d = sim::LowAltitudeScales(e.maneuver.hold_altitude_m, w.turbulence.w20_mps);
      std::printf("; Dryden W20 %.2f m/s (at the hold altitude: sigma_u,v,w %.3f %.3f %.3f m/s, L_u,v,w %.1f %.1f "
                  "%.1f m), seed %llu",
                  w.turbulence.w20_mps, d.sigma_u_mps, d.sigma_v_mps, d.sigma_w_mps, d.l_u_m, d.l_v_m, d.l_w_m,
                  static_cast<unsigned long long>(w.turbulence.seed));
    }
    if (w.gust_count > 0) std::printf("; %d 1-cosine gust(s)", w.gust_count);
    std::printf("\n");
  }
  std::printf("trim: Omega_0 %.3f rad/s (paper %.3f), tau_t0 %.4f (paper %.3f), Omega_max %.3f rad/s (paper %.3f)\n",
              e.trim.omega0_radps, sim::paper::kOmega0, e.trim.tau_t0, sim::paper::kTauT0, e.trim.omega_max_radps,
              sim::paper::kOmegaMax);
}

// --sweep-delay-ms: every (controller, delay) pair, spread over the cores
// (each is independent and writes its own row), into delay_sweep.csv and
// a table. Exit status.
int RunDelaySweep(const Args& a, const sim::LoadedExperiment& e, const sim::SilSetup& path,
                  const std::vector<ControllerKind>& kinds, const std::vector<double>& sweep_ms) {
  struct Row {
    ControllerKind k;
    double delay_ms;
    Mean r;
  };
  std::vector<Row> rows;
  for (ControllerKind k : kinds)
    for (double d : sweep_ms) rows.push_back({k, d, {}});
  const unsigned workers = std::max(1u, std::thread::hardware_concurrency());
  std::atomic<std::size_t> next{0};
  std::vector<std::thread> pool;
  for (unsigned w = 0; w < workers; ++w) {
    pool.emplace_back([&] {
      for (std::size_t i = next++; i < rows.size(); i = next++) {
        sim::SilSetup p = path;
        p.delay = sim::DelayModel::Constant(rows[i].delay_ms * 1e-3, a.delay_loss);
        rows[i].r = Fly(e, rows[i].k, a.seed, a.seeds, p, !a.no_noise);
      }
    });
  }
  for (auto& t : pool) t.join();
  const std::string csv = a.out_dir + "/delay_sweep.csv";
  std::FILE* f = std::fopen(csv.c_str(), "w");
  if (f == nullptr) {
    std::fprintf(stderr, "xvert_batch: cannot write %s\n", csv.c_str());
    return 2;
  }
  std::fprintf(f, "# gains %s, apply %s, FC compute %s, seeds %d from %llu\n", e.gains.name.c_str(),
               sim::ToString(path.apply), path.fc_compute.Describe().c_str(), a.seeds,
               static_cast<unsigned long long>(a.seed));
  std::fprintf(f, "controller,delay_ms,rms_q1,rms_q2,rms_q3,rms_q_mean,mu_da,mu_de,mu_tr,mu_mean,flew,min_height_m\n");
  std::printf("\n  %-5s %9s %9s %9s  %s\n", "Cont.", "delay ms", "RMS_q", "mu_u", "flew");
  for (const Row& r : rows) {
    std::fprintf(f, "%s,%.4f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%d,%.4f\n", xvert::ctrl::ToString(r.k),
                 r.delay_ms, r.r.m.rms_q[0], r.r.m.rms_q[1], r.r.m.rms_q[2], r.r.m.rms_q_mean, r.r.m.mu[0],
                 r.r.m.mu[1], r.r.m.mu[2], r.r.m.mu_mean, r.r.flew ? 1 : 0, r.r.min_h);
    std::printf("  %-5s %9.2f %9.4f %9.4f  %s\n", xvert::ctrl::ToString(r.k), r.delay_ms, r.r.m.rms_q_mean,
                r.r.m.mu_mean, r.r.flew ? "yes" : "NO");
  }
  std::fclose(f);
  std::printf("wrote %s\n", csv.c_str());
  return 0;
}

struct Outcome {
  ControllerKind kind;
  sim::TrackingMetrics m;
  bool flew;
  double min_h;
  double factor;
};

// Each controller's mean flight, its first flight's time series into
// OUT/sil_<controller>.csv (the paths into *csvs), and its speed: the same
// flight without the per-step log, as tuning runs it, best of three to
// keep other processes' noise out of the figure.
std::vector<Outcome> FlyControllers(const Args& a, const sim::LoadedExperiment& e, const sim::SilSetup& path,
                                    const std::vector<ControllerKind>& kinds, std::vector<std::string>* csvs) {
  std::vector<Outcome> outcomes;
  for (ControllerKind k : kinds) {
    sim::SilResult first;
    const Mean mean = Fly(e, k, a.seed, a.seeds, path, !a.no_noise, &first);
    {
      const std::string p = a.out_dir + "/sil_" + xvert::ctrl::ToString(k) + ".csv";
      sim::WriteRunCsv(p, first, k);
      csvs->push_back(p);
    }
    double best = 1e300;
    for (int i = 0; i < 3; ++i) {
      sim::SilSetup s = sim::MakeSilSetup(e, k, a.seed);
      xvert::batch::ApplyBatchSettings(path, !a.no_noise, &s);
      s.record = false;
      const auto t0 = std::chrono::steady_clock::now();
      const sim::SilResult r = sim::RunSil(s);
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      if (r.steps == 0) break;
    }
    outcomes.push_back({k, mean.m, mean.flew, mean.min_h, e.maneuver.end_time_s / best});
  }
  return outcomes;
}

// Ours beside the paper's table for this gain preset: simulation (Table
// 1), HITL (Table 2) or experimental flight (Tables 3 and 4); whether each
// flew; INDI's effort against the others'; --exact's digits. True when
// every controller flew the whole maneuver.
bool PrintResults(const Args& a, const sim::LoadedExperiment& e, const std::vector<Outcome>& outcomes) {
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
  if (a.exact) {
    for (const Outcome& o : outcomes)
      std::printf("exact %s: %.17g %.17g %.17g %.17g %.17g %.17g\n", xvert::ctrl::ToString(o.kind), o.m.rms_q[0],
                  o.m.rms_q[1], o.m.rms_q[2], o.m.mu[0], o.m.mu[1], o.m.mu[2]);
  }
  return all_ok;
}

}  // namespace

int main(int argc, char** argv) {
  // Under mpirun: a campaign's flights spread over the ranks; the root
  // alone prints (rt_sim/ranks/include/xvert/ranks/world.hpp).
  const xvert::ranks::World world(&argc, &argv);
  if (!world.root() && std::freopen("/dev/null", "w", stdout) == nullptr) return 2;
  CLI::App app{"Fly the benchmark maneuver in SIL with BNC, NDI and INDI and compare with the paper's Table 1"};
  Args a(XVERT_SOURCE_DIR);
  DeclareFlights(app, &a);
  DeclareCommandPath(app, &a);
  DeclareCampaign(app, &a);
  CLI11_PARSE(app, argc, argv);
  if (!CheckModes(a)) return 2;

  sim::LoadedExperiment e;
  try {
    e = sim::LoadExperiment(a.cfg);
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "xvert_batch: %s\n", ex.what());
    return 2;
  }
  sim::SilSetup path;  // the command path's settings, for every flight
  std::vector<double> sweep_ms;
  std::vector<ControllerKind> kinds;
  if (!CommandPath(a, &path, &sweep_ms) || !ControllersAndOut(a, &kinds)) return 2;
  PrintSetting(a, e, path);

  if (world.size() > 1 && !Campaign(a)) {
    std::fprintf(stderr, "xvert_batch: under mpirun only the Monte Carlo and the sweeps (--dispersions, "
                         "--sweep-fc-scale) are spread over the ranks; run the other modes as one process\n");
    return 2;
  }
  if (Campaign(a)) {
    xvert::batch::CampaignOptions mc = a.mc;
    mc.world = &world;
    mc.root = a.root;
    mc.out_dir = a.out_dir;
    mc.seed = a.seed;
    mc.noise = !a.no_noise;
    mc.plots = !a.no_plots;
    mc.kinds = kinds;
    mc.path = path;
    return xvert::batch::RunCampaign(e, a.cfg, mc);
  }
  if (!sweep_ms.empty()) return RunDelaySweep(a, e, path, kinds, sweep_ms);

  std::vector<std::string> csvs;
  const std::vector<Outcome> outcomes = FlyControllers(a, e, path, kinds, &csvs);
  const bool all_ok = PrintResults(a, e, outcomes);
  for (const auto& p : csvs) std::printf("wrote %s\n", p.c_str());
  if (!a.no_plots && !csvs.empty()) xvert::batch::RunPlotScript(a.root, a.out_dir, "plot_batch.py", csvs);
  return all_ok ? 0 : 1;
}
