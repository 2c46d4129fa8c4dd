#include "batch_campaign.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "batch_flight.hpp"
#include "plot_script.hpp"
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
  RunPlotScript(o.root, o.out_dir, script, csvs);
}

struct Job {
  std::size_t kind;    // index into o.kinds
  std::size_t point;   // index into the sweep's factors (0 without a sweep)
  std::size_t sample;  // index into the plants (0: the nominal plant without dispersions)
};

// The campaign's plants, the sweep's factors on the FC's model, and the
// outcome of every (controller, factor, plant) flight.
struct Flights {
  sim::DispersionSet set;
  std::vector<sim::PlantSample> plants;
  bool dispersed = false;
  sim::FcScaleParam param = sim::FcScaleParam::kNone;
  std::vector<double> factors{1.0};
  std::vector<sim::FlightOutcome> out;

  const sim::FlightOutcome& at(std::size_t k, std::size_t p, std::size_t i) const {
    return out[(k * factors.size() + p) * plants.size() + i];
  }
};

// The dispersed plants drawn (Latin hypercube), or the nominal plant alone;
// false (said on stderr) when the dispersions file does not load.
bool DrawPlants(const sim::LoadedExperiment& e, const CampaignOptions& o, Flights* c) {
  c->dispersed = !o.dispersions_path.empty();
  if (c->dispersed) {
    try {
      c->set = sim::LoadDispersions(o.dispersions_path, e.vehicle, e.sensors, e.wind);
    } catch (const std::exception& ex) {
      std::fprintf(stderr, "xvert_batch: %s\n", ex.what());
      return false;
    }
    c->plants = sim::DrawPlants(c->set, e.vehicle, e.sensors, o.seed, o.samples, e.wind);
  } else {
    sim::PlantSample nominal;
    nominal.noise_seed = o.seed;
    c->plants.push_back(nominal);
  }
  return true;
}

