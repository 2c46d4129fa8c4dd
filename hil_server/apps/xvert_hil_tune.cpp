// xvert_hil_tune: re-tunes a controller's gains for the communication delay
// hil_server measured (the step the paper did by hand in 4.4.2), and sweeps
// the delay margin of gain sets.
//
//   xvert_hil_tune delay  --latency-log out/hitl/latency_log.csv
//       the delay model the log gives: quantiles, losses, the age in steps
//       of the command the plant applies
//   xvert_hil_tune tune   --controller INDI --latency-log ... --out tuned.yaml
//       searches the gains (NLopt, batch closed loop with the delay
//       replayed, several seeds), writes the gains file (atomically, and only
//       when a gain set flew), optionally the firmware header, and a report
//   xvert_hil_tune margin --gains config/gains/sim.yaml --gains tuned.yaml
//       metrics against a growing constant delay, and the largest delay
//       still flown, for each controller and gain set
#include <fcntl.h>
#include <unistd.h>

#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "xvert/hil/latency_log.hpp"
#include "xvert/hil/tuner.hpp"
#include "xvert/rig/rig_config.hpp"
#include "xvert/sim/config_io.hpp"
#include "xvert/sim/dispersion_io.hpp"
#include "xvert/sim/experiment.hpp"
#include "xvert/sim/trim.hpp"

extern char** environ;

namespace {

namespace ctrl = xvert::ctrl;
namespace hil = xvert::hil;
namespace rig = xvert::rig;
namespace sim = xvert::sim;

// Where the delay comes from (one of the three).
struct DelaySource {
  std::vector<std::string> latency_logs;
  std::string server_report;
  std::string spec;  // synthetic: constant:MS, ...
  double loss = 0.0;
  double extra_delay_us = -1.0;  // < 0: from the server report when given, else 0
  std::string rig_path;
  bool any_rig = false;

