// The FC link over CAN (the two-sided message link, drivers/include/xvert/
// link/message_link.hpp, as hil_server/include/xvert/hil/fc_link.hpp names
// it; candump_recorder.hpp, can_replay.hpp):
//   - the replay of a candump log written without the project's code
//     (tests/link/data/replay_handwritten.log; its generator's docstring
//     lists the faults) classifies every exchange as the server would, with
//     the round trips known by construction, also through xvert_can_replay;
//   - a log the project writes (CandumpRecorder, fed from two threads as the
//     server's are) is read by can-utils' own log2asc and log2long and
//     replays to the exchanges that were recorded, classic and FD;
//   - opening the CAN link fails with one line where the kernel has no CAN,
//     and the whole server reports it; where vcan exists, a live exchange
//     over it between the server's side and the FC's, with kernel stamps and
//     its candump log (skipped here).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "xvert/hil/can_replay.hpp"
#include "xvert/hil/fc_link.hpp"
#include "xvert/hil/server.hpp"
#include "xvert/link/can_transport.hpp"
#include "xvert/link/candump_recorder.hpp"
#include "xvert/rt/clock.hpp"

namespace xvert::hil {
namespace {

const std::string kSrc = XVERT_SOURCE_DIR;
const std::string kHandLog = kSrc + "/tests/link/data/replay_handwritten.log";

std::string RunCommand(const std::string& cmd, int* status) {
  std::string out;
  std::FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) {
    *status = -1;
    return out;
  }
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int rc = pclose(p);
  *status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return out;
}

bool HaveTool(const std::string& name) {
  int status = 0;
  RunCommand("command -v " + name + " >/dev/null 2>&1", &status);
  return status == 0;
}

std::string TempPath(const std::string& stem) {
  return ::testing::TempDir() + "/" + stem + "_" + std::to_string(getpid());
}

CanReplayResult ReplayFile(const std::string& path, const CanReplayOptions& o) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  return ReplayCandump(in, path, o);
}

// --- The log written by hand -------------------------------------------------

TEST(CanReplay, HandWrittenLogGivesTheServersClassesAndKnownRoundTrips) {
  CanReplayOptions o;
  o.iface = "can0";
  o.monitor.late_after_ns = 5'000'000;
  o.monitor.lost_after_ns = 100'000'000;
  const CanReplayResult r = ReplayFile(kHandLog, o);
  EXPECT_EQ(r.bad_lines, 0u);
  EXPECT_EQ(r.other_iface, 1u);
  EXPECT_EQ(r.can.foreign_id, 1u);
  EXPECT_EQ(r.runs, 1u);
  EXPECT_EQ(r.downlinks, 39u);  // seq 20 never assembled
  EXPECT_EQ(r.uplink_decode_errors[static_cast<std::size_t>(link::DecodeError::kBadChecksum)], 1u);
  EXPECT_EQ(r.link.frames_sent, 39u);
  EXPECT_EQ(r.link.on_time, 33u);
  EXPECT_EQ(r.link.late, 2u);
  EXPECT_EQ(r.link.lost, 4u);
  EXPECT_EQ(r.link.outstanding, 0u);
  EXPECT_EQ(r.link.duplicate, 1u);
  EXPECT_EQ(r.link.out_of_order, 1u);
  EXPECT_EQ(r.link.after_loss + r.link.unknown + r.link.reboots, 0u);
  EXPECT_EQ(r.other_run, 0u);

  // Every frame sent is settled once, and the round trips are the ones the
  // log was written with.
  std::map<std::uint32_t, CanReplayExchange> by_seq;
  for (const CanReplayExchange& x : r.exchanges) EXPECT_TRUE(by_seq.emplace(x.seq, x).second) << "seq " << x.seq;
  EXPECT_EQ(by_seq.size(), 39u);
  const std::set<std::uint32_t> lost = {2, 12, 14, 16};
  for (const auto& [seq, x] : by_seq) {
    EXPECT_EQ(x.lost, lost.count(seq) == 1) << "seq " << seq;
    EXPECT_EQ(x.send_ns, 1700000000LL * 1000000000LL + std::int64_t{seq} * 5'000'000) << "seq " << seq;
    if (x.lost) continue;
    const std::int64_t rtt_us = seq == 3 ? 6000 : seq == 10 ? 10160 : 3500 + 100 * (seq % 5);
    EXPECT_EQ(x.rtt_ns, rtt_us * 1000) << "seq " << seq;
    EXPECT_EQ(x.fc_ns, 1'000'000) << "seq " << seq;
    EXPECT_EQ(x.cls, rtt_us > 5000 ? ReplyClass::kLate : ReplyClass::kOnTime) << "seq " << seq;
    EXPECT_EQ(x.out_of_order, seq == 10) << "seq " << seq;
    EXPECT_EQ(x.boot_id, 0xC0FFEE01u);
  }
  EXPECT_EQ(r.rtt.count, 35u);
  EXPECT_EQ(r.rtt.min_ns, 3'500'000);
  EXPECT_EQ(r.rtt.max_ns, 10'160'000);
  EXPECT_EQ(r.fc_time.min_ns, 1'000'000);
  EXPECT_EQ(r.fc_time.max_ns, 1'000'000);
  EXPECT_EQ(r.network.min_ns, 2'500'000);
}

