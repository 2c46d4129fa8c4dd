#include "summary_json.hpp"

#include <sstream>

namespace xvert::sim::node {

std::string SummaryJson(const SummaryPod& s) {
  std::ostringstream os;
  os << "{\"count\": " << s.count << ", \"min_ns\": " << s.min_ns << ", \"p50_ns\": " << s.p50_ns
     << ", \"p90_ns\": " << s.p90_ns << ", \"p99_ns\": " << s.p99_ns << ", \"p999_ns\": " << s.p999_ns
     << ", \"max_ns\": " << s.max_ns << "}";
  return os.str();
}

}  // namespace xvert::sim::node
