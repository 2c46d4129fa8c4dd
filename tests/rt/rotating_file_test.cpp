#include "xvert/rt/rotating_file.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "xvert/rt/process_memory.hpp"

namespace xvert::rt {
namespace {

namespace fs = std::filesystem;

class RotatingFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("xvert_rotating_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = (dir_ / "log.csv").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  static std::vector<std::string> Lines(const std::string& path) {
    std::ifstream in(path);
    std::vector<std::string> out;
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
  }

  fs::path dir_;
  std::string path_;
};

constexpr const char* kPreamble = "# meta line\na,b\n";

std::string Row(int i) {
  char b[32];
  std::snprintf(b, sizeof b, "%06d,x\n", i);  // 9 bytes
  return b;
}

TEST_F(RotatingFileTest, RotatesBySizeKeepingEveryRowWithItsPreamble) {
  RotatingFile f;
  RotatingFile::Options o;
  o.path = path_;
  o.max_bytes = 16 + 9 * 10;  // the preamble and ten rows per file
  o.keep = 10;
  o.preamble = kPreamble;
  std::string err;
  ASSERT_TRUE(f.Open(o, &err)) << err;
  for (int i = 0; i < 35; ++i) ASSERT_TRUE(f.Write(Row(i).data(), Row(i).size()));
  f.Close();
  EXPECT_EQ(f.rotations(), 3u);
  // Oldest first: .3 .2 .1 and the current file; rows in order, none lost,
  // none split, every file headed by the preamble.
  int next = 0;
  for (int i = 3; i >= 0; --i) {
    const std::vector<std::string> lines = Lines(RotatingFile::RotatedName(path_, i));
    ASSERT_GE(lines.size(), 2u) << i;
    EXPECT_EQ(lines[0], "# meta line");
    EXPECT_EQ(lines[1], "a,b");
    EXPECT_LE(lines.size(), 12u);
    for (size_t k = 2; k < lines.size(); ++k) EXPECT_EQ(lines[k] + "\n", Row(next++));
  }
  EXPECT_EQ(next, 35);
  EXPECT_EQ(f.bytes_total(), 35u * 9u);
}

TEST_F(RotatingFileTest, KeepsOnlyTheNewestFiles) {
  RotatingFile f;
  RotatingFile::Options o;
  o.path = path_;
  o.max_bytes = 16 + 9 * 10;
  o.keep = 2;
  o.preamble = kPreamble;
  ASSERT_TRUE(f.Open(o, nullptr));
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(f.Write(Row(i).data(), Row(i).size()));
  f.Close();
  EXPECT_EQ(f.rotations(), 4u);
  EXPECT_TRUE(fs::exists(path_ + ".1"));
  EXPECT_TRUE(fs::exists(path_ + ".2"));
  EXPECT_FALSE(fs::exists(path_ + ".3"));
  // .2 holds rows 20-29, .1 30-39, the current file 40-49.
  EXPECT_EQ(Lines(path_ + ".2")[2] + "\n", Row(20));
  EXPECT_EQ(Lines(path_ + ".1")[2] + "\n", Row(30));
  EXPECT_EQ(Lines(path_).back() + "\n", Row(49));
}

TEST_F(RotatingFileTest, KeepZeroStartsAfreshAndNoLimitNeverRotates) {
  RotatingFile f;
  RotatingFile::Options o;
  o.path = path_;
  o.max_bytes = 16 + 9 * 10;
  o.keep = 0;
  o.preamble = kPreamble;
  ASSERT_TRUE(f.Open(o, nullptr));
  for (int i = 0; i < 25; ++i) ASSERT_TRUE(f.Write(Row(i).data(), Row(i).size()));
  f.Close();
  EXPECT_FALSE(fs::exists(path_ + ".1"));
  EXPECT_EQ(Lines(path_).size(), 2u + 5u);

  o.max_bytes = 0;
  ASSERT_TRUE(f.Open(o, nullptr));
  for (int i = 0; i < 1000; ++i) ASSERT_TRUE(f.Write(Row(i).data(), Row(i).size()));
  f.Close();
  EXPECT_EQ(f.rotations(), 0u);
  EXPECT_EQ(Lines(path_).size(), 1002u);
}

TEST_F(RotatingFileTest, RotatesByAge) {
  RotatingFile f;
  RotatingFile::Options o;
  o.path = path_;
  o.max_age_s = 0.05;
  o.keep = 3;
  o.preamble = kPreamble;
  ASSERT_TRUE(f.Open(o, nullptr));
  ASSERT_TRUE(f.Write(Row(0).data(), Row(0).size()));
  std::this_thread::sleep_for(std::chrono::milliseconds(80));
  ASSERT_TRUE(f.Write(Row(1).data(), Row(1).size()));
  f.Close();
  EXPECT_EQ(f.rotations(), 1u);
  EXPECT_EQ(Lines(path_ + ".1").back() + "\n", Row(0));
  EXPECT_EQ(Lines(path_).back() + "\n", Row(1));
}

TEST_F(RotatingFileTest, OpenFailsWithTheReason) {
  RotatingFile f;
  RotatingFile::Options o;
  o.path = (dir_ / "missing" / "log.csv").string();
  std::string err;
  EXPECT_FALSE(f.Open(o, &err));
  EXPECT_NE(err.find("missing/log.csv"), std::string::npos) << err;
  EXPECT_FALSE(f.Write("x\n", 2));
}

// A full disk, as the kernel reports it to a writer: RLIMIT_FSIZE makes a
// write past the limit fall short, then fail (EFBIG), as ENOSPC does.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    ::getrlimit(RLIMIT_FSIZE, &saved_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit r = saved_;
    r.rlim_cur = bytes;
    ::setrlimit(RLIMIT_FSIZE, &r);
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, old_handler_);
  }

 private:
  rlimit saved_{};
  void (*old_handler_)(int) = nullptr;
};

