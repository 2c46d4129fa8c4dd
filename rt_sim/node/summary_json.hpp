// A latency distribution (SummaryPod) as one JSON object: count, min, p50,
// p90, p99, p99.9 and max in ns. The form of every distribution in the
// node's report and soak summaries.
#pragma once

#include <string>

#include "messages.hpp"

namespace xvert::sim::node {

std::string SummaryJson(const SummaryPod& s);

}  // namespace xvert::sim::node