  void AddOptions(CLI::App* app) {
    app->add_option("--latency-log", latency_logs,
                    "hil_server's latency log (--latency-log of xvert_hil_server); several files (its rotated "
                    "parts) are read as one");
    app->add_option("--server-report", server_report,
                    "hil_server's report JSON: the delay model when no log is given (from its percentiles), and "
                    "its DDS hop for --extra-delay-us");
    app->add_option("--delay", spec, "a synthetic delay: constant:MS | uniform:LO:HI | normal:MEAN:SD | empirical:FILE | none");
    app->add_option("--loss", loss, "with --delay: the fraction of commands lost")->check(CLI::Range(0.0, 0.99));
    app->add_option("--extra-delay-us", extra_delay_us,
                    "added to every logged round trip: the two DDS hops (simulator -> server -> simulator); "
                    "default twice the report's median dds_hop_out, or 0 without a report");
    app->add_option("--rig", rig_path, "the rig the log must come from (its name and loop rate)");
    app->add_flag("--any-rig", any_rig, "accept a log from another rig (the loop rate is still checked)");
  }
};

struct Loaded {
  sim::DelayModel model;
  std::string description;  // for the reports
};

// Throws on bad input (the caller prints and exits 2).
Loaded LoadDelay(const DelaySource& d, double rate_hz) {
  const int given = int(!d.latency_logs.empty()) + int(!d.spec.empty());
  if (given > 1) throw std::runtime_error("give one of --latency-log and --delay");
  if (given == 0 && d.server_report.empty())
    throw std::runtime_error("no delay: give --latency-log, --server-report or --delay");
  Loaded out;
  if (!d.spec.empty()) {
    std::string err;
    if (!sim::DelayModel::FromSpec(d.spec, d.loss, &out.model, &err)) throw std::runtime_error(err);
    out.description = "synthetic: " + out.model.Describe();
    return out;
  }
  double hop = 0.0;
  sim::DelayModel from_report;
  if (!d.server_report.empty()) from_report = hil::DelayModelFromServerReport(d.server_report, 0.0, &hop);
  const double extra_s = d.extra_delay_us >= 0.0 ? d.extra_delay_us * 1e-6 : 2.0 * hop;
  char b[200];
  if (!d.latency_logs.empty()) {
    std::vector<hil::LatencyLogData> parts;
    for (const std::string& f : d.latency_logs) parts.push_back(hil::ReadLatencyLog(f));
    const hil::LatencyLogData log = hil::MergeLatencyLogs(parts);
    hil::LatencyLogExpect expect;
    expect.rate_hz = rate_hz;
    if (!d.any_rig) expect.rig = rig::LoadRig(d.rig_path).name;
    hil::CheckLatencyLog(log, expect);
    out.model = hil::DelayModelFromLog(log, extra_s);
    std::snprintf(b, sizeof b,
                  "latency log %s (rig %s, %g Hz): %llu exchanges, %llu on time, %llu late, %llu lost, %llu "
                  "duplicate; + %.1f us of DDS hops",
                  log.path.c_str(), log.meta.rig.c_str(), log.meta.rate_hz,
                  static_cast<unsigned long long>(log.rows), static_cast<unsigned long long>(log.on_time),
                  static_cast<unsigned long long>(log.late), static_cast<unsigned long long>(log.lost),
                  static_cast<unsigned long long>(log.duplicate), extra_s * 1e6);
  } else {
    out.model = hil::DelayModelFromServerReport(d.server_report, extra_s);
    std::snprintf(b, sizeof b, "server report %s (percentiles; %.2f %% lost); + %.1f us of DDS hops",
                  d.server_report.c_str(), out.model.loss() * 100.0, extra_s * 1e6);
  }
  out.description = b;
  return out;
}

std::string DelaySummary(const sim::DelayModel& m, double dt_s, sim::ApplyMode apply) {
  std::ostringstream os;
  char b[256];
  std::snprintf(b, sizeof b, "%s; p0 %.3f  p50 %.3f  p90 %.3f  p99 %.3f  p99.9 %.3f  max %.3f ms; lost %.3f %%",
                m.Describe().c_str(), m.Quantile(0.0) * 1e3, m.Quantile(0.5) * 1e3, m.Quantile(0.9) * 1e3,
                m.Quantile(0.99) * 1e3, m.Quantile(0.999) * 1e3, m.Quantile(1.0) * 1e3, m.loss() * 100.0);
  os << b << "\n";
  if (apply == sim::ApplyMode::kArrival) {
    // Under arrival the plant feels each delay as it is, to the microsecond:
    // the quantiles above are the loop delay the replay flies.
    os << "  commands take effect at their arrival: the plant feels these delays as they are (not in steps)\n";
    return os.str();
  }
  // next_frame: the age of the applied command: a command computed at step
  // k and arriving d later is applied from step k + ceil(d / dt) (at least 1
  // in the real loop, where nothing arrives within the step it was computed).
  std::map<int, double> age;
  constexpr int kDraws = 20000;
  for (int i = 0; i < kDraws; ++i) {
    const double d = m.Quantile((i + 0.5) / kDraws);
    age[std::max(1, static_cast<int>(std::ceil(d / dt_s - 1e-9)))] += 100.0 / kDraws;
  }
  os << "  applied command age [steps of " << dt_s * 1e3 << " ms]:";
  for (const auto& [k, pct] : age) {
    if (pct < 0.005) continue;
    std::snprintf(b, sizeof b, "  %d: %.2f %%", k, pct);
    os << b;
  }
  os << "\n";
  return os.str();
}

// Write `text` to `path` atomically: a temporary beside it, checked by
// `check` (which throws on a bad file), then renamed.
void WriteAtomically(const std::string& path, const std::string& text,
                     void (*check)(const std::string& written) = nullptr) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << text;
    out.flush();
    if (!out) {
      std::filesystem::remove(tmp);
      throw std::runtime_error(path + ": cannot write");
    }
  }
  if (check) {
    try {
      check(tmp);
    } catch (...) {
      std::filesystem::remove(tmp);
      throw;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw std::runtime_error(path + ": cannot write (" + ec.message() + ")");
  }
}

// The firmware header: xvert_gen_fc_params on the written gains file.
void WriteHeader(const std::string& gains_path, const sim::ExperimentConfig& cfg, ctrl::ControllerKind kind,
                 const std::string& out_path) {
  const std::string tmp = out_path + ".tmp." + std::to_string(::getpid());
  std::vector<std::string> args{XVERT_GEN_FC_PARAMS, "--controller", ctrl::ToString(kind), "--gains", gains_path,
                                "--vehicle", cfg.vehicle_path, "--out", tmp};
  if (!cfg.fc_vehicle_path.empty()) {
    args.push_back("--fc-vehicle");
    args.push_back(cfg.fc_vehicle_path);
  }
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  // Its "wrote <temporary>" line would only confuse: its messages go to a
  // file, shown when it fails.
  const std::string err_path = tmp + ".err";
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error(std::string("cannot run ") + XVERT_GEN_FC_PARAMS);
  int status = 0;
  waitpid(pid, &status, 0);
  std::ifstream err_in(err_path);
  const std::string messages((std::istreambuf_iterator<char>(err_in)), std::istreambuf_iterator<char>());
  std::filesystem::remove(err_path);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::filesystem::remove(tmp);
    throw std::runtime_error(out_path + ": xvert_gen_fc_params failed: " + messages);
  }
  std::filesystem::rename(tmp, out_path);
}

