#include "xvert/rt/latency_json.hpp"

#include <cinttypes>
#include <cstdio>

namespace xvert::rt {

int FormatLatencyJson(char* buf, std::size_t size, const LatencySummary& s) {
  return std::snprintf(buf, size,
                       "{\"count\": %" PRIu64 ", \"min_ns\": %" PRId64 ", \"p50_ns\": %" PRId64 ", \"p90_ns\": %" PRId64
                       ", \"p99_ns\": %" PRId64 ", \"p999_ns\": %" PRId64 ", \"max_ns\": %" PRId64 "}",
                       s.count, s.min_ns, s.p50_ns, s.p90_ns, s.p99_ns, s.p999_ns, s.max_ns);
}

std::string LatencyJson(const LatencySummary& s) {
  char buf[256];
  const int n = FormatLatencyJson(buf, sizeof buf, s);
  return std::string(buf, static_cast<std::size_t>(n));
}

}  // namespace xvert::rt
