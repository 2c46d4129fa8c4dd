#include "xvert/hil/tuner.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

#include <nlopt.hpp>

#include "xvert/ctrl/gains_config.hpp"
#include "xvert/sim/campaign.hpp"
#include "xvert/sim/closed_loop.hpp"
#include "xvert/sim/statistics.hpp"

namespace xvert::hil {

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) { return std::chrono::duration<double>(Clock::now() - since).count(); }

// Every tunable member, by name: a walk of the gains file's field table
// (xvert/ctrl/gains_config.hpp). Diagonal entries are .x, .y, .z.
using Member = ctrl::TunableGain;

const Member* Find(const std::string& name) { return ctrl::FindTunableGain(name); }

// Searched coordinates are normalised to [0, 1] (log or linear between the
// bounds), so that the optimiser's trust region means the same in every
// direction.
double ToUnit(const TuneParam& p, double v) {
  if (p.hi <= p.lo) return 0.0;
  const double u = p.log_scale ? std::log(v / p.lo) / std::log(p.hi / p.lo) : (v - p.lo) / (p.hi - p.lo);
  return std::clamp(u, 0.0, 1.0);
}
double FromUnit(const TuneParam& p, double u) {
  u = std::clamp(u, 0.0, 1.0);
  return p.log_scale ? p.lo * std::pow(p.hi / p.lo, u) : p.lo + (p.hi - p.lo) * u;
}

double RoundSignificant(double v, int digits) {
  if (v == 0.0 || !std::isfinite(v)) return v;
  const double scale = std::pow(10.0, digits - 1 - static_cast<int>(std::floor(std::log10(std::abs(v)))));
  return std::round(v * scale) / scale;
}

struct SeedScore {
  double objective = 0.0;
  bool crashed = false;
  // Still on the ground when the climb should have ended (within a step).
  bool no_takeoff = false;
  double rms_q = 0.0, mu = 0.0, min_height = 0.0;
};

SeedScore ScoreFlight(const sim::SilResult& r, const ObjectiveWeights& w) {
  SeedScore s;
  s.min_height = r.min_height_in_flight_m;
  if (!r.finite) {
    s.crashed = true;
    s.objective = 2.0;
    return s;
  }
  if (r.touched_ground_in_flight) {
    s.crashed = true;
    s.no_takeoff = r.first_contact_in_flight_s <= r.flight_start_s + 0.005;
    const double span = std::max(1e-9, r.flight_end_s - r.flight_start_s);
    s.objective = 1.0 + std::clamp((r.flight_end_s - r.first_contact_in_flight_s) / span, 0.0, 1.0);
    return s;
  }
  s.rms_q = r.metrics.rms_q_mean;
  s.mu = r.metrics.mu_mean;
  s.objective = w.rms_q * s.rms_q + w.mu * s.mu;
  if (!std::isfinite(s.objective)) {
    s.crashed = true;
    s.objective = 2.0;
  }
  return s;
}

// The evaluation of a set of flights (see Evaluation and the top of
// tuner.hpp): without dispersions the mean objective, summed in flight
// order as always; with them mean + risk_weight * p90.
Evaluation Summarise(const std::vector<SeedScore>& scores, const TuneProblem& p) {
  const std::size_t n = scores.size();
  Evaluation ev;
  ev.seeds = static_cast<int>(n);
  ev.min_height_in_flight_m = std::numeric_limits<double>::infinity();
  int flew = 0;
  std::vector<double> objectives, rms_q;
  for (const SeedScore& s : scores) {
    ev.objective += s.objective / double(n);
    ev.min_height_in_flight_m = std::min(ev.min_height_in_flight_m, s.min_height);
    objectives.push_back(s.objective);
    if (s.no_takeoff)
      ++ev.no_takeoff;
    else
      rms_q.push_back(s.crashed ? std::numeric_limits<double>::infinity() : s.rms_q);
    if (s.crashed) {
      ++ev.seeds_crashed;
    } else {
      ev.rms_q_mean += s.rms_q;
      ev.mu_mean += s.mu;
      ++flew;
    }
  }
  if (flew > 0) {
    ev.rms_q_mean /= flew;
    ev.mu_mean /= flew;
  }
  std::sort(objectives.begin(), objectives.end());
  std::sort(rms_q.begin(), rms_q.end());
  const double inf = std::numeric_limits<double>::infinity();
  ev.objective_mean = ev.objective;
  ev.objective_p90 = sim::Quantile(objectives, 0.90);
  ev.objective_p95 = sim::Quantile(objectives, 0.95);
  ev.rms_q_p95 = rms_q.empty() ? inf : sim::Quantile(rms_q, 0.95);
  if (p.plants.empty()) {
    ev.flown = ev.seeds_crashed == 0 && ev.rms_q_mean < p.flown_rms_q_max;
  } else {
    ev.objective = ev.objective_mean + p.risk_weight * ev.objective_p90;
    ev.flown = flew > 0 && ev.seeds_crashed - ev.no_takeoff <= p.max_crash_fraction * double(n) &&
               ev.rms_q_mean < p.flown_rms_q_max;
  }
  return ev;
}

}  // namespace

