// Re-tuning a controller's gains for a measured communication delay: the
// batch closed loop (rt_sim's RunSil) with the delay replayed, flown over
// several noise seeds, scored by a weighted objective, and searched by a
// derivative-free optimiser (NLopt). The paper did this step by hand (4.4.2).
//
// Objective of one gain set (lower is better), averaged over the seeds:
//   flown:   w_q * mean RMS_q + w_mu * mean mu        (metrics (62)-(63))
//   crashed: 1 + the fraction of the flight span left when the vehicle first
//            touched the ground (or 2 when the state diverged)
// so that every crash scores worse than any flight, and a later crash better
// than an earlier one (a slope for the optimiser to follow out of the
// unstable region). A gain set is "flown" when no seed touched the ground
// between climb end and landing and mean RMS_q stays under a threshold.
//
// Robust tuning: over dispersed plants (TuneProblem::plants), each plant
// flown once per seed with the FC's model left nominal, the objective is
//   mean + risk_weight * p90
// of the flights' objectives above (crashes scored as above), a risk-aware
// score that a gain set brittle on a few airframes cannot hide in the mean.
// While more than a tenth of the flights crash, the p90 is a crash score
// and nearly flat: the mean then leads the search out of the crashes (a
// crash scores 1 to 2, any flight far less), and the p90 takes over once
// nine flights in ten fly.
// The plants, noise seeds and delay draws are drawn once and are the same
// in every evaluation (common random numbers): two gain sets are compared
// on the same airframes, so the search sees a smooth objective, not the
// sampling noise of a fresh draw.
//
// Each evaluation flies its flights in parallel; everything is seeded, so a
// tuning run is reproducible to the bit.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "xvert/ctrl/types.hpp"
#include "xvert/ranks/world.hpp"
#include "xvert/sim/delay_model.hpp"
#include "xvert/sim/dispersion.hpp"
#include "xvert/sim/experiment.hpp"

