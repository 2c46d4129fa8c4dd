// --m0-time: the modelled Cortex-M0+ time of the firmware's per-datagram
// work (DecodeDownlink + Step + EncodeUplink) at each timed step of the
// benchmark flight, as controllers/firmware/m0_cycles.py writes it
// (build/firmware_cycles/m0_time_<controller>.csv): '#' lines "key,value"
// (controller, f_cpu_hz, every), a header, then "k,t_s,cycles,...", k = 0,
// every, 2 every, ... Frame n of a run (counted from its first frame) gets
// the time of row n / every, wrapping around after the last row.
//
// Each row's time is cycles * 1e9 / f_cpu_hz, rounded to the nanosecond.
// LoadM0Time allocates; StepNs() is real-time safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "xvert/rt/latency_histogram.hpp"

namespace xvert::emulator {

struct M0Time {
  std::string path;
  std::string controller;
  double f_cpu_hz = 0.0;
  std::uint64_t every = 0;
  std::vector<std::int64_t> step_ns;
  std::int64_t p50_ns = 0;
  std::int64_t max_ns = 0;
  bool enabled() const { return !step_ns.empty(); }
  // The modelled time of frame run_frame of a run (enabled() only).
  std::int64_t StepNs(std::uint64_t run_frame) const { return step_ns[(run_frame / every) % step_ns.size()]; }
};

// Reads the table at path; false with *err when it is not one.
bool LoadM0Time(const std::string& path, M0Time* t, std::string* err);

// What the start-up line says of the table (", + modelled M0+ time ..."; ""
// without one), at most 511 characters.
std::string M0TableNote(const M0Time& t);
// The stats JSON's "m0_time" line (null without a table).
std::string M0TableJson(const M0Time& t);
// The exit summary's note on the modelled times the replies waited for (""
// when none did).
std::string M0AppliedNote(const rt::LatencyHistogram& h);

}  // namespace xvert::emulator