std::vector<TuneParam> DefaultTuneSpace(ctrl::ControllerKind kind) {
  std::vector<TuneParam> s;
  auto diag = [&](const std::string& base, double lo, double hi) {
    for (const char* axis : {"x", "y", "z"}) s.push_back({base + "." + axis, lo, hi, true});
  };
  switch (kind) {
    case ctrl::ControllerKind::kBnc:
      diag("bnc.k_ap", 20.0, 3000.0);
      diag("bnc.k_ad", 2.0, 300.0);
      break;
    case ctrl::ControllerKind::kNdi:
      diag("ndi.k_w", 0.5, 200.0);
      diag("ndi.k_q", 0.5, 100.0);
      break;
    case ctrl::ControllerKind::kIndi:
      diag("indi.k_w", 0.5, 100.0);
      diag("indi.k_q", 0.5, 100.0);
      s.push_back({"indi.omega_sd", 5.0, 500.0, true, -1});
      s.push_back({"indi.lambda", 0.002, 1.0, true, +1});
      s.push_back({"indi.tau_cf", 0.0, 0.05, false, +1});
      break;
  }
  return s;
}

bool IsTuneParam(ctrl::ControllerKind kind, const std::string& name) {
  const Member* m = Find(name);
  return m != nullptr && m->kind == kind;
}

double ParamValue(const sim::GainPreset& g, const std::string& name) {
  const Member* m = Find(name);
  if (!m) throw std::invalid_argument("unknown gain '" + name + "'");
  // The accessor is shared with SetParam; it only reads here.
  return static_cast<double>(*m->at(const_cast<sim::GainPreset&>(g)));
}

void SetParam(sim::GainPreset* g, const std::string& name, double value) {
  const Member* m = Find(name);
  if (!m) throw std::invalid_argument("unknown gain '" + name + "'");
  *m->at(*g) = static_cast<float>(value);
}

void OverrideBounds(ctrl::ControllerKind kind, const std::string& spec, std::vector<TuneParam>* space) {
  const std::size_t eq = spec.find('='), colon = spec.find(':', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || colon == std::string::npos)
    throw std::invalid_argument("bounds '" + spec + "': expected name=lo:hi, e.g. indi.tau_cf=0:0.02");
  const std::string name = spec.substr(0, eq);
  char* end = nullptr;
  const std::string lo_s = spec.substr(eq + 1, colon - eq - 1), hi_s = spec.substr(colon + 1);
  const double lo = std::strtod(lo_s.c_str(), &end);
  const bool lo_ok = !lo_s.empty() && end == lo_s.c_str() + lo_s.size();
  const double hi = std::strtod(hi_s.c_str(), &end);
  const bool hi_ok = !hi_s.empty() && end == hi_s.c_str() + hi_s.size();
  if (!lo_ok || !hi_ok || !std::isfinite(lo) || !std::isfinite(hi))
    throw std::invalid_argument("bounds '" + spec + "': lo and hi must be numbers");
  if (lo > hi) throw std::invalid_argument("bounds '" + spec + "': lo > hi");
  auto it = std::find_if(space->begin(), space->end(), [&](const TuneParam& p) { return p.name == name; });
  if (it == space->end()) {
    std::string known;
    for (const TuneParam& p : *space) known += (known.empty() ? "" : ", ") + p.name;
    throw std::invalid_argument("bounds '" + spec + "': '" + name + "' is not a tuned gain of " +
                                ctrl::ToString(kind) + " (" + known + ")");
  }
  if (it->log_scale && lo <= 0.0) throw std::invalid_argument("bounds '" + spec + "': a gain's bounds must be > 0");
  if (!it->log_scale && lo < 0.0) throw std::invalid_argument("bounds '" + spec + "': must be >= 0");
  it->lo = lo;
  it->hi = hi;
}