std::string Fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

std::string EvalCell(const hil::Evaluation& e) {
  char b[120];
  if (e.seeds_crashed > 0)
    std::snprintf(b, sizeof b, "%.4f (crashed %d/%d)", e.objective, e.seeds_crashed, e.seeds);
  else
    std::snprintf(b, sizeof b, "%.4f (RMS_q %.4f, mu %.4f)", e.objective, e.rms_q_mean, e.mu_mean);
  return b;
}

// ", 1 more drawn and set aside (hover throttle above 0.95: samples 7)",
// or nothing when no airframe was screened out.
std::string SetAsideText(const hil::TuneProblem& p) {
  if (p.plants_set_aside.empty()) return "";
  std::string t = ", " + std::to_string(p.plants_set_aside.size()) + " more drawn and set aside (hover throttle above ";
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", p.max_hover_throttle);
  t += b;
  t += p.plants_set_aside.size() == 1 ? ": sample" : ": samples";
  for (std::size_t i = 0; i < p.plants_set_aside.size(); ++i) t += (i ? ", " : " ") + std::to_string(p.plants_set_aside[i]);
  return t + ")";
}

// What an evaluation scores, in words: "1 * mean RMS_q + 1 * mean mu over
// seeds 1..4", and with dispersions the risk term and the plants.
std::string ObjectiveText(const hil::TuneProblem& p) {
  char b[400];
  std::snprintf(b, sizeof b, "%.3g * mean RMS_q + %.3g * mean mu over seeds %llu..%llu", p.weights.rms_q, p.weights.mu,
                static_cast<unsigned long long>(p.seeds.front()), static_cast<unsigned long long>(p.seeds.back()));
  std::string t = b;
  if (!p.plants.empty()) {
    std::snprintf(b, sizeof b, " of each of %zu plants dispersed by %s (plant seed from the file's draw), "
                  "scored as the flights' mean + %.3g * p90", p.plants.size(), p.dispersions.source.c_str(),
                  p.risk_weight);
    t += b;
    t += SetAsideText(p);
  }
  return t;
}

struct Common {
  std::string root = XVERT_SOURCE_DIR;
  sim::ExperimentConfig cfg = sim::DefaultExperimentConfig(XVERT_SOURCE_DIR);
  int seeds = 4;
  std::uint64_t seed = 1;
  std::uint64_t delay_seed = 7;
  double w_q = 1.0, w_mu = 1.0;
  double flown_max = 0.05;
  int threads = 0;
  std::string apply_name = "arrival";
  std::string fc_compute_spec;
  sim::ApplyMode apply = sim::ApplyMode::kArrival;
  sim::DelayModel fc_compute;
  const xvert::ranks::World* world = nullptr;  // under mpirun: the evaluations' flights spread over the ranks
  // Robust tuning and its held-out check: dispersed plants (hil/tuner.hpp).
  std::string dispersions_path;
  int samples = 16;
  std::uint64_t dispersion_seed = 1;
  double risk_weight = 1.0;
  double max_crash_fraction = 0.2;
  double max_hover_throttle = 0.0;

  // After parsing: the command-path settings from their names. Throws on a
  // bad --fc-compute.
  void Resolve() {
    (void)sim::ParseApplyMode(apply_name, &apply);
    std::string err;
    if (!fc_compute_spec.empty() && !sim::DelayModel::FromSpec(fc_compute_spec, 0.0, &fc_compute, &err))
      throw std::runtime_error("--fc-compute: " + err);
  }

