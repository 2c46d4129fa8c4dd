#include "xvert/hil/report_text.hpp"

#include <cinttypes>
#include <cstdio>
#include <sstream>

namespace xvert::hil {

std::string LatencyLine(const char* name, const rt::LatencySummary& s) {
  char b[256];
  std::snprintf(b, sizeof b, "  %-44s n %7" PRIu64 "  min %8.1f  p50 %8.1f  p90 %8.1f  p99 %8.1f  p99.9 %8.1f  max %9.1f\n",
                name, s.count, double(s.min_ns) * 1e-3, double(s.p50_ns) * 1e-3, double(s.p90_ns) * 1e-3,
                double(s.p99_ns) * 1e-3, double(s.p999_ns) * 1e-3, double(s.max_ns) * 1e-3);
  return b;
}

std::string ReassemblyText(const link::Reassembler::Counters& c) {
  std::ostringstream os;
  os << "complete " << c.complete << ", dropped incomplete " << c.dropped_incomplete << ", duplicate fragments "
     << c.duplicate_fragments << ", out of order fragments " << c.out_of_order_fragments << ", bad header "
     << c.bad_header << ", wrong length " << c.wrong_length;
  return os.str();
}

std::string ReassemblyJson(const link::Reassembler::Counters& c) {
  std::ostringstream os;
  os << "{\"complete\": " << c.complete << ", \"dropped_incomplete\": " << c.dropped_incomplete
     << ", \"duplicate_fragments\": " << c.duplicate_fragments << ", \"out_of_order_fragments\": "
     << c.out_of_order_fragments << ", \"bad_header\": " << c.bad_header << ", \"wrong_length\": " << c.wrong_length
     << "}";
  return os.str();
}

}  // namespace xvert::hil