TEST_F(RotatingFileTest, AFullDiskLosesWholeRecordsCountedAndLeavesNoTornRow) {
  RotatingFile f;
  RotatingFile::Options o;
  o.path = path_;
  o.preamble = kPreamble;  // 16 bytes
  std::string err;
  ASSERT_TRUE(f.Open(o, &err)) << err;
  int ok = 0, lost = 0;
  {
    // Room for the preamble and 10 rows of 9 bytes, and 4 bytes of an 11th.
    FileSizeLimit limit(16 + 9 * 10 + 4);
    for (int i = 0; i < 20; ++i) (f.Write(Row(i).data(), Row(i).size()) ? ok : lost)++;
  }
  EXPECT_EQ(ok, 10);
  EXPECT_EQ(lost, 10);
  EXPECT_EQ(f.records_written(), 10u);
  EXPECT_EQ(f.records_lost(), 10u);
  EXPECT_EQ(f.records_on_disk(), 10u);
  EXPECT_NE(f.last_error().find("write failed"), std::string::npos) << f.last_error();
  // Room again: writing resumes where the file ends, on a record boundary.
  ASSERT_TRUE(f.Write(Row(20).data(), Row(20).size()));
  f.Close();
  const std::vector<std::string> lines = Lines(path_);
  ASSERT_EQ(lines.size(), 2u + 11u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(lines[static_cast<size_t>(2 + i)] + "\n", Row(i));
  EXPECT_EQ(lines.back() + "\n", Row(20));
  EXPECT_EQ(fs::file_size(path_), 16u + 9u * 11u);
}

TEST_F(RotatingFileTest, RecordsOnDiskLeaveOutTheFilesRotationDeleted) {
  RotatingFile f;
  RotatingFile::Options o;
  o.path = path_;
  o.max_bytes = 16 + 9 * 10;
  o.keep = 2;
  o.preamble = kPreamble;
  std::string err;
  ASSERT_TRUE(f.Open(o, &err)) << err;
  for (int i = 0; i < 45; ++i) ASSERT_TRUE(f.Write(Row(i).data(), Row(i).size()));
  // Files of 10, 10, 10, 10, 5 rows: the current one and two rotated kept.
  EXPECT_EQ(f.records_written(), 45u);
  EXPECT_EQ(f.records_on_disk(), 25u);
  f.Close();
  std::size_t rows = 0;
  for (int i = 0; i <= 2; ++i) rows += Lines(RotatingFile::RotatedName(path_, i)).size() - 2;
  EXPECT_EQ(rows, 25u);
}

TEST(ProcessMemory, SeesMemoryTouched) {
  const ProcessMemory before = ReadProcessMemory();
  ASSERT_GT(before.rss_kib, 0);
  ASSERT_GE(before.hwm_kib, before.rss_kib);
  std::vector<char> block(16 << 20);
  for (size_t i = 0; i < block.size(); i += 4096) block[i] = 1;
  const ProcessMemory after = ReadProcessMemory();
  EXPECT_GE(after.rss_kib - before.rss_kib, 15 * 1024) << before.rss_kib << " -> " << after.rss_kib;
  EXPECT_EQ(block[4096], 1);
}

}  // namespace
}  // namespace xvert::rt