Evaluation Evaluate(const TuneProblem& p, const sim::GainPreset& gains, const sim::DelayModel* delay) {
  sim::LoadedExperiment e = p.experiment;
  e.gains = gains;
  sim::SilSetup base = sim::MakeSilSetup(e, p.kind, 0);
  base.record = false;
  base.stop_on_contact_in_flight = true;
  base.delay = delay ? *delay : p.delay;
  base.delay_seed = p.delay_seed;
  base.apply = p.apply;
  base.fc_compute = p.fc_compute;
  {
    ctrl::FlightController fc;
    if (const char* bad = fc.Configure(base.fc))
      throw std::invalid_argument(std::string("the flight controller rejects parameter '") + bad + "'");
  }

  // Flight i: seed i % seeds of plant i / seeds (the nominal plant alone
  // without dispersions, with the problem's delay seed, as before).
  const std::size_t n_seeds = p.seeds.size();
  const bool robust = !p.plants.empty();
  const std::size_t n = n_seeds * (robust ? p.plants.size() : 1);
  auto setup_of = [&](std::size_t i) {
    const std::uint64_t seed = p.seeds[i % n_seeds];
    if (!robust) {
      sim::SilSetup s = base;
      s.seed = seed;
      return s;
    }
    const sim::PlantSample& plant = p.plants[i / n_seeds];
    sim::SilSetup s = sim::MakeCampaignSetup(e, p.kind, &p.dispersions, &plant, sim::FcScaleParam::kNone, 1.0,
                                             sim::SampleNoiseSeed(seed, plant.index));
    s.record = false;
    s.stop_on_contact_in_flight = true;
    s.delay = base.delay;
    s.delay_seed = sim::SampleNoiseSeed(p.delay_seed, static_cast<int>(i));
    s.apply = p.apply;
    s.fc_compute = p.fc_compute;
    return s;
  };
  std::vector<SeedScore> scores(n);
  // This rank's block of the flights (all of them in one process).
  const ranks::World one;
  const ranks::World& world = p.world ? *p.world : one;
  const auto [first, end] = world.Block(n);
  std::atomic<std::size_t> next{first};
  auto work = [&, end = end] {
    for (std::size_t i; (i = next.fetch_add(1)) < end;) scores[i] = ScoreFlight(sim::RunSil(setup_of(i)), p.weights);
  };
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const std::size_t threads = std::min<std::size_t>(end - first, p.threads > 0 ? std::size_t(p.threads) : cores);
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  ranks::Share(world, &scores);
  return Summarise(scores, p);
}

