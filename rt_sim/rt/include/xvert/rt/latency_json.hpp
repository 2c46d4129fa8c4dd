// A latency distribution (LatencySummary) as one JSON object, the form of
// every distribution in the project's reports, JSON summaries and soak
// lines:
//
//   {"count": N, "min_ns": .., "p50_ns": .., "p90_ns": .., "p99_ns": ..,
//    "p999_ns": .., "max_ns": ..}
//
// FormatLatencyJson writes into a caller's buffer and allocates nothing (for
// writers that must not, e.g. the FC emulator's soak lines); LatencyJson is
// the same text as a string.
#pragma once

#include <cstddef>
#include <string>

#include "xvert/rt/latency_histogram.hpp"

namespace xvert::rt {

// Writes the object into buf (NUL-terminated, truncated to size - 1 bytes)
// and returns the length it needs, as snprintf does.
int FormatLatencyJson(char* buf, std::size_t size, const LatencySummary& s);

std::string LatencyJson(const LatencySummary& s);

}  // namespace xvert::rt