  void AddOptions(CLI::App* app) {
    app->add_option("--apply", apply_name,
                    "how the replayed commands take effect: arrival (at t_k + delay, inside the step) or next_frame")
        ->check(CLI::IsMember({"arrival", "next_frame"}));
    app->add_option("--fc-compute", fc_compute_spec,
                    "the FC's own step time on top of the link's delay, ms: constant:D | uniform:LO:HI | "
                    "normal:MEAN:SD | empirical:FILE");
    app->add_option("--vehicle", cfg.vehicle_path, "vehicle and sensor parameters");
    app->add_option("--fc-vehicle", cfg.fc_vehicle_path,
                    "the vehicle as the flight controller knows it: its model in the tuned flights and the header "
                    "(default: --vehicle)");
    app->add_option("--maneuver", cfg.maneuver_path, "the maneuver flown (default: the benchmark)");
    app->add_option("--wind", cfg.wind_path,
                    "the air the tuned flights fly in (config/wind/*.yaml; default: still air)");
    app->add_option("--seeds", seeds, "noise seeds per evaluation")->check(CLI::Range(1, 64));
    app->add_option("--seed", seed, "first noise seed");
    app->add_option("--delay-seed", delay_seed, "seed of the delay draws");
    app->add_option("--w-rms-q", w_q, "objective weight of mean RMS_q")->check(CLI::NonNegativeNumber);
    app->add_option("--w-mu", w_mu, "objective weight of mean mu")->check(CLI::NonNegativeNumber);
    app->add_option("--flown-rms-q", flown_max, "mean RMS_q above which a flight does not count as flown");
    app->add_option("--threads", threads, "parallel flights (0: one per core)");
    app->add_option("--dispersions", dispersions_path,
                    "robust: fly --samples plants dispersed as this file says (config/dispersions/*.yaml), each once "
                    "per seed, the FC's model nominal; objective mean + --risk-weight * p90 over the flights");
    app->add_option("--samples", samples, "with --dispersions: the dispersed plants (Latin hypercube)")
        ->check(CLI::Range(1, 10000));
    app->add_option("--dispersion-seed", dispersion_seed,
                    "with --dispersions: the plants' seed (another seed: a held-out set of airframes)");
    app->add_option("--risk-weight", risk_weight, "with --dispersions: the weight of the p90 in the objective")
        ->check(CLI::NonNegativeNumber);
    app->add_option("--max-crash-fraction", max_crash_fraction,
                    "with --dispersions: a gain set counts as flown with at most this fraction of crashed flights "
                    "(some dispersed airframes cannot take off with any gains)")
        ->check(CLI::Range(0.0, 1.0));
    app->add_option("--max-hover-throttle", max_hover_throttle,
                    "with --dispersions: fly only the airframes that hover at most at this throttle (tau_t0, as "
                    "xvert_trim --dispersions prints it); the others are set aside and counted (0: fly all)")
        ->check(CLI::Range(0.0, 1.0));
  }

  hil::TuneProblem Problem(const std::string& gains_path, ctrl::ControllerKind kind) const {
    sim::ExperimentConfig c = cfg;
    c.gains_path = gains_path;
    hil::TuneProblem p;
    p.experiment = sim::LoadExperiment(c);
    p.kind = kind;
    p.seeds.clear();
    for (int i = 0; i < seeds; ++i) p.seeds.push_back(seed + std::uint64_t(i));
    p.delay_seed = delay_seed;
    p.weights = {w_q, w_mu};
    p.flown_rms_q_max = flown_max;
    p.threads = threads;
    p.apply = apply;
    p.fc_compute = fc_compute;
    p.world = world;
    if (!dispersions_path.empty()) {
      const sim::LoadedExperiment& e = p.experiment;
      p.dispersions = sim::LoadDispersions(dispersions_path, e.vehicle, e.sensors, e.wind);
      p.plants = sim::DrawPlants(p.dispersions, e.vehicle, e.sensors, dispersion_seed, samples, e.wind);
      if (max_hover_throttle > 0.0) {
        p.max_hover_throttle = max_hover_throttle;
        p.plants = sim::PlantsThatHover(p.dispersions, p.plants, e.vehicle, e.sensors, e.wind, max_hover_throttle,
                                        &p.plants_set_aside);
        if (p.plants.empty())
          throw std::runtime_error("no airframe of " + dispersions_path + " hovers at a throttle of at most " +
                                   std::to_string(max_hover_throttle));
      }
      p.risk_weight = risk_weight;
      p.max_crash_fraction = max_crash_fraction;
    }
    return p;
  }
};

ctrl::ControllerKind Kind(const std::string& s) {
  ctrl::ControllerKind k;
  if (!ctrl::ParseControllerKind(s.c_str(), &k)) throw std::runtime_error("unknown controller '" + s + "' (BNC, NDI, INDI)");
  return k;
}

int RunDelay(const DelaySource& src, const Common& c) {
  const sim::GainPreset g = sim::LoadGains(c.root + "/config/gains/sim.yaml");
  const Loaded d = LoadDelay(src, 1.0 / g.dt_s);
  std::printf("delay model: %s\n  %s", d.description.c_str(), DelaySummary(d.model, g.dt_s, c.apply).c_str());
  return 0;
}

