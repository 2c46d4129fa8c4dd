// rt::SoakLines: the soak summaries' one JSON Lines writer. Window counts are
// differences since the previous summary, the run's are cumulative; arrays,
// distributions, head and total-only members and a tail each land where the
// form says; a line that cannot be written is counted, never torn silently;
// Write allocates nothing.
#include "xvert/rt/soak_lines.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "xvert/rt/latency_json.hpp"

namespace xvert::rt {
namespace {

namespace fs = std::filesystem;

constexpr std::int64_t kS = 1'000'000'000;

class SoakLinesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("xvert_soak_lines_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    path_ = (dir_ / "s.jsonl").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::vector<std::string> Lines() const {
    std::ifstream in(path_);
    std::vector<std::string> out;
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
  }
  // The text of object `key` of line (its braces included).
  static std::string Object(const std::string& line, const std::string& key) {
    const std::size_t at = line.find("\"" + key + "\": {");
    if (at == std::string::npos) return {};
    std::size_t i = line.find('{', at);
    int depth = 0;
    for (std::size_t j = i; j < line.size(); ++j) {
      depth += line[j] == '{' ? 1 : line[j] == '}' ? -1 : 0;
      if (depth == 0) return line.substr(i, j - i + 1);
    }
    return {};
  }

  fs::path dir_;
  std::string path_;
};

TEST_F(SoakLinesTest, WindowsAreDifferencesTheTotalsCumulative) {
  SoakLines s("proc");
  std::string error;
  ASSERT_TRUE(s.Open(path_, &error)) << error;
  s.Start(10 * kS);
  std::uint64_t a = 100, b = 7;
  std::array<std::uint64_t, 3> hist{1, 2, 3};
  LatencyHistogram w, t;
  const auto write = [&](bool final_window, std::int64_t now) {
    const SoakCount counts[] = {{"a", &a}, {"hist", hist.data(), 3}, {"b", &b}};
    const SoakDistribution dists[] = {{"rtt", w.Summary(), t.Summary()}};
    const SoakNumber head[] = {{"jitter_ns", 12.5}};
    const SoakNumber total_only[] = {{"outstanding", 4}};
    return s.Write(final_window, now, counts, dists, head, total_only, "\"extra\": {\"k\": 1}");
  };
  w.Record(1000);
  t.Record(1000);
  EXPECT_DOUBLE_EQ(s.window_s(40 * kS), 30.0);
  ASSERT_TRUE(write(false, 40 * kS));
  a = 160;
  b = 7;
  hist = {4, 2, 10};
  w.Reset();
  w.Record(5000);
  t.Record(5000);
  ASSERT_TRUE(write(true, 70 * kS));
  EXPECT_EQ(s.index(), 2u);
  s.Close();

  const std::vector<std::string> lines = Lines();
  ASSERT_EQ(lines.size(), 2u);
  const std::string& l0 = lines[0];
  EXPECT_EQ(l0.rfind("{\"process\": \"proc\", \"type\": \"summary\", \"index\": 0, \"final\": false, ", 0), 0u) << l0;
  EXPECT_NE(l0.find("\"elapsed_s\": 30, \"window_s\": 30, \"rss_kib\": "), std::string::npos) << l0;
  EXPECT_NE(l0.find("\"jitter_ns\": 12.5"), std::string::npos);
  EXPECT_EQ(Object(l0, "extra"), "{\"k\": 1}");
  const std::string& l1 = lines[1];
  EXPECT_NE(l1.find("\"index\": 1, \"final\": true"), std::string::npos);
  EXPECT_NE(l1.find("\"elapsed_s\": 60, \"window_s\": 30"), std::string::npos);
  EXPECT_EQ(Object(l1, "window"),
            "{\"a\": 60, \"hist\": [3, 0, 7], \"b\": 0, \"rtt\": " + LatencyJson(w.Summary()) + "}");
  EXPECT_EQ(Object(l1, "total"), "{\"a\": 160, \"hist\": [4, 2, 10], \"b\": 7, \"outstanding\": 4, \"rtt\": " +
                                     LatencyJson(t.Summary()) + "}");
  EXPECT_EQ(Object(l0, "window"), "{\"a\": 100, \"hist\": [1, 2, 3], \"b\": 7, \"rtt\": " +
                                      LatencyJson(LatencySummary{1, 1000, 1000, 1000, 1000, 1000, 1000}) + "}");
  EXPECT_EQ(s.lines_lost(), 0u);
}

TEST_F(SoakLinesTest, PutWritesWholeLinesAndNothingWithoutAFile) {
  SoakLines none("proc");
  std::string error;
  ASSERT_TRUE(none.Open("", &error));
  EXPECT_FALSE(none.is_open());
  none.Put("x\n", 2);
  std::uint64_t n = 1;
  const SoakCount counts[] = {{"n", &n}};
  EXPECT_TRUE(none.Write(false, 0, counts, {}));
  EXPECT_EQ(none.index(), 1u);  // the live line's numbering goes on without a file
  EXPECT_EQ(none.lines_lost(), 0u);

  SoakLines s("proc");
  ASSERT_TRUE(s.Open(path_, &error));
  const std::string rep = "{\"type\": \"repetition\", \"repetition\": 3}\n";
  s.Put(rep.data(), rep.size());
  s.Close();
  EXPECT_EQ(Lines(), std::vector<std::string>{rep.substr(0, rep.size() - 1)});
}

TEST_F(SoakLinesTest, AnUnopenablePathSaysWhy) {
  SoakLines s("proc");
  std::string error;
  EXPECT_FALSE(s.Open((dir_ / "no" / "such" / "dir.jsonl").string(), &error));
  EXPECT_NE(error.find("cannot open for writing"), std::string::npos);
}

TEST_F(SoakLinesTest, LinesThatCannotBeWrittenAreCounted) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full on this machine";
  SoakLines s("proc");
  std::string error;
  ASSERT_TRUE(s.Open("/dev/full", &error)) << error;
  std::uint64_t n = 0;
  const SoakCount counts[] = {{"n", &n}};
  for (int i = 0; i < 5; ++i) {
    ++n;
    EXPECT_TRUE(s.Write(false, i * kS, counts, {}));
  }
  s.Put("x\n", 2);
  EXPECT_EQ(s.lines_lost(), 6u);
  EXPECT_EQ(s.index(), 5u);
}