namespace xvert::hil {

// One searched parameter: a member of the controller's gains, with bounds.
// Gains are searched on a log scale (they span decades), the rest linearly.
struct TuneParam {
  std::string name;  // "bnc.k_ap.x", "indi.omega_sd", "indi.tau_cf", ...
  double lo = 0.0, hi = 0.0;
  bool log_scale = true;
  // How the start variants move it (TuneOptions::start_scales): +1 with the
  // scale (gains, increments, filter time constants), -1 against it (filter
  // cut-offs: a softer controller under delay also wants less filter lag).
  int start_scaling = +1;
};

// The searched parameters of each controller (issue: BNC K_ap, K_ad; NDI
// K_w, K_q; INDI K_w, K_q, omega_SD, lambda, tau_CF), every diagonal entry
// on its own, with bounds wide around the paper's simulation and HITL sets.
std::vector<TuneParam> DefaultTuneSpace(ctrl::ControllerKind kind);
// Parameter names known to ParamValue/SetParam; false for another name.
bool IsTuneParam(ctrl::ControllerKind kind, const std::string& name);
double ParamValue(const sim::GainPreset& g, const std::string& name);
void SetParam(sim::GainPreset* g, const std::string& name, double value);

// "name=lo:hi" overrides a parameter's bounds; throws std::invalid_argument
// with the reason on a bad string, an unknown name or lo > hi.
void OverrideBounds(ctrl::ControllerKind kind, const std::string& spec, std::vector<TuneParam>* space);

struct ObjectiveWeights {
  double rms_q = 1.0;
  double mu = 1.0;
};

struct Evaluation {
  double objective = 0.0;
  double rms_q_mean = 0.0;  // over the flights that flew (all of them when flown)
  double mu_mean = 0.0;
  int seeds = 0;            // flights: the seeds, or plants x seeds with dispersions
  int seeds_crashed = 0;    // ground contact in flight, or diverged
  bool flown = false;
  double min_height_in_flight_m = 0.0;  // lowest over the flights
  // Flights still on the ground when the climb should have ended (counted
  // in seeds_crashed too): on dispersed airframes, mostly too little thrust.
  int no_takeoff = 0;
  // The flights' objectives (each as scored above, crashes included):
  // their mean, 90th and 95th percentiles (Quantile, type 7); and the 95th
  // percentile of RMS_q over the flights that took off (a crash in flight
  // counting as +inf; +inf if none took off): the tracking of the airframes
  // that fly.
  double objective_mean = 0.0, objective_p90 = 0.0, objective_p95 = 0.0;
  double rms_q_p95 = 0.0;
};

struct TuneProblem {
  sim::LoadedExperiment experiment;  // vehicle, sensors, maneuver; its gains are the base
  ctrl::ControllerKind kind = ctrl::ControllerKind::kIndi;
  sim::DelayModel delay;
  std::vector<std::uint64_t> seeds{1, 2, 3, 4};
  std::uint64_t delay_seed = 7;
  // How the replayed commands take effect (arrival: at t_k + delay, inside
  // the step, as the real loop under arrival feels it) and the FC's own
  // step time on top of the link's delay.
  sim::ApplyMode apply = sim::ApplyMode::kArrival;
  sim::DelayModel fc_compute;
  ObjectiveWeights weights;
  double flown_rms_q_max = 0.05;  // mean RMS_q above this does not count as flown
  int threads = 0;                // 0: one per available core (in each rank)
  // The ranks an evaluation's flights are spread over (nullptr: this process
  // alone). Every rank runs the same search and gets the same objective, so
  // all take the same steps; under more than one rank the evaluation budget
  // alone ends the search (a time budget would end it at different
  // evaluations on different ranks).
  const ranks::World* world = nullptr;
  // Robust tuning (see the top): when `plants` is not empty, each is a
  // sample of `dispersions`, flown once per seed (noise seed
  // sim::SampleNoiseSeed(seed, plant index), delay draws seeded by
  // sim::SampleNoiseSeed(delay_seed, flight index)), and the objective is
  // mean + risk_weight * p90. A set counts as flown when at most
  // max_crash_fraction of the flights crashed after taking off and mean
  // RMS_q < flown_rms_q_max.
  sim::DispersionSet dispersions;
  std::vector<sim::PlantSample> plants;
  double risk_weight = 1.0;
  double max_crash_fraction = 0.0;
  // The airframes drawn but not flown: their hover throttle exceeded
  // max_hover_throttle (sim::PlantsThatHover; 0: none screened out).
  double max_hover_throttle = 0.0;
  std::vector<int> plants_set_aside;
};

// Flies `gains` over the problem's seeds under its delay (or under `delay`
// when given). Throws std::invalid_argument when the flight controller
// rejects the gains (the message names the parameter).
Evaluation Evaluate(const TuneProblem& p, const sim::GainPreset& gains, const sim::DelayModel* delay = nullptr);

struct TuneProgress {
  int evaluation = 0;
  int max_evaluations = 0;
  double objective = 0.0;
  double best = 0.0;
  double elapsed_s = 0.0;
  bool flown = false;
};

struct TuneOptions {
  std::vector<TuneParam> space;  // empty: DefaultTuneSpace(kind)
  int max_evaluations = 250;
  double xtol_rel = 1e-3;
  double max_seconds = 170.0;    // the 3 minutes, with a margin
  // Before the local search: the start and the start with every gain scaled
  // by these factors (see TuneParam::start_scaling) are flown, and the best
  // of them starts the search, so that a start that crashes under the delay
  // still leads somewhere.
  std::vector<double> start_scales{1.0, 0.5, 0.25, 0.125};
  // Further starts, flown beside those (clamped into the bounds): e.g. the
  // sets tuned for neighbouring delays, so that a chain of tunings over
  // several delays gives each delay the best set any of them found. Only
  // their tuned gains are read; every other key comes from the start.
  std::vector<sim::GainPreset> also_starts;
  // When none of those flew: this many quasi-random points (Halton) of the
  // whole box are flown too, and the best starts the search.
  int explore_points = 64;
  std::function<void(const TuneProgress&)> progress;
};

struct TuneResult {
  bool ok = false;
  std::string error;             // why not ok
  sim::GainPreset start_gains, best_gains;
  Evaluation start, best;        // under the problem's delay
  int evaluations = 0;
  double seconds = 0.0;
  std::string stop_reason;       // NLopt's
};

// Rounds every searched value to 4 significant digits (bounds respected)
// and scores the rounded set: that is what is written. Not ok, with a clear
// error and nothing written by the caller, when no evaluated gain set within
// the bounds flew the maneuver.
TuneResult Tune(const TuneProblem& p, const sim::GainPreset& start, const TuneOptions& o);

// The delay margin: for each constant delay in `delays_s`, the evaluation
// of `gains`; `margin_s` the largest delay of the list up to which every
// delay was flown (-1 when even the first was not).
struct MarginPoint {
  double delay_s = 0.0;
  Evaluation eval;
};
std::vector<MarginPoint> SweepDelay(const TuneProblem& p, const sim::GainPreset& gains,
                                    const std::vector<double>& delays_s, double* margin_s);

}  // namespace xvert::hil