int RunTune(const DelaySource& src, const Common& c, const std::string& controller, const std::string& start_path,
            const std::vector<std::string>& bounds, int max_evals, double max_seconds, const std::string& out_path,
            const std::string& header_path, const std::string& report_path, const std::string& json_path,
            const std::vector<std::string>& also_starts, bool quiet) {
  const ctrl::ControllerKind kind = Kind(controller);
  hil::TuneProblem p = c.Problem(start_path, kind);
  const Loaded d = LoadDelay(src, 1.0 / p.experiment.gains.dt_s);
  p.delay = d.model;
  hil::TuneOptions o;
  o.space = hil::DefaultTuneSpace(kind);
  for (const std::string& b : bounds) hil::OverrideBounds(kind, b, &o.space);
  o.max_evaluations = max_evals;
  o.max_seconds = max_seconds;
  for (const std::string& f : also_starts) o.also_starts.push_back(sim::LoadGains(f));
  const bool tty = ::isatty(2);
  if (!quiet) {
    std::fprintf(stderr, "[tune] %s, %zu gains, %zu flights per evaluation (%s), delay %s\n", ctrl::ToString(kind),
                 o.space.size(), p.seeds.size() * std::max<std::size_t>(1, p.plants.size()),
                 ObjectiveText(p).c_str(), d.model.Describe().c_str());
    o.progress = [tty](const hil::TuneProgress& t) {
      if (!tty && t.evaluation % 10 != 0) return;
      std::fprintf(stderr, "%s[tune] evaluation %d/%d  objective %.4f%s  best %.4f  %.1f evals/s  %.0f s%s",
                   tty ? "\r" : "", t.evaluation, t.max_evaluations, t.objective, t.flown ? "" : " (not flown)",
                   t.best, t.evaluation / std::max(1e-9, t.elapsed_s), t.elapsed_s, tty ? "   " : "\n");
    };
  }
  const hil::TuneResult r = hil::Tune(p, p.experiment.gains, o);
  if (!quiet && tty) std::fputc('\n', stderr);
  if (!r.ok) throw std::runtime_error("tuning failed: " + r.error + "; nothing written");

  const sim::DelayModel none = sim::DelayModel::None();
  const hil::Evaluation start_zero = hil::Evaluate(p, r.start_gains, &none);
  const hil::Evaluation best_zero = hil::Evaluate(p, r.best_gains, &none);

  // The gains file: the start preset with the tuned controller's gains.
  sim::GainPreset out = r.best_gains;
  // A set re-tuned from a tuned set keeps one suffix.
  const std::string suffix = std::string("_tuned_") + ctrl::ToString(kind);
  std::string base = p.experiment.gains.name;
  if (base.size() > suffix.size() && base.compare(base.size() - suffix.size(), suffix.size(), suffix) == 0)
    base.resize(base.size() - suffix.size());
  out.name = base + suffix;
  char line[240];
  std::vector<std::string> comment{
      "Gain preset '" + out.name + "': GENERATED by xvert_hil_tune (hil_server/apps/xvert_hil_tune.cpp).",
      "Start: " + start_path + " (every key but the tuned " + ctrl::ToString(kind) + " gains is from it).",
      "Delay: " + d.description + ".", "        " + d.model.Describe() + ".",
  };
  comment.push_back("Objective " + ObjectiveText(p) + ":");
  std::snprintf(line, sizeof line, "          %.4f -> %.4f under the delay (%d evaluations, %.1f s).",
                r.start.objective, r.best.objective, r.evaluations, r.seconds);
  comment.push_back(line);
  comment.push_back("Read by LoadGains (controllers/config/include/xvert/ctrl/gains_config.hpp), as every preset.");
  const std::string yaml = sim::FormatGainPreset(out, comment);

  // The report.
  std::ostringstream rep;
  rep << "# xvert_hil_tune: " << ctrl::ToString(kind) << "\n\n";
  rep << "- delay: " << d.description << "\n- model: " << DelaySummary(d.model, p.experiment.gains.dt_s, p.apply);
  rep << "- objective: " << ObjectiveText(p) << " (crash: 1 + fraction of the flight left)\n";
  std::snprintf(line, sizeof line, "- search: %d evaluations in %.1f s (%.2f evaluations/s, %.1f flights/s), %s\n\n",
                r.evaluations, r.seconds, r.evaluations / std::max(1e-9, r.seconds),
                r.evaluations * double(r.best.seeds) / std::max(1e-9, r.seconds), r.stop_reason.c_str());
  rep << line;
  rep << "| gain | bounds | " << start_path << " | tuned |\n|---|---|---|---|\n";
  for (const hil::TuneParam& q : o.space) {
    rep << "| " << q.name << " | " << Fmt(q.lo) << " .. " << Fmt(q.hi) << " | "
        << Fmt(hil::ParamValue(r.start_gains, q.name)) << " | " << Fmt(hil::ParamValue(r.best_gains, q.name))
        << " |\n";
  }
  rep << "\n| | objective under the delay | objective without delay |\n|---|---|---|\n";
  rep << "| start | " << EvalCell(r.start) << " | " << EvalCell(start_zero) << " |\n";
  rep << "| tuned | " << EvalCell(r.best) << " | " << EvalCell(best_zero) << " |\n";
  std::snprintf(line, sizeof line, "\nimprovement under the delay: %.1f %%\n",
                100.0 * (r.start.objective - r.best.objective) / r.start.objective);
  rep << line;

  // The same, for scripts (scripts/retune.sh).
  auto ev_json = [](const hil::Evaluation& e) {
    char b[400];
    std::snprintf(b, sizeof b,
                  "{\"objective\": %.6f, \"rms_q_mean\": %.6f, \"mu_mean\": %.6f, \"flown\": %s, \"seeds_crashed\": %d, "
                  "\"flights\": %d, \"no_takeoff\": %d, \"objective_mean\": %.6f, \"objective_p90\": %.6f, \"objective_p95\": %.6f}",
                  e.objective, e.rms_q_mean, e.mu_mean, e.flown ? "true" : "false", e.seeds_crashed, e.seeds, e.no_takeoff,
                  e.objective_mean, e.objective_p90, e.objective_p95);
    return std::string(b);
  };
  std::ostringstream js;
  js << "{\n  \"controller\": \"" << ctrl::ToString(kind) << "\",\n  \"evaluations\": " << r.evaluations
     << ",\n  \"seconds\": " << r.seconds << ",\n  \"evaluations_per_s\": " << r.evaluations / std::max(1e-9, r.seconds)
     << ",\n  \"delay_p50_ms\": " << d.model.Quantile(0.5) * 1e3 << ",\n  \"loss\": " << d.model.loss()
     << ",\n  \"weights\": {\"rms_q\": " << p.weights.rms_q << ", \"mu\": " << p.weights.mu << "}"
     << ",\n  \"start_delay\": " << ev_json(r.start) << ",\n  \"tuned_delay\": " << ev_json(r.best)
     << ",\n  \"start_zero_delay\": " << ev_json(start_zero) << ",\n  \"tuned_zero_delay\": " << ev_json(best_zero)
     << ",\n  \"gains\": {";
  for (std::size_t i = 0; i < o.space.size(); ++i) {
    js << (i ? ", " : "") << "\"" << o.space[i].name << "\": [" << hil::ParamValue(r.start_gains, o.space[i].name)
       << ", " << hil::ParamValue(r.best_gains, o.space[i].name) << "]";
  }
  js << "}\n}\n";

  // Under mpirun every rank has the same result; the root alone writes.
  if (!c.world->root()) return 0;
  // What is written must read back as a preset, before it takes the name.
  WriteAtomically(out_path, yaml, [](const std::string& f) { (void)sim::LoadGains(f); });
  if (!header_path.empty()) WriteHeader(out_path, c.cfg, kind, header_path);
  if (!report_path.empty()) WriteAtomically(report_path, rep.str());
  if (!json_path.empty()) WriteAtomically(json_path, js.str());
  std::fputs(rep.str().c_str(), stdout);
  std::printf("wrote %s%s%s\n", out_path.c_str(), header_path.empty() ? "" : (", " + header_path).c_str(),
              report_path.empty() ? "" : (", " + report_path).c_str());
  return 0;
}