TEST_F(SoakLinesTest, TooManyCountersOrTooLongALineWritesNothing) {
  SoakLines s("proc");
  std::string error;
  ASSERT_TRUE(s.Open(path_, &error));
  std::vector<std::uint64_t> many(SoakLines::kMaxCounters + 1, 1);
  const SoakCount too_many[] = {{"many", many.data(), static_cast<int>(many.size())}};
  EXPECT_FALSE(s.Write(false, kS, too_many, {}));
  const std::string name(SoakLines::kLineBytes, 'x');
  std::uint64_t one = 1;
  const SoakCount long_name[] = {{name.c_str(), &one}};
  EXPECT_FALSE(s.Write(false, kS, long_name, {}));
  EXPECT_EQ(s.index(), 0u);
  s.Close();
  EXPECT_TRUE(Lines().empty());
}

TEST_F(SoakLinesTest, WriteAllocatesNothingWithTheCallersBuffer) {
  static char buffer[8192];
  SoakLines s("proc");
  std::string error;
  ASSERT_TRUE(s.Open(path_, &error, buffer, sizeof buffer));
  std::uint64_t a = 0;
  std::array<std::uint64_t, 16> hist{};
  LatencyHistogram w;
  std::uint64_t allocations = 0;
  {
    test_support::AllocationCounter counter;
    for (int i = 0; i < 50; ++i) {
      a += 3;
      hist[static_cast<std::size_t>(i % 16)] += 1;
      w.Record(1000 + i);
      const SoakCount counts[] = {{"a", &a}, {"hist", hist.data(), 16}};
      const SoakDistribution dists[] = {{"d", w.Summary(), w.Summary()}};
      const SoakNumber head[] = {{"x", 1.5}};
      s.Write(i == 49, i * kS, counts, dists, head);
    }
    allocations = counter.allocations();
  }
  EXPECT_EQ(allocations, 0u);
  s.Close();
  EXPECT_EQ(Lines().size(), 50u);
}

}  // namespace
}  // namespace xvert::rt
