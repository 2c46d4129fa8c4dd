// xvert_batch's Monte Carlo and mismatch-sweep modes: the dispersed plants
// flown by every controller (--dispersions FILE --samples N), the FC's model
// scaled against the plant's (--sweep-fc-scale PARAM:LO:HI:N), or both; the
// tables, CSV files and plots of rt_sim/README.md, "Monte Carlo".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "xvert/ranks/world.hpp"
#include "xvert/sim/experiment.hpp"

namespace xvert::batch {

struct CampaignOptions {
  std::string root;              // the source tree (plot scripts)
  std::string out_dir;
  std::string dispersions_path;  // empty: the nominal plant only
  int samples = 0;
  std::uint64_t seed = 1;
  int sample_index = -1;         // >= 0: fly only this sample, recorded (its time series and plots)
  std::string sweep_spec;        // empty: no sweep
  unsigned threads = 0;          // 0: one per core
  bool noise = true;
  bool plots = true;
  std::vector<ctrl::ControllerKind> kinds;
  sim::SilSetup path;            // the command path of every flight (delay, FC compute, apply)
  // The ranks the flights are spread over (nullptr: this process alone).
  // Every rank flies its block; only the root prints and writes.
  const ranks::World* world = nullptr;
};

// Exit status: 0, or 2 on bad input (one line on stderr).
int RunCampaign(const sim::LoadedExperiment& e, const sim::ExperimentConfig& cfg, const CampaignOptions& o);

}  // namespace xvert::batch
