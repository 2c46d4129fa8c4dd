#include "batch_campaign.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "xvert/sim/campaign.hpp"
#include "xvert/sim/dispersion_io.hpp"
#include "xvert/sim/statistics.hpp"

namespace xvert::batch {

namespace {

using ctrl::ControllerKind;
namespace sim = xvert::sim;

using File = std::unique_ptr<std::FILE, int (*)(std::FILE*)>;

File Open(const std::string& path) {
  File f(std::fopen(path.c_str(), "w"), &std::fclose);
  if (!f) std::fprintf(stderr, "xvert_batch: cannot write %s\n", path.c_str());
  return f;
}

std::string Cell(double x, const char* fmt = "%8.4f") {
  char buf[32];
  if (std::isnan(x)) return "-";
  if (std::isinf(x)) return "inf";
  std::snprintf(buf, sizeof buf, fmt, x);
  return buf;  // the callers pad it to their column
}

// Runs the Python plot script with its arguments; a failure only warns.
void Plot(const CampaignOptions& o, const std::string& script, const std::vector<std::string>& csvs) {
  if (!o.plots) return;
  std::string cmd = "/usr/bin/python3 '" + o.root + "/scripts/" + script + "' --out '" + o.out_dir + "'";
  for (const auto& p : csvs) cmd += " '" + p + "'";
  std::fflush(stdout);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) std::fprintf(stderr, "xvert_batch: plotting failed (exit %d); the CSV files are complete\n", rc);
}

struct Job {
  std::size_t kind;    // index into o.kinds
  std::size_t point;   // index into the sweep's factors (0 without a sweep)
  std::size_t sample;  // index into the plants (0: the nominal plant without dispersions)
};

}  // namespace