TEST(CanReplay, ToolPrintsTheReportAndJsonAndFailsOnMalformedLines) {
  const std::string json = TempPath("replay.json"), csv = TempPath("replay.csv");
  int status = -1;
  const std::string out = RunCommand(std::string(XVERT_CAN_REPLAY) + " " + kHandLog + " --iface can0 --report-json " +
                                         json + " --latency-log " + csv + " 2>&1",
                                     &status);
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("frames sent 39: replies on time 33, late 2, lost 4, still outstanding 0; duplicates 1, "
                     "out of order 1"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("uplink reassembly:   complete 37, dropped incomplete 2, duplicate fragments 1, out of order "
                     "fragments 14"),
            std::string::npos)
      << out;
  std::ifstream j(json);
  std::stringstream js;
  js << j.rdbuf();
  EXPECT_NE(js.str().find("\"lost\": 4,"), std::string::npos) << js.str();
  EXPECT_NE(js.str().find("\"min_ns\": 3500000,"), std::string::npos) << js.str();
  std::ifstream c(csv);
  std::string line;
  int rows = 0, lost_rows = 0;
  std::getline(c, line);
  EXPECT_EQ(line.rfind("# xvert latency log v1; rig candump:", 0), 0u) << line;
  std::getline(c, line);
  EXPECT_EQ(line.rfind("run_id,seq,send_ns,rx_ns,rtt_ns", 0), 0u) << line;
  while (std::getline(c, line)) {
    ++rows;
    if (line.find(",lost,") != std::string::npos) ++lost_rows;
  }
  EXPECT_EQ(rows, 39);
  EXPECT_EQ(lost_rows, 4);

  const std::string bad = TempPath("bad.log");
  {
    std::ofstream b(bad);
    b << "(1700000000.000000) can0 120#00\n(1700000000.00001) can0 120#00\n";
  }
  const std::string bad_out = RunCommand(std::string(XVERT_CAN_REPLAY) + " " + bad + " 2>&1", &status);
  EXPECT_EQ(status, 1) << bad_out;
  EXPECT_NE(bad_out.find(bad + ":2: timestamp must have exactly 6 decimals"), std::string::npos) << bad_out;
  std::remove(json.c_str());
  std::remove(csv.c_str());
  std::remove(bad.c_str());
}

// --- A log the project writes ------------------------------------------------