// The batch replay of one gain set under the delay the log (report, spec)
// gives: what the real loop that wrote the log should have flown.
int RunReplay(const DelaySource& src, const Common& c, const std::string& controller, const std::string& gains_path) {
  const ctrl::ControllerKind kind = Kind(controller);
  hil::TuneProblem p = c.Problem(gains_path, kind);
  const Loaded d = LoadDelay(src, 1.0 / p.experiment.gains.dt_s);
  p.delay = d.model;
  const hil::Evaluation ev = hil::Evaluate(p, p.experiment.gains);
  std::printf("replay: %s, gains '%s', %d flight(s), seeds from %llu, commands taking effect %s\n  delay model: %s\n  %s",
              ctrl::ToString(kind), p.experiment.gains.name.c_str(), ev.seeds,
              static_cast<unsigned long long>(c.seed), sim::ToString(p.apply), d.description.c_str(),
              DelaySummary(d.model, p.experiment.gains.dt_s, p.apply).c_str());
  std::printf("replay result: mean RMS_q %.6f, mean mu %.6f, objective %.6f, %d of %d flights crashed\n", ev.rms_q_mean,
              ev.mu_mean, ev.objective, ev.seeds_crashed, ev.seeds);
  if (!p.plants.empty()) {
    // Of every flight, crashed ones included (their RMS_q as +inf).
    std::printf("replay over %zu dispersed plants x %zu seeds (%s%s): objective mean %.6f, p90 %.6f, p95 %.6f; "
                "RMS_q p95 of the flights that took off %.6f; crashed in flight %.1f %%, did not take off %.1f %%\n",
                p.plants.size(), p.seeds.size(), p.dispersions.source.c_str(), SetAsideText(p).c_str(),
                ev.objective_mean, ev.objective_p90, ev.objective_p95, ev.rms_q_p95,
                100.0 * (ev.seeds_crashed - ev.no_takeoff) / std::max(1, ev.seeds),
                100.0 * ev.no_takeoff / std::max(1, ev.seeds));
  }
  return ev.flown ? 0 : 1;
}