int RunCampaign(const sim::LoadedExperiment& e, const sim::ExperimentConfig& cfg, const CampaignOptions& o) {
  sim::DispersionSet set;
  std::vector<sim::PlantSample> plants;
  const bool dispersed = !o.dispersions_path.empty();
  if (dispersed) {
    try {
      set = sim::LoadDispersions(o.dispersions_path, e.vehicle, e.sensors, e.wind);
    } catch (const std::exception& ex) {
      std::fprintf(stderr, "xvert_batch: %s\n", ex.what());
      return 2;
    }
    plants = sim::DrawPlants(set, e.vehicle, e.sensors, o.seed, o.samples, e.wind);
  } else {
    sim::PlantSample nominal;
    nominal.noise_seed = o.seed;
    plants.push_back(nominal);
  }
  if (o.sample_index >= 0) {
    // One sample, flown by every controller with its log: the time series
    // of the plant that (file, seed, samples, index) names, for a closer look.
    if (!dispersed || o.sample_index >= o.samples || !o.sweep_spec.empty()) {
      std::fprintf(stderr, "xvert_batch: --sample-index needs --dispersions and an index below --samples, and no "
                           "--sweep-fc-scale\n");
      return 2;
    }
    const sim::PlantSample& plant = plants[static_cast<std::size_t>(o.sample_index)];
    std::printf("\nsample %d of %d (%s, seed %llu), noise seed %llu:\n", o.sample_index, o.samples,
                o.dispersions_path.c_str(), static_cast<unsigned long long>(o.seed),
                static_cast<unsigned long long>(plant.noise_seed));
    for (std::size_t j = 0; j < set.items.size(); ++j)
      std::printf("  %-32s %.6g\n", sim::DispersedParameters()[set.items[j].parameter].name, plant.values[j]);
    std::vector<std::string> runs;
    for (ControllerKind k : o.kinds) {
      sim::SilSetup s = sim::MakeCampaignSetup(e, k, &set, &plant, sim::FcScaleParam::kNone, 1.0, plant.noise_seed);
      s.noise = o.noise;
      s.delay = o.path.delay;
      s.fc_compute = o.path.fc_compute;
      s.apply = o.path.apply;
      const sim::SilResult r = sim::RunSil(s);
      const sim::FlightOutcome f = sim::Summarise(r);
      std::printf("%-4s RMS_q %.4f, mu %.4f, touched the ground in flight: %s\n", ctrl::ToString(k), f.rms_q, f.mu,
                  f.touched_ground ? ("yes, at t = " + std::to_string(f.first_contact_s) + " s").c_str() : "no");
      runs.push_back(o.out_dir + "/sil_" + ctrl::ToString(k) + ".csv");
      sim::WriteRunCsv(runs.back(), r, k);
    }
    for (const auto& p : runs) std::printf("wrote %s\n", p.c_str());
    Plot(o, "plot_batch.py", runs);
    return 0;
  }
  sim::FcScaleParam param = sim::FcScaleParam::kNone;
  std::vector<double> factors{1.0};
  if (!o.sweep_spec.empty()) {
    std::string error;
    if (!sim::ParseFcScaleSweep(o.sweep_spec, &param, &factors, &error)) {
      std::fprintf(stderr, "xvert_batch: --sweep-fc-scale '%s': %s\n", o.sweep_spec.c_str(), error.c_str());
      return 2;
    }
  }

  std::vector<Job> jobs;
  for (std::size_t k = 0; k < o.kinds.size(); ++k)
    for (std::size_t p = 0; p < factors.size(); ++p)
      for (std::size_t i = 0; i < plants.size(); ++i) jobs.push_back({k, p, i});
  std::vector<sim::FlightOutcome> out(jobs.size());
  const auto t0 = std::chrono::steady_clock::now();
  // This rank's block of the flights (all of them in one process), then
  // every rank's results on every rank.
  const ranks::World one;
  const ranks::World& world = o.world ? *o.world : one;
  const auto [first, end] = world.Block(jobs.size());
  sim::ParallelFor(end - first, o.threads, [&, first = first](std::size_t i) {
    const std::size_t j = first + i;
    const Job& job = jobs[j];
    const sim::PlantSample& plant = plants[job.sample];
    sim::SilSetup s = sim::MakeCampaignSetup(e, o.kinds[job.kind], dispersed ? &set : nullptr,
                                             dispersed ? &plant : nullptr, param, factors[job.point],
                                             plant.noise_seed);
    s.noise = o.noise;
    s.record = false;
    s.delay = o.path.delay;
    s.fc_compute = o.path.fc_compute;
    s.apply = o.path.apply;
    out[j] = sim::Summarise(sim::RunSil(s));
  });
  ranks::Share(world, &out);
  if (!world.root()) return 0;
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto at = [&](std::size_t k, std::size_t p, std::size_t i) -> const sim::FlightOutcome& {
    return out[(k * factors.size() + p) * plants.size() + i];
  };

  std::printf("\n%s: %zu plant%s (%s), FC model: %s, %zu flights in %.1f s on %s (%.1f ms per flight of %.0f s)\n",
              o.sweep_spec.empty() ? "Monte Carlo" : "FC-model mismatch sweep", plants.size(),
              plants.size() == 1 ? "" : "s",
              dispersed ? (o.dispersions_path + ", " + std::to_string(set.items.size()) +
                           " parameters, Latin hypercube, seed " + std::to_string(o.seed))
                              .c_str()
                        : "nominal",
              e.fc_matches_plant ? "the plant's file" : cfg.fc_vehicle_path.c_str(), jobs.size(), elapsed_s,
              world.Describe(), 1e3 * elapsed_s / static_cast<double>(jobs.size()), e.maneuver.end_time_s);

  std::vector<std::string> csvs;
  if (o.sweep_spec.empty()) {
    // --- Monte Carlo: the distribution of each metric per controller. ---
    std::printf("metrics over %.0f s <= t <= %.0f s; RMS_q and mu are the means over the three axes\n",
                e.maneuver.metric_start_s, e.maneuver.metric_end_s);
    std::printf("  %-5s  %8s %8s %8s %8s   %8s %8s %8s %8s   %s\n", "Cont.", "RMS_q", "p50", "p95", "worst", "mu",
                "p50", "p95", "worst", "touched ground");
    const std::string summary_csv = o.out_dir + "/mc_summary.csv";
    File fs = Open(summary_csv);
    if (!fs) return 2;
    std::fprintf(fs.get(), "controller,metric,n,n_finite,mean,p50,p95,worst,touched_ground_fraction\n");
    std::vector<std::vector<double>> rms(o.kinds.size()), mu(o.kinds.size());
    for (std::size_t k = 0; k < o.kinds.size(); ++k) {
      int touched = 0;
      for (std::size_t i = 0; i < plants.size(); ++i) {
        rms[k].push_back(at(k, 0, i).rms_q);
        mu[k].push_back(at(k, 0, i).mu);
        touched += at(k, 0, i).touched_ground ? 1 : 0;
      }
      const sim::MetricSummary a = sim::Summarise(rms[k]), b = sim::Summarise(mu[k]);
      const double frac = static_cast<double>(touched) / static_cast<double>(plants.size());
      std::printf("  %-5s  %8s %8s %8s %8s   %8s %8s %8s %8s   %d / %zu (%.1f %%)\n", ctrl::ToString(o.kinds[k]),
                  Cell(a.mean).c_str(), Cell(a.p50).c_str(), Cell(a.p95).c_str(), Cell(a.worst).c_str(),
                  Cell(b.mean).c_str(), Cell(b.p50).c_str(), Cell(b.p95).c_str(), Cell(b.worst).c_str(), touched,
                  plants.size(), 100.0 * frac);
      for (const auto& [name, s] : {std::pair{"rms_q", a}, std::pair{"mu", b}})
        std::fprintf(fs.get(), "%s,%s,%d,%d,%.6g,%.6g,%.6g,%.6g,%.4f\n", ctrl::ToString(o.kinds[k]), name, s.n,
                     s.n_finite, s.mean, s.p50, s.p95, s.worst, frac);
    }
    csvs.push_back(summary_csv);

    // Every flight, with its plant's values.
    const std::string samples_csv = o.out_dir + "/mc_samples.csv";
    File f = Open(samples_csv);
    if (!f) return 2;
    std::fprintf(f.get(), "# dispersions %s, seed %llu, samples %zu, gains %s, config %s\n",
                 dispersed ? o.dispersions_path.c_str() : "none", static_cast<unsigned long long>(o.seed),
                 plants.size(), e.gains.name.c_str(), e.config_hash.c_str());
    std::fprintf(f.get(), "controller,sample,noise_seed,rms_q,mu,touched_ground,first_contact_s,min_height_m");
    for (const auto& d : set.items) std::fprintf(f.get(), ",%s", sim::DispersedParameters()[d.parameter].name);
    std::fprintf(f.get(), "\n");
    for (std::size_t k = 0; k < o.kinds.size(); ++k) {
      for (std::size_t i = 0; i < plants.size(); ++i) {
        const sim::FlightOutcome& r = at(k, 0, i);
        std::fprintf(f.get(), "%s,%zu,%llu,%.6g,%.6g,%d,%.3f,%.4f", ctrl::ToString(o.kinds[k]), i,
                     static_cast<unsigned long long>(plants[i].noise_seed), r.rms_q, r.mu, r.touched_ground ? 1 : 0,
                     r.first_contact_s, r.min_height_m);
        for (const double v : plants[i].values) std::fprintf(f.get(), ",%.9g", v);
        std::fprintf(f.get(), "\n");
      }
    }
    csvs.push_back(samples_csv);

    if (dispersed && plants.size() >= 3) {
      // Sensitivity: Spearman's rho of each metric with each parameter; *
      // where |rho| exceeds the two-sided 5 % level of no correlation.
      const double level = 1.96 / std::sqrt(static_cast<double>(plants.size()) - 1.0);
      // Beside rho with the value, rho with its distance from the nominal
      // (|d|): a metric that grows whichever way a parameter departs (a gyro
      // bias of either sign drifts the heading) has no rank correlation
      // with the value itself.
      std::printf("\nSensitivity: Spearman rank correlation of each metric with each dispersed parameter (rho) and "
                  "with its distance from the nominal (|d|); * |rho| > %.3f, the 5 %% level of no correlation for "
                  "%zu samples\n",
                  level, plants.size());
      std::printf("  %-32s", "");
      for (ControllerKind k : o.kinds) std::printf("  %-28s", ctrl::ToString(k));
      std::printf("\n  %-32s", "parameter");
      for (std::size_t k = 0; k < o.kinds.size(); ++k) std::printf("  %6s %6s %6s %6s ", "RMS_q", "|d|", "mu", "|d|");
      std::printf("\n");
      const std::string sens_csv = o.out_dir + "/mc_sensitivity.csv";
      File fr = Open(sens_csv);
      if (!fr) return 2;
      std::fprintf(fr.get(), "parameter,controller,metric,rho,rho_abs_deviation\n");
      for (std::size_t j = 0; j < set.items.size(); ++j) {
        const sim::DispersedParameter& par = sim::DispersedParameters()[set.items[j].parameter];
        const double nominal = par.get(e.vehicle, e.sensors, e.wind);
        std::vector<double> x, d;
        for (const auto& p : plants) {
          x.push_back(p.values[j]);
          d.push_back(std::fabs(p.values[j] - nominal));
        }
        std::printf("  %-32s", par.name);
        for (std::size_t k = 0; k < o.kinds.size(); ++k) {
          const double r[4] = {sim::SpearmanRho(x, rms[k]), sim::SpearmanRho(d, rms[k]), sim::SpearmanRho(x, mu[k]),
                               sim::SpearmanRho(d, mu[k])};
          std::printf("  ");
          for (double v : r) std::printf("%6s%c", Cell(v, "%6.2f").c_str(), std::fabs(v) > level ? '*' : ' ');
          std::fprintf(fr.get(), "%s,%s,rms_q,%.4f,%.4f\n%s,%s,mu,%.4f,%.4f\n", par.name, ctrl::ToString(o.kinds[k]),
                       r[0], r[1], par.name, ctrl::ToString(o.kinds[k]), r[2], r[3]);
        }
        std::printf("\n");
      }
      csvs.push_back(sens_csv);
    }
    fs.reset();  // complete on disk before the plot script reads them
    f.reset();
    for (const auto& p : csvs) std::printf("wrote %s\n", p.c_str());
    if (dispersed) Plot(o, "plot_mc.py", {samples_csv, o.out_dir + "/mc_sensitivity.csv"});
    return 0;
  }

  // --- The mismatch sweep: each factor on the FC's model entry. ---
  std::size_t ref = 0;  // the factor nearest 1: the FC's model as loaded
  for (std::size_t p = 0; p < factors.size(); ++p)
    if (std::fabs(std::log(factors[p])) < std::fabs(std::log(factors[ref]))) ref = p;
  std::printf("the FC's %s scaled by each factor against the plant's; %s\n", sim::ToString(param),
              plants.size() > 1 ? "mean and p95 over the plants; ratio: mean RMS_q over that at the factor nearest 1"
                                : "ratio: RMS_q over that at the factor nearest 1");
  std::printf("  %-5s %7s  %8s %8s %7s   %8s %8s   %s\n", "Cont.", "factor", "RMS_q", "p95", "ratio", "mu", "p95",
              "touched ground");
  const std::string csv = o.out_dir + "/fc_sweep_" + sim::ToString(param) + ".csv";
  File f = Open(csv);
  if (!f) return 2;
  std::fprintf(f.get(), "# FC's %s scaled; plants %zu (%s), seed %llu, gains %s, config %s\n", sim::ToString(param),
               plants.size(), dispersed ? o.dispersions_path.c_str() : "nominal",
               static_cast<unsigned long long>(o.seed), e.gains.name.c_str(), e.config_hash.c_str());
  std::fprintf(f.get(),
               "controller,param,factor,n,rms_q_mean,rms_q_p50,rms_q_p95,rms_q_worst,mu_mean,mu_p50,mu_p95,mu_worst,"
               "touched_ground_fraction\n");
  for (std::size_t k = 0; k < o.kinds.size(); ++k) {
    std::vector<double> ref_rms;
    for (std::size_t i = 0; i < plants.size(); ++i) ref_rms.push_back(at(k, ref, i).rms_q);
    const double ref_mean = sim::Summarise(ref_rms).mean;
    for (std::size_t p = 0; p < factors.size(); ++p) {
      std::vector<double> rms, mu;
      int touched = 0;
      for (std::size_t i = 0; i < plants.size(); ++i) {
        rms.push_back(at(k, p, i).rms_q);
        mu.push_back(at(k, p, i).mu);
        touched += at(k, p, i).touched_ground ? 1 : 0;
      }
      const sim::MetricSummary a = sim::Summarise(rms), b = sim::Summarise(mu);
      const double frac = static_cast<double>(touched) / static_cast<double>(plants.size());
      std::printf("  %-5s %7.3f  %8s %8s %7s   %8s %8s   %d / %zu\n", ctrl::ToString(o.kinds[k]), factors[p],
                  Cell(a.mean).c_str(), Cell(a.p95).c_str(), Cell(a.mean / ref_mean, "%7.2f").c_str(),
                  Cell(b.mean).c_str(), Cell(b.p95).c_str(), touched, plants.size());
      std::fprintf(f.get(), "%s,%s,%.6g,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4f\n", ctrl::ToString(o.kinds[k]),
                   sim::ToString(param), factors[p], a.n, a.mean, a.p50, a.p95, a.worst, b.mean, b.p50, b.p95, b.worst,
                   frac);
    }
  }
  f.reset();
  std::printf("wrote %s\n", csv.c_str());
  Plot(o, "plot_fc_sweep.py", {csv});
  return 0;
}

}  // namespace xvert::batch