// 100 exchanges through a CandumpRecorder, the downlink frames pushed by one
// thread and the reply frames by another, as the server's threads do; every
// 10th reply is never sent. Downlink k's frames at base + 5 ms k + 20 us i,
// its reply's last frame 400 us after the first downlink frame.
class RecorderLog : public ::testing::TestWithParam<bool> {};

TEST_P(RecorderLog, CanUtilsReadItAndItReplaysToTheRecordedExchanges) {
  const bool fd = GetParam();
  const std::string path = TempPath(fd ? "recorder_fd.log" : "recorder.log");
  std::string err;
  auto rec = link::CandumpRecorder::Open(path, "can0", &err);
  ASSERT_TRUE(rec) << err;
  constexpr int kExchanges = 100;
  constexpr std::int64_t kRttNs = 400'000;
  const std::int64_t base = rt::MonotonicNs() - 2'000'000'000;
  std::size_t frames_written = 0;
  const std::size_t down_n = link::CanFragmentCount(link::kDownlinkSize, fd);
  const std::size_t up_n = link::CanFragmentCount(link::kUplinkSize, fd);
  std::thread down([&] {
    for (int k = 0; k < kExchanges; ++k) {
      link::Downlink d{};
      d.run_id = 3;
      d.seq = static_cast<std::uint32_t>(k);
      d.sonar_m = 1.0f;
      std::uint8_t msg[link::kDownlinkSize];
      link::EncodeDownlink(d, msg, sizeof msg);
      link::CanFrame f[link::kCanMaxFragments];
      const std::size_t n = link::Fragment(msg, sizeof msg, 0x120, static_cast<std::uint8_t>(k & 7), fd, f, 16);
      for (std::size_t i = 0; i < n; ++i) rec->PushSent(f[i], base + k * 5'000'000 + std::int64_t(i) * 20'000);
    }
  });
  std::thread up([&] {
    for (int k = 0; k < kExchanges; ++k) {
      if (k % 10 == 9) continue;
      link::Uplink u{};
      u.run_id = 3;
      u.echo_seq = static_cast<std::uint32_t>(k);
      u.fc_proc_ns = 100'000;
      u.loop_counter = static_cast<std::uint32_t>(k);
      u.boot_id = 9;
      std::uint8_t msg[link::kUplinkSize];
      link::EncodeUplink(u, msg, sizeof msg);
      link::CanFrame f[link::kCanMaxFragments];
      const std::size_t n = link::Fragment(msg, sizeof msg, 0x121, static_cast<std::uint8_t>(k & 7), fd, f, 16);
      const std::int64_t last = base + k * 5'000'000 + kRttNs;
      for (std::size_t i = 0; i < n; ++i) rec->PushReceived(f[i], last - std::int64_t(n - 1 - i) * 20'000);
    }
  });
  down.join();
  up.join();
  rec->Finish();
  frames_written = kExchanges * down_n + (kExchanges - kExchanges / 10) * up_n;
  EXPECT_EQ(rec->lines(), frames_written);
  EXPECT_EQ(rec->dropped() + rec->failed(), 0u);

  CanReplayOptions o;
  const CanReplayResult r = ReplayFile(path, o);
  EXPECT_EQ(r.bad_lines, 0u);
  EXPECT_EQ(r.time_steps_back, 0u) << "the recorder writes in time order";
  EXPECT_EQ(r.frames, frames_written);
  EXPECT_EQ(r.link.frames_sent, std::uint64_t{kExchanges}) << FormatCanReplayReport(path, o, r);
  EXPECT_EQ(r.link.on_time, std::uint64_t{kExchanges - kExchanges / 10});
  // A frame is lost once the log runs 100 ms past it unanswered; the log
  // ends 95.4 ms after seq 89 was sent: 89 and 99 stay outstanding.
  EXPECT_EQ(r.link.lost + r.link.outstanding, std::uint64_t{kExchanges / 10});
  EXPECT_EQ(r.link.outstanding, 2u);
  EXPECT_EQ(RejectedFragments(r.can.downlink) + RejectedFragments(r.can.uplink), 0u);
  // Microsecond stamps: each round trip within 1 us of the recorded one.
  EXPECT_NEAR(double(r.rtt.min_ns), double(kRttNs), 1000.0);
  EXPECT_NEAR(double(r.rtt.max_ns), double(kRttNs), 1000.0);

  if (!HaveTool("log2asc") || !HaveTool("log2long")) {
    std::remove(path.c_str());
    GTEST_SKIP() << "can-utils' log2asc / log2long are not installed";
  }
  int status = -1;
  const std::string asc = RunCommand("log2asc -I " + path + " can0 2>&1", &status);
  EXPECT_EQ(status, 0) << asc;
  std::istringstream a(asc);
  std::string line;
  std::size_t asc_down = 0, asc_up = 0;
  while (std::getline(a, line)) {
    if (line.find(" 120 ") != std::string::npos) ++asc_down;
    if (line.find(" 121 ") != std::string::npos) ++asc_up;
  }
  EXPECT_EQ(asc_down, kExchanges * down_n) << asc.substr(0, 600);
  EXPECT_EQ(asc_up, (kExchanges - kExchanges / 10) * up_n);
  if (fd) {
    EXPECT_NE(asc.find("CANFD"), std::string::npos) << asc.substr(0, 600);
  }

  const std::string lng = RunCommand("log2long < " + path + " 2>&1", &status);
  EXPECT_EQ(status, 0) << lng.substr(0, 600);
  std::istringstream l(lng);
  std::size_t long_lines = 0;
  while (std::getline(l, line)) {
    if (line.find("can0") != std::string::npos) ++long_lines;
  }
  EXPECT_EQ(long_lines, frames_written) << lng.substr(0, 600);
  std::remove(path.c_str());
}

INSTANTIATE_TEST_SUITE_P(ClassicAndFd, RecorderLog, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& i) { return i.param ? "Fd" : "Classic"; });

// --- The live link ------------------------------------------------------------

TEST(FcLinkCan, OpenFailsWithOneLineAndTheServerReportsIt) {
  FcLinkConfig c;
  c.transport = FcTransport::kCan;
  c.can.interface = "xvnone0";
  std::string err;
  EXPECT_EQ(FcLink::Open(c, &err), nullptr);
  EXPECT_EQ(err.rfind("CAN xvnone0: ", 0), 0u) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
  c.can.base_id = 0x7FF;
  EXPECT_EQ(FcLink::Open(c, &err), nullptr);
  EXPECT_NE(err.find("base id 0x7FF"), std::string::npos) << err;

  ServerOptions o;
  o.transport = FcTransport::kCan;
  o.can.interface = "xvnone0";
  o.progress = false;
  const ServerResult r = RunServer(o, nullptr);
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error.rfind("FC link: CAN xvnone0: ", 0), 0u) << r.error;
}