// --sample-index: one sample, flown by every controller with its log: the
// time series of the plant that (file, seed, samples, index) names, for a
// closer look. Exit status.
int FlySample(const sim::LoadedExperiment& e, const CampaignOptions& o, const Flights& c) {
  if (!c.dispersed || o.sample_index >= o.samples || !o.sweep_spec.empty()) {
    std::fprintf(stderr, "xvert_batch: --sample-index needs --dispersions and an index below --samples, and no "
                         "--sweep-fc-scale\n");
    return 2;
  }
  const sim::PlantSample& plant = c.plants[static_cast<std::size_t>(o.sample_index)];
  std::printf("\nsample %d of %d (%s, seed %llu), noise seed %llu:\n", o.sample_index, o.samples,
              o.dispersions_path.c_str(), static_cast<unsigned long long>(o.seed),
              static_cast<unsigned long long>(plant.noise_seed));
  for (std::size_t j = 0; j < c.set.items.size(); ++j)
    std::printf("  %-32s %.6g\n", sim::DispersedParameters()[c.set.items[j].parameter].name, plant.values[j]);
  std::vector<std::string> runs;
  for (ControllerKind k : o.kinds) {
    sim::SilSetup s = sim::MakeCampaignSetup(e, k, &c.set, &plant, sim::FcScaleParam::kNone, 1.0, plant.noise_seed);
    ApplyBatchSettings(o.path, o.noise, &s);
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

// This rank's block of the flights (all of them in one process), then every
// rank's results on every rank.
void FlyAll(const sim::LoadedExperiment& e, const CampaignOptions& o, const ranks::World& world, Flights* c) {
  std::vector<Job> jobs;
  for (std::size_t k = 0; k < o.kinds.size(); ++k)
    for (std::size_t p = 0; p < c->factors.size(); ++p)
      for (std::size_t i = 0; i < c->plants.size(); ++i) jobs.push_back({k, p, i});
  c->out.resize(jobs.size());
  const auto [first, end] = world.Block(jobs.size());
  sim::ParallelFor(end - first, o.threads, [&, first = first](std::size_t i) {
    const std::size_t j = first + i;
    const Job& job = jobs[j];
    const sim::PlantSample& plant = c->plants[job.sample];
    sim::SilSetup s = sim::MakeCampaignSetup(e, o.kinds[job.kind], c->dispersed ? &c->set : nullptr,
                                             c->dispersed ? &plant : nullptr, c->param, c->factors[job.point],
                                             plant.noise_seed);
    ApplyBatchSettings(o.path, o.noise, &s);
    s.record = false;
    c->out[j] = sim::Summarise(sim::RunSil(s));
  });
  ranks::Share(world, &c->out);
}

// Monte Carlo: the distribution of each metric per controller, as a table
// and mc_summary.csv; each controller's metric of every plant into *rms
// and *mu. False when the CSV cannot be written.
bool SummaryTable(const sim::LoadedExperiment& e, const CampaignOptions& o, const Flights& c,
                  std::vector<std::vector<double>>* rms, std::vector<std::vector<double>>* mu,
                  std::vector<std::string>* csvs) {
  std::printf("metrics over %.0f s <= t <= %.0f s; RMS_q and mu are the means over the three axes\n",
              e.maneuver.metric_start_s, e.maneuver.metric_end_s);
  std::printf("  %-5s  %8s %8s %8s %8s   %8s %8s %8s %8s   %s\n", "Cont.", "RMS_q", "p50", "p95", "worst", "mu",
              "p50", "p95", "worst", "touched ground");
  const std::string summary_csv = o.out_dir + "/mc_summary.csv";
  File fs = Open(summary_csv);
  if (!fs) return false;
  std::fprintf(fs.get(), "controller,metric,n,n_finite,mean,p50,p95,worst,touched_ground_fraction\n");
  rms->assign(o.kinds.size(), {});
  mu->assign(o.kinds.size(), {});
  for (std::size_t k = 0; k < o.kinds.size(); ++k) {
    int touched = 0;
    for (std::size_t i = 0; i < c.plants.size(); ++i) {
      (*rms)[k].push_back(c.at(k, 0, i).rms_q);
      (*mu)[k].push_back(c.at(k, 0, i).mu);
      touched += c.at(k, 0, i).touched_ground ? 1 : 0;
    }
    const sim::MetricSummary a = sim::Summarise((*rms)[k]), b = sim::Summarise((*mu)[k]);
    const double frac = static_cast<double>(touched) / static_cast<double>(c.plants.size());
    std::printf("  %-5s  %8s %8s %8s %8s   %8s %8s %8s %8s   %d / %zu (%.1f %%)\n", ctrl::ToString(o.kinds[k]),
                Cell(a.mean).c_str(), Cell(a.p50).c_str(), Cell(a.p95).c_str(), Cell(a.worst).c_str(),
                Cell(b.mean).c_str(), Cell(b.p50).c_str(), Cell(b.p95).c_str(), Cell(b.worst).c_str(), touched,
                c.plants.size(), 100.0 * frac);
    for (const auto& [name, s] : {std::pair{"rms_q", a}, std::pair{"mu", b}})
      std::fprintf(fs.get(), "%s,%s,%d,%d,%.6g,%.6g,%.6g,%.6g,%.4f\n", ctrl::ToString(o.kinds[k]), name, s.n,
                   s.n_finite, s.mean, s.p50, s.p95, s.worst, frac);
  }
  csvs->push_back(summary_csv);
  return true;
}

// Monte Carlo: every flight, with its plant's values, into mc_samples.csv.
// False when it cannot be written.
bool SamplesCsv(const sim::LoadedExperiment& e, const CampaignOptions& o, const Flights& c,
                std::vector<std::string>* csvs) {
  const std::string samples_csv = o.out_dir + "/mc_samples.csv";
  File f = Open(samples_csv);
  if (!f) return false;
  std::fprintf(f.get(), "# dispersions %s, seed %llu, samples %zu, gains %s, config %s\n",
               c.dispersed ? o.dispersions_path.c_str() : "none", static_cast<unsigned long long>(o.seed),
               c.plants.size(), e.gains.name.c_str(), e.config_hash.c_str());
  std::fprintf(f.get(), "controller,sample,noise_seed,rms_q,mu,touched_ground,first_contact_s,min_height_m");
  for (const auto& d : c.set.items) std::fprintf(f.get(), ",%s", sim::DispersedParameters()[d.parameter].name);
  std::fprintf(f.get(), "\n");
  for (std::size_t k = 0; k < o.kinds.size(); ++k) {
    for (std::size_t i = 0; i < c.plants.size(); ++i) {
      const sim::FlightOutcome& r = c.at(k, 0, i);
      std::fprintf(f.get(), "%s,%zu,%llu,%.6g,%.6g,%d,%.3f,%.4f", ctrl::ToString(o.kinds[k]), i,
                   static_cast<unsigned long long>(c.plants[i].noise_seed), r.rms_q, r.mu, r.touched_ground ? 1 : 0,
                   r.first_contact_s, r.min_height_m);
      for (const double v : c.plants[i].values) std::fprintf(f.get(), ",%.9g", v);
      std::fprintf(f.get(), "\n");
    }
  }
  csvs->push_back(samples_csv);
  return true;
}

// Monte Carlo sensitivity: Spearman's rho of each metric with each
// parameter, as a table and mc_sensitivity.csv; * where |rho| exceeds the
// two-sided 5 % level of no correlation. Beside rho with the value, rho
// with its distance from the nominal (|d|): a metric that grows whichever
// way a parameter departs (a gyro bias of either sign drifts the heading)
// has no rank correlation with the value itself. False when the CSV cannot
// be written.
bool Sensitivity(const sim::LoadedExperiment& e, const CampaignOptions& o, const Flights& c,
                 const std::vector<std::vector<double>>& rms, const std::vector<std::vector<double>>& mu,
                 std::vector<std::string>* csvs) {
  const double level = 1.96 / std::sqrt(static_cast<double>(c.plants.size()) - 1.0);
  std::printf("\nSensitivity: Spearman rank correlation of each metric with each dispersed parameter (rho) and "
              "with its distance from the nominal (|d|); * |rho| > %.3f, the 5 %% level of no correlation for "
              "%zu samples\n",
              level, c.plants.size());
  std::printf("  %-32s", "");
  for (ControllerKind k : o.kinds) std::printf("  %-28s", ctrl::ToString(k));
  std::printf("\n  %-32s", "parameter");
  for (std::size_t k = 0; k < o.kinds.size(); ++k) std::printf("  %6s %6s %6s %6s ", "RMS_q", "|d|", "mu", "|d|");
  std::printf("\n");
  const std::string sens_csv = o.out_dir + "/mc_sensitivity.csv";
  File fr = Open(sens_csv);
  if (!fr) return false;
  std::fprintf(fr.get(), "parameter,controller,metric,rho,rho_abs_deviation\n");
  for (std::size_t j = 0; j < c.set.items.size(); ++j) {
    const sim::DispersedParameter& par = sim::DispersedParameters()[c.set.items[j].parameter];
    const double nominal = par.get(e.vehicle, e.sensors, e.wind);
    std::vector<double> x, d;
    for (const auto& p : c.plants) {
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
  csvs->push_back(sens_csv);
  return true;
}

// --- Monte Carlo: the distribution of each metric per controller. ---
// The CSV files are complete on disk before the plot script reads them.
// Exit status.
int ReportMonteCarlo(const sim::LoadedExperiment& e, const CampaignOptions& o, const Flights& c) {
  std::vector<std::string> csvs;
  std::vector<std::vector<double>> rms, mu;
  if (!SummaryTable(e, o, c, &rms, &mu, &csvs) || !SamplesCsv(e, o, c, &csvs)) return 2;
  if (c.dispersed && c.plants.size() >= 3 && !Sensitivity(e, o, c, rms, mu, &csvs)) return 2;
  for (const auto& p : csvs) std::printf("wrote %s\n", p.c_str());
  if (c.dispersed) Plot(o, "plot_mc.py", {o.out_dir + "/mc_samples.csv", o.out_dir + "/mc_sensitivity.csv"});
  return 0;
}

// --- The mismatch sweep: each factor on the FC's model entry. ---
// Exit status.
int ReportFcSweep(const sim::LoadedExperiment& e, const CampaignOptions& o, const Flights& c) {
  std::size_t ref = 0;  // the factor nearest 1: the FC's model as loaded
  for (std::size_t p = 0; p < c.factors.size(); ++p)
    if (std::fabs(std::log(c.factors[p])) < std::fabs(std::log(c.factors[ref]))) ref = p;
  std::printf("the FC's %s scaled by each factor against the plant's; %s\n", sim::ToString(c.param),
              c.plants.size() > 1 ? "mean and p95 over the plants; ratio: mean RMS_q over that at the factor nearest 1"
                                  : "ratio: RMS_q over that at the factor nearest 1");
  std::printf("  %-5s %7s  %8s %8s %7s   %8s %8s   %s\n", "Cont.", "factor", "RMS_q", "p95", "ratio", "mu", "p95",
              "touched ground");
  const std::string csv = o.out_dir + "/fc_sweep_" + sim::ToString(c.param) + ".csv";
  File f = Open(csv);
  if (!f) return 2;
  std::fprintf(f.get(), "# FC's %s scaled; plants %zu (%s), seed %llu, gains %s, config %s\n", sim::ToString(c.param),
               c.plants.size(), c.dispersed ? o.dispersions_path.c_str() : "nominal",
               static_cast<unsigned long long>(o.seed), e.gains.name.c_str(), e.config_hash.c_str());
  std::fprintf(f.get(),
               "controller,param,factor,n,rms_q_mean,rms_q_p50,rms_q_p95,rms_q_worst,mu_mean,mu_p50,mu_p95,mu_worst,"
               "touched_ground_fraction\n");
  for (std::size_t k = 0; k < o.kinds.size(); ++k) {
    std::vector<double> ref_rms;
    for (std::size_t i = 0; i < c.plants.size(); ++i) ref_rms.push_back(c.at(k, ref, i).rms_q);
    const double ref_mean = sim::Summarise(ref_rms).mean;
    for (std::size_t p = 0; p < c.factors.size(); ++p) {
      std::vector<double> rms, mu;
      int touched = 0;
      for (std::size_t i = 0; i < c.plants.size(); ++i) {
        rms.push_back(c.at(k, p, i).rms_q);
        mu.push_back(c.at(k, p, i).mu);
        touched += c.at(k, p, i).touched_ground ? 1 : 0;
      }
      const sim::MetricSummary a = sim::Summarise(rms), b = sim::Summarise(mu);
      const double frac = static_cast<double>(touched) / static_cast<double>(c.plants.size());
      std::printf("  %-5s %7.3f  %8s %8s %7s   %8s %8s   %d / %zu\n", ctrl::ToString(o.kinds[k]), c.factors[p],
                  Cell(a.mean).c_str(), Cell(a.p95).c_str(), Cell(a.mean / ref_mean, "%7.2f").c_str(),
                  Cell(b.mean).c_str(), Cell(b.p95).c_str(), touched, c.plants.size());
      std::fprintf(f.get(), "%s,%s,%.6g,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4f\n", ctrl::ToString(o.kinds[k]),
                   sim::ToString(c.param), c.factors[p], a.n, a.mean, a.p50, a.p95, a.worst, b.mean, b.p50, b.p95,
                   b.worst, frac);
    }
  }
  f.reset();
  std::printf("wrote %s\n", csv.c_str());
  Plot(o, "plot_fc_sweep.py", {csv});
  return 0;
}

}  // namespace

int RunCampaign(const sim::LoadedExperiment& e, const sim::ExperimentConfig& cfg, const CampaignOptions& o) {
  Flights c;
  if (!DrawPlants(e, o, &c)) return 2;
  if (o.sample_index >= 0) return FlySample(e, o, c);
  if (!o.sweep_spec.empty()) {
    std::string error;
    if (!sim::ParseFcScaleSweep(o.sweep_spec, &c.param, &c.factors, &error)) {
      std::fprintf(stderr, "xvert_batch: --sweep-fc-scale '%s': %s\n", o.sweep_spec.c_str(), error.c_str());
      return 2;
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  const ranks::World one;
  const ranks::World& world = o.world ? *o.world : one;
  FlyAll(e, o, world, &c);
  if (!world.root()) return 0;
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("\n%s: %zu plant%s (%s), FC model: %s, %zu flights in %.1f s on %s (%.1f ms per flight of %.0f s)\n",
              o.sweep_spec.empty() ? "Monte Carlo" : "FC-model mismatch sweep", c.plants.size(),
              c.plants.size() == 1 ? "" : "s",
              c.dispersed ? (o.dispersions_path + ", " + std::to_string(c.set.items.size()) +
                             " parameters, Latin hypercube, seed " + std::to_string(o.seed))
                                .c_str()
                          : "nominal",
              e.fc_matches_plant ? "the plant's file" : cfg.fc_vehicle_path.c_str(), c.out.size(), elapsed_s,
              world.Describe(), 1e3 * elapsed_s / static_cast<double>(c.out.size()), e.maneuver.end_time_s);
  return o.sweep_spec.empty() ? ReportMonteCarlo(e, o, c) : ReportFcSweep(e, o, c);
}

}  // namespace xvert::batch