int RunMargin(const Common& c, const std::vector<std::string>& gains, const std::vector<std::string>& controllers,
              double max_ms, double step_ms, const std::string& csv_path) {
  std::vector<double> delays;
  for (long i = 0; double(i) * step_ms <= max_ms + 1e-9; ++i) delays.push_back(double(i) * step_ms * 1e-3);
  std::ostringstream csv;
  csv << "controller,gains,delay_ms,objective,rms_q_mean,mu_mean,seeds_crashed,flown\n";
  std::printf("delay margin: constant delay 0..%g ms in steps of %g ms, %d seeds, commands taking effect %s%s%s; "
              "flown = no ground contact in flight and mean RMS_q < %g\n\n",
              max_ms, step_ms, c.seeds, sim::ToString(c.apply), c.fc_compute.enabled() ? ", FC compute " : "",
              c.fc_compute.enabled() ? c.fc_compute.Describe().c_str() : "", c.flown_max);
  std::printf("%-5s %-28s %10s  %s\n", "ctrl", "gains", "margin", "objective at 0, 5, 10, 20, 30 ms");
  for (const std::string& name : controllers) {
    const ctrl::ControllerKind kind = Kind(name);
    for (const std::string& g : gains) {
      // A tuned file holds one controller's tuned gains: fly only that one.
      const hil::TuneProblem p = c.Problem(g, kind);
      const std::string& preset = p.experiment.gains.name;
      const std::size_t t = preset.find("_tuned_");
      if (t != std::string::npos && preset.substr(t + 7) != ctrl::ToString(kind)) continue;
      double margin = 0.0;
      const std::vector<hil::MarginPoint> pts = hil::SweepDelay(p, p.experiment.gains, delays, &margin);
      std::string cells;
      for (double at : {0.0, 5.0, 10.0, 20.0, 30.0}) {
        for (const hil::MarginPoint& pt : pts) {
          if (std::abs(pt.delay_s * 1e3 - at) < 1e-6) cells += (pt.eval.flown ? Fmt(pt.eval.objective) : std::string("crash")) + "  ";
        }
      }
      char m[32];
      if (margin < 0.0) std::snprintf(m, sizeof m, "none");
      else if (margin >= delays.back() - 1e-12) std::snprintf(m, sizeof m, ">= %.2f ms", margin * 1e3);
      else std::snprintf(m, sizeof m, "%.2f ms", margin * 1e3);
      std::printf("%-5s %-28s %10s  %s\n", ctrl::ToString(kind), preset.c_str(), m, cells.c_str());
      for (const hil::MarginPoint& pt : pts) {
        char row[200];
        std::snprintf(row, sizeof row, "%s,%s,%g,%.6f,%.6f,%.6f,%d,%d\n", ctrl::ToString(kind), preset.c_str(),
                      pt.delay_s * 1e3, pt.eval.objective, pt.eval.rms_q_mean, pt.eval.mu_mean, pt.eval.seeds_crashed,
                      pt.eval.flown ? 1 : 0);
        csv << row;
      }
    }
  }
  if (!csv_path.empty() && c.world->root()) {
    WriteAtomically(csv_path, csv.str());
    std::printf("\nwrote %s\n", csv_path.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Under mpirun: each evaluation's flights spread over the ranks; the root
  // alone prints and writes (rt_sim/ranks/include/xvert/ranks/world.hpp).
  const xvert::ranks::World world(&argc, &argv);
  if (!world.root() && std::freopen("/dev/null", "w", stdout) == nullptr) return 2;
  CLI::App app{"Re-tune BNC, NDI or INDI for the measured communication delay, and sweep the delay margin"};
  app.require_subcommand(1);
  Common common;
  common.world = &world;
  DelaySource src;
  src.rig_path = common.root + "/config/rig.yaml";

  CLI::App* delay = app.add_subcommand("delay", "print the delay model a latency log (or report, or spec) gives");
  src.AddOptions(delay);
  delay->add_option("--apply", common.apply_name,
                    "how the plant feels the delays: arrival (as they are) or next_frame (in whole steps)")
      ->check(CLI::IsMember({"arrival", "next_frame"}));

  CLI::App* replay = app.add_subcommand("replay", "fly one gain set in the batch loop under the measured delay");
  std::string replay_controller = "INDI", replay_gains = common.root + "/config/gains/hitl.yaml";
  src.AddOptions(replay);
  common.AddOptions(replay);
  replay->add_option("--controller", replay_controller, "BNC, NDI or INDI");
  replay->add_option("--gains", replay_gains, "the gain set flown");

  CLI::App* tune = app.add_subcommand("tune", "search a controller's gains under the measured delay");
  std::string controller = "INDI", start_path = common.root + "/config/gains/sim.yaml", out_path, header_path,
              report_path, json_path;
  std::vector<std::string> bounds, also_starts;
  int max_evals = 250;
  double max_seconds = 170.0;
  bool quiet = false;
  src.AddOptions(tune);
  common.AddOptions(tune);
  tune->add_option("--controller", controller, "BNC, NDI or INDI");
  tune->add_option("--gains", start_path, "the start gains (default: the paper's simulation set)");
  tune->add_option("--also-start", also_starts,
                   "another start: a gains file whose tuned controller's gains are flown beside the start's, e.g. "
                   "a set tuned for a neighbouring delay (repeatable)")
      ->check(CLI::ExistingFile);
  tune->add_option("--bounds", bounds, "override a gain's bounds: name=lo:hi (repeatable), e.g. indi.tau_cf=0:0.02");
  tune->add_option("--max-evals", max_evals, "evaluation budget")->check(CLI::Range(1, 100000));
  tune->add_option("--max-seconds", max_seconds, "time budget of the search [s]")->check(CLI::PositiveNumber);
  tune->add_option("--out", out_path, "the gains file to write (a full preset)")->required();
  tune->add_option("--header-out", header_path, "also the firmware's parameter header (xvert_gen_fc_params)");
  tune->add_option("--report", report_path, "also the report (markdown)");
  tune->add_option("--summary-json", json_path, "also the old and new objectives and gains as JSON");
  tune->add_flag("--quiet", quiet, "no progress lines");

  CLI::App* margin = app.add_subcommand("margin", "metrics against a growing constant delay");
  std::vector<std::string> gains{common.root + "/config/gains/sim.yaml", common.root + "/config/gains/hitl.yaml"};
  std::vector<std::string> controllers{"BNC", "NDI", "INDI"};
  double max_ms = 40.0, step_ms = 0.25;
  std::string csv_path;
  common.AddOptions(margin);
  margin->add_option("--gains", gains, "gain files (repeatable; a tuned file is flown with its controller only)");
  margin->add_option("--controllers", controllers, "controllers")->delimiter(',');
  margin->add_option("--max-ms", max_ms, "largest delay [ms]")->check(CLI::Range(0.0, 500.0));
  margin->add_option("--step-ms", step_ms, "delay step [ms]")->check(CLI::Range(0.01, 100.0));
  margin->add_option("--csv", csv_path, "write every point here");

  CLI11_PARSE(app, argc, argv);
  try {
    common.Resolve();
    if (delay->parsed()) return RunDelay(src, common);
    if (replay->parsed()) return RunReplay(src, common, replay_controller, replay_gains);
    if (tune->parsed())
      return RunTune(src, common, controller, start_path, bounds, max_evals, max_seconds, out_path, header_path,
                     report_path, json_path, also_starts, quiet);
    if (margin->parsed()) return RunMargin(common, gains, controllers, max_ms, step_ms, csv_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "xvert_hil_tune: %s\n", e.what());
    return 2;
  }
  return 2;
}