TEST(FcLinkCan, LiveExchangesOverVcanWithKernelStampsAndACandumpLog) {
  std::string why;
  if (!link::CanSocketsAvailable(&why)) GTEST_SKIP() << "no AF_CAN in this kernel (" << why << "): run on a kernel with vcan";
  if (geteuid() != 0) GTEST_SKIP() << "creating a vcan interface needs root";
  const std::string ifname = "xvcan" + std::to_string(getpid() % 1000);
  if (std::system(("ip link add dev " + ifname + " type vcan 2>/dev/null && ip link set up " + ifname).c_str()) != 0)
    GTEST_SKIP() << "ip link add type vcan failed: the vcan module is not available";
  struct Cleanup {
    std::string name;
    ~Cleanup() { (void)std::system(("ip link del " + name + " 2>/dev/null").c_str()); }
  } cleanup{ifname};

  const std::string log = TempPath("live.log");
  FcLinkConfig c;
  c.transport = FcTransport::kCan;
  c.can.interface = ifname;
  c.candump_log_path = log;
  std::string err;
  auto server = FcLink::Open(c, &err);
  ASSERT_TRUE(server) << err;
  link::MessageLinkConfig fc_side = c;  // the FC's side of the same link, as the emulator opens it
  fc_side.side = link::LinkSide::kFc;
  fc_side.candump_log_path.clear();
  auto fc = link::MessageLink::Open(fc_side, &err);
  ASSERT_TRUE(fc) << err;

  constexpr int kExchanges = 20;
  int replies = 0, stamped = 0;
  for (int k = 0; k < kExchanges; ++k) {
    link::Downlink d{};
    d.run_id = 1;
    d.seq = static_cast<std::uint32_t>(k);
    d.sonar_m = 1.0f;
    d.send_time_ns = static_cast<std::uint64_t>(rt::MonotonicNs());
    std::uint8_t msg[link::kDownlinkSize];
    link::EncodeDownlink(d, msg, sizeof msg);
    ASSERT_TRUE(server->Send(msg, sizeof msg, d.seq));
    // The FC: one whole downlink, then the reply.
    std::uint8_t down[256];
    link::MessageLink::Message dm;
    bool got = false;
    for (int i = 0; i < 100 && !got; ++i) {
      if (fc->WaitReadable(10'000'000)) got = fc->Receive(down, sizeof down, &dm);
    }
    ASSERT_TRUE(got) << "downlink " << k << " never reassembled";
    ASSERT_EQ(dm.len, link::kDownlinkSize);
    EXPECT_EQ(std::memcmp(down, msg, sizeof msg), 0);
    link::Uplink u{};
    u.run_id = 1;
    u.echo_seq = d.seq;
    u.echo_send_time_ns = d.send_time_ns;
    u.boot_id = 5;
    std::uint8_t up[link::kUplinkSize];
    link::EncodeUplink(u, up, sizeof up);
    ASSERT_TRUE(fc->Send(up, sizeof up, d.seq));
    // The server: one whole reply.
    std::uint8_t rx[256];
    FcLink::Message m;
    bool reply = false;
    for (int i = 0; i < 100 && !reply; ++i) {
      if (server->WaitReadable(10'000'000)) reply = server->Receive(rx, sizeof rx, &m);
    }
    ASSERT_TRUE(reply) << "reply " << k;
    link::Uplink back{};
    ASSERT_EQ(link::DecodeUplink(rx, m.len, &back), link::DecodeError::kOk);
    EXPECT_EQ(back.echo_seq, d.seq);
    EXPECT_GE(m.rx_mono_ns, static_cast<std::int64_t>(d.send_time_ns));
    ++replies;
    if (m.kernel_timestamp) ++stamped;
  }
  EXPECT_EQ(replies, kExchanges);
  EXPECT_EQ(stamped, kExchanges);
  server->Finish();
  const FcLinkCounters counters = server->counters();
  EXPECT_EQ(counters.sent, std::uint64_t{kExchanges});
  EXPECT_EQ(counters.can.reassembly.complete, std::uint64_t{kExchanges});
  EXPECT_EQ(counters.rejected(), 0u);
  EXPECT_EQ(counters.can.log_lines, kExchanges * (14u + 12u));
  const link::MessageLinkCounters fc_counters = fc->counters();
  EXPECT_EQ(fc_counters.received, std::uint64_t{kExchanges});
  EXPECT_EQ(fc_counters.sent, std::uint64_t{kExchanges});
  EXPECT_EQ(fc_counters.can.reassembly.complete, std::uint64_t{kExchanges});
  EXPECT_EQ(fc_counters.rejected(), 0u);
  CanReplayOptions o;
  const CanReplayResult r = ReplayFile(log, o);
  EXPECT_EQ(r.link.frames_sent, std::uint64_t{kExchanges});
  EXPECT_EQ(r.link.on_time, std::uint64_t{kExchanges});
  std::remove(log.c_str());
}

}  // namespace
}  // namespace xvert::hil