TuneResult Tune(const TuneProblem& p, const sim::GainPreset& start, const TuneOptions& o) {
  TuneResult res;
  const Clock::time_point t0 = Clock::now();
  std::vector<TuneParam> space = o.space.empty() ? DefaultTuneSpace(p.kind) : o.space;
  for (const TuneParam& q : space) {
    if (!IsTuneParam(p.kind, q.name)) {
      res.error = "'" + q.name + "' is not a gain of " + ctrl::ToString(p.kind);
      return res;
    }
    if (!(q.lo <= q.hi) || (q.log_scale && q.lo <= 0.0)) {
      res.error = "bad bounds for '" + q.name + "'";
      return res;
    }
  }
  const std::size_t dim = space.size();
  res.start_gains = start;

  auto gains_of = [&](const std::vector<double>& u) {
    sim::GainPreset g = start;
    for (std::size_t i = 0; i < dim; ++i) SetParam(&g, space[i].name, FromUnit(space[i], u[i]));
    return g;
  };
  double best = std::numeric_limits<double>::infinity();
  std::vector<double> best_u(dim, 0.0);
  bool any_flown = false;
  auto score = [&](const std::vector<double>& u) {
    Evaluation ev;
    try {
      ev = Evaluate(p, gains_of(u));
    } catch (const std::invalid_argument&) {
      ev.objective = 3.0;  // rejected by Configure(): worse than any crash
    }
    ++res.evaluations;
    any_flown = any_flown || ev.flown;
    if (ev.objective < best) {
      best = ev.objective;
      best_u = u;
    }
    if (o.progress) {
      o.progress({res.evaluations, o.max_evaluations, ev.objective, best, Seconds(t0), ev.flown});
    }
    return ev.objective;
  };

  try {
    res.start = Evaluate(p, start);
  } catch (const std::invalid_argument& e) {
    res.error = std::string("the start gains: ") + e.what();
    return res;
  }

  // The start, clamped into the bounds, and its scaled-down variants.
  std::vector<double> u0(dim);
  for (std::size_t i = 0; i < dim; ++i) u0[i] = ToUnit(space[i], ParamValue(start, space[i].name));
  for (double scale : o.start_scales) {
    std::vector<double> u(dim);
    for (std::size_t i = 0; i < dim; ++i) {
      const TuneParam& q = space[i];
      double v = ParamValue(start, q.name);
      v = q.start_scaling > 0 ? v * scale : (q.start_scaling < 0 ? v / scale : v);
      u[i] = ToUnit(q, v);
    }
    score(u);
  }
  for (const sim::GainPreset& other : o.also_starts) {
    std::vector<double> u(dim);
    for (std::size_t i = 0; i < dim; ++i) u[i] = ToUnit(space[i], ParamValue(other, space[i].name));
    score(u);
  }
  if (!any_flown) {
    // Halton points over the unit cube (bases: the first primes).
    constexpr int kPrimes[] = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53};
    for (int k = 1; k <= o.explore_points && res.evaluations < o.max_evaluations; ++k) {
      std::vector<double> u(dim);
      for (std::size_t i = 0; i < dim; ++i) {
        const int b = kPrimes[i % std::size(kPrimes)];
        double f = 1.0, r = 0.0;
        for (int n = k; n > 0; n /= b) {
          f /= b;
          r += f * (n % b);
        }
        u[i] = r;
      }
      score(u);
    }
  }

  // Local, derivative-free, bounded: BOBYQA on the unit cube from the best
  // of the starts.
  std::vector<double> x = best_u;
  const int budget = o.max_evaluations - res.evaluations;
  if (budget > 2 * int(dim) + 1) {
    nlopt::opt opt(nlopt::LN_BOBYQA, static_cast<unsigned>(dim));
    opt.set_lower_bounds(std::vector<double>(dim, 0.0));
    opt.set_upper_bounds(std::vector<double>(dim, 1.0));
    opt.set_maxeval(budget);
    opt.set_xtol_rel(o.xtol_rel);
    if (!p.world || p.world->size() == 1) opt.set_maxtime(std::max(1.0, o.max_seconds - Seconds(t0)));
    opt.set_initial_step(std::vector<double>(dim, 0.15));
    using Score = decltype(score);
    opt.set_min_objective(
        [](const std::vector<double>& u, std::vector<double>& /*grad*/, void* data) {
          return (*static_cast<Score*>(data))(u);
        },
        &score);
    double f = 0.0;
    try {
      const nlopt::result r = opt.optimize(x, f);
      switch (r) {
        case nlopt::MAXEVAL_REACHED: res.stop_reason = "evaluation budget reached"; break;
        case nlopt::MAXTIME_REACHED: res.stop_reason = "time budget reached"; break;
        case nlopt::XTOL_REACHED: res.stop_reason = "converged (parameter tolerance)"; break;
        case nlopt::FTOL_REACHED: res.stop_reason = "converged (objective tolerance)"; break;
        case nlopt::SUCCESS: res.stop_reason = "converged (trust region below tolerance)"; break;
        default: res.stop_reason = "NLopt result " + std::to_string(int(r)); break;
      }
    } catch (const nlopt::roundoff_limited&) {
      res.stop_reason = "converged (round-off limited)";
    } catch (const std::exception& e) {
      res.stop_reason = std::string("NLopt stopped: ") + e.what();
    }
  } else {
    res.stop_reason = "no budget for the local search";
  }

  if (!any_flown) {
    char b[240];
    std::snprintf(b, sizeof b,
                  "no gain set within the bounds flew the maneuver under %s: %d evaluations, best objective "
                  "%.4f (>= 1 means a crash); widen the bounds",
                  p.delay.Describe().c_str(), res.evaluations, best);
    res.error = b;
    res.seconds = Seconds(t0);
    return res;
  }

  // What is written: 4 significant digits, within the bounds, scored again.
  sim::GainPreset g = gains_of(best_u);
  for (const TuneParam& q : space) {
    const double v = std::clamp(RoundSignificant(ParamValue(g, q.name), 4), q.lo, q.hi);
    SetParam(&g, q.name, v);
  }
  res.best_gains = g;
  res.best = Evaluate(p, g);
  if (!res.best.flown) {
    res.error = "the rounded best gain set no longer flies (objective " + std::to_string(res.best.objective) + ")";
    res.seconds = Seconds(t0);
    return res;
  }
  res.seconds = Seconds(t0);
  res.ok = true;
  return res;
}

std::vector<MarginPoint> SweepDelay(const TuneProblem& p, const sim::GainPreset& gains,
                                    const std::vector<double>& delays_s, double* margin_s) {
  std::vector<MarginPoint> out;
  double margin = -1.0;
  bool broken = false;
  for (double d : delays_s) {
    const sim::DelayModel m = d > 0.0 ? sim::DelayModel::Constant(d) : sim::DelayModel::None();
    MarginPoint pt{d, Evaluate(p, gains, &m)};
    if (!pt.eval.flown) broken = true;
    if (!broken) margin = d;
    out.push_back(pt);
  }
  if (margin_s) *margin_s = margin;
  return out;
}

}  // namespace xvert::hil
