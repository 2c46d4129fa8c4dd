#include "xvert/rt/latency_json.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

namespace xvert::rt {
namespace {

TEST(LatencyJson, EveryFieldInItsOrder) {
  const LatencySummary s{12, -3, 50, 90, 99, 999, std::numeric_limits<std::int64_t>::max()};
  EXPECT_EQ(LatencyJson(s),
            "{\"count\": 12, \"min_ns\": -3, \"p50_ns\": 50, \"p90_ns\": 90, \"p99_ns\": 99, \"p999_ns\": 999, "
            "\"max_ns\": 9223372036854775807}");
}

TEST(LatencyJson, TheHistogramsEmptySummary) {
  EXPECT_EQ(LatencyJson(LatencyHistogram().Summary()),
            "{\"count\": 0, \"min_ns\": 0, \"p50_ns\": 0, \"p90_ns\": 0, \"p99_ns\": 0, \"p999_ns\": 0, \"max_ns\": 0}");
}

TEST(LatencyJson, FormatIntoASmallBufferTruncatesAndSaysTheLengthNeeded) {
  const LatencySummary s{1, 2, 3, 4, 5, 6, 7};
  const std::string whole = LatencyJson(s);
  char buf[16];
  const int n = FormatLatencyJson(buf, sizeof buf, s);
  EXPECT_EQ(static_cast<std::size_t>(n), whole.size());
  EXPECT_EQ(std::strlen(buf), sizeof buf - 1);
  EXPECT_EQ(std::string(buf), whole.substr(0, sizeof buf - 1));
}

}  // namespace
}  // namespace xvert::rt
