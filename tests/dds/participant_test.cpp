// xvert::dds::Participant: the QoS file, delivery, partitions, transient
// local statistics, and the reader's timed wait and wake-up. Each test runs in
// its own process under ctest, on domain 100 + pid % 100, so that parallel
// runs do not see each other.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "xvert/dds/participant.hpp"

namespace xvert::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;
namespace frtps = eprosima::fastrtps::rtps;
using Duration = eprosima::fastrtps::Duration_t;
using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;
using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

const std::string kQosFile = std::string(XVERT_SOURCE_DIR) + "/config/dds/xvert_qos.xml";
constexpr milliseconds kMatchTimeout{3000};

int TestDomain() { return 100 + static_cast<int>(getpid() % 100); }

// A partition of its own per test, in case the tests share a process.
std::string TestPartition() {
  return std::string("xvert_test_") + ::testing::UnitTest::GetInstance()->current_test_info()->name();
}

DdsConfig Config(const std::string& partition, bool from_file) {
  DdsConfig c;
  c.domain_id = TestDomain();
  c.partition = partition;
  c.qos_file = from_file ? kQosFile : "";
  c.participant_name = "xvert_test";
  return c;
}

std::unique_ptr<Participant> MustCreate(const DdsConfig& c) {
  std::string err;
  auto p = Participant::Create(c, &err);
  EXPECT_NE(p, nullptr) << err;
  return p;
}

msg::SensorFrame Frame(std::uint64_t seq) {
  msg::SensorFrame f;
  f.run_id(0xC0FFEEu);
  f.seq(seq);
  f.sim_time_s(static_cast<double>(seq) * 0.005);
  f.send_mono_ns(1'000'000'000ULL + seq);
  const float s = static_cast<float>(seq);
  f.acc_mps2({s, -s, 9.81f});
  f.gyr_radps({0.1f * s, 0.2f, -0.3f});
  f.sonar_m(1.5f + s);
  f.sonar_timeout(seq % 2 == 1);
  f.u_ref_mps(2.0f);
  f.w_ref_radps({0.0f, 0.5f, -s});
  f.pd_ref_m(-1.0f - s);
  f.q_ref({0.70710678f, 0.0f, 0.70710678f, s});
  return f;
}

double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// --- The QoS file ----------------------------------------------------------

// The values are those of the built-in QoS (participant.cpp); the behaviour
// tests below run with both.
TEST(QosFile, LoadsWithTheExpectedValues) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  ASSERT_EQ(factory->load_XML_profiles_file(kQosFile), ReturnCode_t::RETCODE_OK);

  fdds::DomainParticipantQos pq;
  ASSERT_EQ(factory->get_participant_qos_from_profile("xvert_participant", pq), ReturnCode_t::RETCODE_OK);
  const auto& d = pq.wire_protocol().builtin.discovery_config;
  EXPECT_EQ(d.leaseDuration, Duration(10, 0));
  EXPECT_EQ(d.leaseDuration_announcementperiod, Duration(2, 0));
  EXPECT_EQ(d.initial_announcements.count, 5u);
  EXPECT_EQ(d.initial_announcements.period, Duration(0, 100'000'000));

  // Endpoint profiles are read through a publisher and a subscriber.
  fdds::DomainParticipant* p = factory->create_participant(static_cast<fdds::DomainId_t>(TestDomain()), pq);
  ASSERT_NE(p, nullptr);
  fdds::Publisher* pub = p->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  fdds::Subscriber* sub = p->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  ASSERT_NE(pub, nullptr);
  ASSERT_NE(sub, nullptr);

  fdds::DataWriterQos w;
  fdds::DataReaderQos r;
  ASSERT_EQ(pub->get_datawriter_qos_from_profile("periodic", w), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(w.reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(w.reliability().max_blocking_time, Duration(0, 1'000'000));
  EXPECT_EQ(w.durability().kind, fdds::VOLATILE_DURABILITY_QOS);
  EXPECT_EQ(w.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(w.history().depth, 1);
  EXPECT_EQ(w.publish_mode().kind, fdds::SYNCHRONOUS_PUBLISH_MODE);
  EXPECT_EQ(w.endpoint().history_memory_policy, frtps::PREALLOCATED_MEMORY_MODE);
  EXPECT_EQ(w.resource_limits().extra_samples, 100);
  ASSERT_EQ(sub->get_datareader_qos_from_profile("periodic", r), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(r.reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(r.durability().kind, fdds::VOLATILE_DURABILITY_QOS);
  EXPECT_EQ(r.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(r.history().depth, 1);
  EXPECT_EQ(r.endpoint().history_memory_policy, frtps::PREALLOCATED_MEMORY_MODE);

  ASSERT_EQ(pub->get_datawriter_qos_from_profile("stats", w), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(w.reliability().max_blocking_time, Duration(0, 10'000'000));
  EXPECT_EQ(w.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(w.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(w.history().depth, 1);
  EXPECT_EQ(w.publish_mode().kind, fdds::SYNCHRONOUS_PUBLISH_MODE);
  EXPECT_EQ(w.endpoint().history_memory_policy, frtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE);
  EXPECT_EQ(w.resource_limits().extra_samples, 1);  // the default
  ASSERT_EQ(sub->get_datareader_qos_from_profile("stats", r), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(r.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(r.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(r.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(r.history().depth, 1);
  EXPECT_EQ(r.endpoint().history_memory_policy, frtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE);

  EXPECT_EQ(p->delete_contained_entities(), ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(factory->delete_participant(p), ReturnCode_t::RETCODE_OK);

  // And the wrapper takes it.
  EXPECT_NE(MustCreate(Config(TestPartition(), true)), nullptr);
}

// --- Bad configuration: one-line errors, no participant --------------------

TEST(ParticipantConfig, RejectsBadInputWithAOneLineError) {
  std::string err;
  DdsConfig c = Config(TestPartition(), false);
  c.domain_id = 233;
  EXPECT_EQ(Participant::Create(c, &err), nullptr);
  EXPECT_NE(err.find("domain id 233"), std::string::npos) << err;

  c = Config(TestPartition(), false);
  c.initial_peers = {"10.0.0.300"};
  EXPECT_EQ(Participant::Create(c, &err), nullptr);
  EXPECT_NE(err.find("10.0.0.300"), std::string::npos) << err;
  c.initial_peers = {"10.0.0.2:70000"};
  EXPECT_EQ(Participant::Create(c, &err), nullptr);
  EXPECT_NE(err.find("port"), std::string::npos) << err;

  c = Config(TestPartition(), false);
  c.qos_file = "/nonexistent/xvert_qos.xml";
  EXPECT_EQ(Participant::Create(c, &err), nullptr);
  EXPECT_NE(err.find("/nonexistent/xvert_qos.xml"), std::string::npos) << err;
  EXPECT_EQ(err.find('\n'), std::string::npos) << err;
}

// --- Partition names ---------------------------------------------------------

TEST(PartitionName, RigNamesAreValid) {
  for (const char* ok : {"xvert", "xvert_rig0", "hitl_12345_678", "rig-2.lab/bench:a", "A", "x@y+z=1,2;3~%"}) {
    EXPECT_EQ(PartitionError(ok), "") << ok;
  }
  EXPECT_EQ(PartitionError(std::string(kMaxPartitionLength, 'p')), "");
}

struct BadPartition {
  std::string value;
  std::string says;  // a word the error must contain
};

class PartitionNameBad : public ::testing::TestWithParam<BadPartition> {};

TEST_P(PartitionNameBad, IsRefusedWithOneLineNamingTheValue) {
  const BadPartition& b = GetParam();
  const std::string why = PartitionError(b.value);
  ASSERT_FALSE(why.empty()) << "accepted: '" << b.value << "'";
  EXPECT_NE(why.find(b.says), std::string::npos) << why;
  EXPECT_EQ(why.find('\n'), std::string::npos) << why;
  // Printable values are quoted as given.
  if (!b.value.empty() && b.value.size() <= kMaxPartitionLength &&
      b.value.find_first_of("\t\n\r\x01\x7f\xc3") == std::string::npos) {
    EXPECT_NE(why.find("'" + b.value + "'"), std::string::npos) << why;
  }
  // And Participant::Create refuses it before touching DDS, with the same line.
  DdsConfig c = Config("unused", false);
  c.partition = b.value;
  std::string err;
  EXPECT_EQ(Participant::Create(c, &err), nullptr);
  EXPECT_EQ(err, why);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, PartitionNameBad,
    ::testing::Values(BadPartition{"", "empty"}, BadPartition{"*", "'*'"}, BadPartition{"rig*", "'*'"},
                      BadPartition{"rig?", "'?'"}, BadPartition{"rig[01]", "'['"}, BadPartition{"rig]", "']'"},
                      BadPartition{"rig\\0", "'\\'"}, BadPartition{"rig 0", "whitespace"},
                      BadPartition{"rig\t0", "whitespace"}, BadPartition{"rig0\n", "whitespace"},
                      BadPartition{"rig\x01", "control"}, BadPartition{"rig\x7f", "control"},
                      BadPartition{"rig\xc3\xa9", "non-ASCII"},
                      BadPartition{std::string(kMaxPartitionLength + 1, 'p'), "at most 64"}),
    [](const ::testing::TestParamInfo<BadPartition>& i) { return "case" + std::to_string(i.index); });

// --- Delivery, with the built-in QoS and with the file's -------------------

class QosSource : public ::testing::TestWithParam<bool> {};  // true: xvert_qos.xml

TEST_P(QosSource, PeriodicDeliversInOrderWithContentIntact) {
  const DdsConfig c = Config(TestPartition(), GetParam());
  auto pub = MustCreate(c);
  auto sub = MustCreate(c);
  ASSERT_TRUE(pub && sub);
  std::string err;
  auto w = pub->MakeWriter<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kPeriodic, &err);
  ASSERT_NE(w, nullptr) << err;
  auto r = sub->MakeReader<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kPeriodic, &err);
  ASSERT_NE(r, nullptr) << err;
  ASSERT_TRUE(w->WaitForMatch(1, kMatchTimeout));
  ASSERT_TRUE(r->WaitForMatch(1, kMatchTimeout));
  EXPECT_EQ(w->matched(), 1);
  EXPECT_EQ(r->matched(), 1);

  // Keep last 1: one sample in flight at a time, as at 200 Hz.
  msg::SensorFrame got;
  for (std::uint64_t k = 0; k < 100; ++k) {
    const msg::SensorFrame sent = Frame(k);
    ASSERT_TRUE(w->Write(sent)) << k;
    ASSERT_TRUE(r->WaitTake(&got, milliseconds(1000))) << "sample " << k << " not delivered";
    ASSERT_EQ(got.seq(), k);
    ASSERT_TRUE(got == sent) << "sample " << k << " changed on the way";
  }
  EXPECT_FALSE(r->Take(&got));
  EXPECT_EQ(r->LostSamples(), 0u);
}

TEST_P(QosSource, StatsReachAReaderCreatedAfterTheWrite) {
  const DdsConfig c = Config(TestPartition(), GetParam());
  auto pub = MustCreate(c);
  ASSERT_NE(pub, nullptr);
  std::string err;
  auto w = pub->MakeWriter<msg::LoopStats>(msg::topic::kLoopStats, Qos::kStats, &err);
  ASSERT_NE(w, nullptr) << err;
  msg::LoopStats s;
  s.steps(41);
  ASSERT_TRUE(w->Write(s));
  s.steps(42);  // keep last 1: only this one is kept for late joiners
  s.rate_hz(200.0);
  ASSERT_TRUE(w->Write(s));

  auto sub = MustCreate(c);
  ASSERT_NE(sub, nullptr);
  auto r = sub->MakeReader<msg::LoopStats>(msg::topic::kLoopStats, Qos::kStats, &err);
  ASSERT_NE(r, nullptr) << err;
  msg::LoopStats got;
  ASSERT_TRUE(r->WaitTake(&got, kMatchTimeout)) << "the late reader got nothing";
  EXPECT_EQ(got.steps(), 42u);
  EXPECT_EQ(got.rate_hz(), 200.0);
  EXPECT_FALSE(r->WaitTake(&got, milliseconds(200))) << "KEEP_LAST 1 should keep one sample only";
}

INSTANTIATE_TEST_SUITE_P(BuiltinAndFile, QosSource, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& i) { return i.param ? "File" : "Builtin"; });

// --- Partitions -------------------------------------------------------------

TEST(Partition, AReaderInAnotherPartitionReceivesNothing) {
  const std::string part = TestPartition();
  auto pub = MustCreate(Config(part, false));
  auto same = MustCreate(Config(part, false));
  auto other = MustCreate(Config(part + "_other", false));
  ASSERT_TRUE(pub && same && other);
  std::string err;
  auto w = pub->MakeWriter<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kPeriodic, &err);
  auto r_same = same->MakeReader<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kPeriodic, &err, 100);
  auto r_other = other->MakeReader<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kPeriodic, &err, 100);
  ASSERT_TRUE(w && r_same && r_other) << err;
  ASSERT_TRUE(w->WaitForMatch(1, kMatchTimeout));
  ASSERT_TRUE(r_same->WaitForMatch(1, kMatchTimeout));

  msg::SensorFrame got;
  for (std::uint64_t k = 0; k < 10; ++k) {
    ASSERT_TRUE(w->Write(Frame(k)));
    ASSERT_TRUE(r_same->WaitTake(&got, milliseconds(1000)));
  }
  EXPECT_FALSE(r_other->WaitTake(&got, milliseconds(200)));
  EXPECT_EQ(r_other->matched(), 0);
  EXPECT_EQ(w->matched(), 1);
}

// --- Which reader a writer has paired with ----------------------------------

std::string Hex(const std::array<std::uint8_t, 16>& g, std::size_t n) {
  std::string s;
  char b[3];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(b, sizeof b, "%02x", g[i]);
    s += b;
  }
  return s;
}

// The server's command writer, a monitor reading commands and a simulator
// whose frames the server takes: WaitForReaderOf(the frame's writer) is
// true only while the simulator's own command reader is matched, whatever
// else the writer has matched.
TEST(WaitForReaderOf, WaitsForAReaderOfThatParticipantOnly) {
  const std::string part = TestPartition();
  auto server = MustCreate(Config(part, false));
  auto monitor = MustCreate(Config(part, false));
  auto sim = MustCreate(Config(part, false));
  ASSERT_TRUE(server && monitor && sim);
  std::string err;
  auto commands = server->MakeWriter<msg::ActuatorCommand>(msg::topic::kActuatorCommand, Qos::kLockstep, &err);
  auto frames_in = server->MakeReader<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kLockstep, &err);
  auto watching = monitor->MakeReader<msg::ActuatorCommand>(msg::topic::kActuatorCommand, Qos::kLockstep, &err);
  auto frames_out = sim->MakeWriter<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kLockstep, &err);
  ASSERT_TRUE(commands && frames_in && watching && frames_out) << err;
  ASSERT_TRUE(commands->WaitForMatch(1, kMatchTimeout));
  ASSERT_TRUE(frames_out->WaitForMatch(1, kMatchTimeout));
  ASSERT_TRUE(frames_out->Write(Frame(1)));
  std::array<std::uint8_t, 16> writer{};
  msg::SensorFrame got;
  const auto until = Clock::now() + kMatchTimeout;
  bool taken = false;
  while (!taken && Clock::now() < until) {
    taken = frames_in->TakeWithWriter(&got, &writer);
    if (!taken) std::this_thread::sleep_for(milliseconds(5));
  }
  ASSERT_TRUE(taken);
  EXPECT_EQ(got.seq(), 1u);
  EXPECT_EQ(Hex(writer, 12), sim->GuidPrefix());

  // Only the monitor's reader: matched, but not the simulator's.
  EXPECT_EQ(commands->matched(), 1);
  const auto t0 = Clock::now();
  EXPECT_FALSE(commands->WaitForReaderOf(writer, milliseconds(300)));
  EXPECT_GE(Clock::now() - t0, milliseconds(300));

  auto mine = sim->MakeReader<msg::ActuatorCommand>(msg::topic::kActuatorCommand, Qos::kLockstep, &err);
  ASSERT_TRUE(mine) << err;
  EXPECT_TRUE(commands->WaitForReaderOf(writer, kMatchTimeout));
  EXPECT_EQ(commands->matched(), 2);
  std::vector<std::string> both = {monitor->GuidPrefix(), sim->GuidPrefix()};
  std::sort(both.begin(), both.end());
  EXPECT_EQ(commands->MatchedParticipants(), both);

  // Gone again: the writer says so.
  mine.reset();
  const auto until_gone = Clock::now() + kMatchTimeout;
  while (commands->matched() > 1 && Clock::now() < until_gone) std::this_thread::sleep_for(milliseconds(10));
  ASSERT_EQ(commands->matched(), 1);
  EXPECT_FALSE(commands->WaitForReaderOf(writer, milliseconds(100)));
}

// --- A lab: one watcher, several rigs ----------------------------------------

TEST(RigName, ValidAndInvalidNames) {
  for (const char* ok : {"loopback", "rig_1", "bench-2.lab", "A"}) EXPECT_EQ(RigNameError(ok), "") << ok;
  EXPECT_EQ(RigNameError(std::string(kMaxRigNameLength, 'r')), "");
  for (const char* bad : {"", "lab/rig1", "rig 1", "rig;1", "rig=1", "r\xc3\xa9"}) {
    const std::string why = RigNameError(bad);
    EXPECT_NE(why, "") << "accepted: '" << bad << "'";
    EXPECT_EQ(why.find('\n'), std::string::npos) << why;
  }
  EXPECT_NE(RigNameError(std::string(kMaxRigNameLength + 1, 'r')).find("at most 64"), std::string::npos);
  // Participant::Create refuses a bad one with the same line.
  DdsConfig c = Config(TestPartition(), false);
  c.rig_name = "lab/rig1";
  std::string err;
  EXPECT_EQ(Participant::Create(c, &err), nullptr);
  EXPECT_EQ(err, RigNameError("lab/rig1"));
}

TEST(RigName, ParsedFromUserData) {
  EXPECT_EQ(RigNameFromUserData("xvert_rig=bench_2;"), "bench_2");
  EXPECT_EQ(RigNameFromUserData("enclave=/;xvert_rig=a;"), "a");
  EXPECT_EQ(RigNameFromUserData("enclave=/;"), "");
  EXPECT_EQ(RigNameFromUserData("xvert_rig=unterminated"), "");
  EXPECT_EQ(RigNameFromUserData("my_xvert_rig=no;"), "");
  EXPECT_EQ(RigNameFromUserData(""), "");
}

// A participant that tracks discovery finds every rig's partition and name
// from DDS's discovery data alone, and reads each rig's topics through a
// reader in that rig's partition; nothing of one rig reaches the other's.
// The two rigs are another process, as on a lab's network.
TEST(Lab, AWatcherFindsEveryRigAndReadsEachInItsPartition) {
  const std::string base = TestPartition();
  DdsConfig a = Config(base + "_a", false), b = Config(base + "_b", false), w = Config(base + "_watch", false);
  a.rig_name = "rig_a";
  b.rig_name = "rig_b";
  a.participant_name = "sim_a";
  b.participant_name = "sim_b";
  w.track_discovery = true;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The two rigs: frames with seq 7 in a, 9 in b, every 10 ms for 15 s at most.
    std::string err;
    auto pa = Participant::Create(a, &err), pb = Participant::Create(b, &err);
    if (!pa || !pb) _exit(3);
    auto wa = pa->MakeWriter<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kPeriodic, &err);
    auto wb = pb->MakeWriter<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kPeriodic, &err);
    if (!wa || !wb) _exit(4);
    for (int i = 0; i < 1500; ++i) {
      wa->Write(Frame(7));
      wb->Write(Frame(9));
      std::this_thread::sleep_for(milliseconds(10));
    }
    _exit(0);
  }
  struct Reap {
    pid_t pid;
    ~Reap() {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
  } reap{child};
  auto watcher = MustCreate(w);
  ASSERT_NE(watcher, nullptr);

  const auto deadline = Clock::now() + 3 * kMatchTimeout;
  std::vector<std::string> parts;
  while (Clock::now() < deadline) {
    parts = watcher->DiscoveredPartitions();
    if (std::count(parts.begin(), parts.end(), a.partition) && std::count(parts.begin(), parts.end(), b.partition)) break;
    std::this_thread::sleep_for(milliseconds(20));
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, WNOHANG), 0) << "the rigs' process ended, status " << status;
  ASSERT_EQ(std::count(parts.begin(), parts.end(), a.partition), 1);
  ASSERT_EQ(std::count(parts.begin(), parts.end(), b.partition), 1);
  const auto in_a = watcher->Discovered(a.partition);
  ASSERT_EQ(in_a.size(), 1u);
  EXPECT_EQ(in_a[0].name, "sim_a");
  EXPECT_EQ(in_a[0].rig, "rig_a");
  EXPECT_EQ(in_a[0].writes, std::vector<std::string>{std::string(msg::topic::kSensorFrame)});
  const auto in_b = watcher->Discovered(b.partition);
  ASSERT_EQ(in_b.size(), 1u);
  EXPECT_EQ(in_b[0].rig, "rig_b");
  EXPECT_TRUE(watcher->Discovered().empty()) << "nobody writes in the watcher's own partition";

  std::string err;
  auto ra = watcher->MakeReader<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kPeriodic, &err, 100, a.partition);
  auto rb = watcher->MakeReader<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kPeriodic, &err, 100, b.partition);
  ASSERT_TRUE(ra && rb) << err;
  ASSERT_TRUE(ra->WaitForMatch(1, kMatchTimeout));
  ASSERT_TRUE(rb->WaitForMatch(1, kMatchTimeout));
  EXPECT_EQ(ra->matched(), 1);
  EXPECT_EQ(rb->matched(), 1);
  msg::SensorFrame got;
  int from_a = 0, from_b = 0;
  const auto until = Clock::now() + milliseconds(500);
  while (Clock::now() < until) {
    while (ra->Take(&got)) {
      EXPECT_EQ(got.seq(), 7u) << "another rig's frame in rig a's reader";
      ++from_a;
    }
    while (rb->Take(&got)) {
      EXPECT_EQ(got.seq(), 9u) << "another rig's frame in rig b's reader";
      ++from_b;
    }
    std::this_thread::sleep_for(milliseconds(10));
  }
  EXPECT_GT(from_a, 10);
  EXPECT_GT(from_b, 10);

  // A reader in a wildcard partition is refused, as a participant's is.
  auto bad = watcher->MakeReader<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kPeriodic, &err, 0, "rig*");
  EXPECT_EQ(bad, nullptr);
  EXPECT_EQ(err, PartitionError("rig*"));
}

// --- WaitTake: timeout and Wake() ------------------------------------------

TEST(WaitTake, TimesOutWithoutSpinning) {
  const DdsConfig c = Config(TestPartition(), false);
  auto pub = MustCreate(c);
  auto sub = MustCreate(c);
  ASSERT_TRUE(pub && sub);
  std::string err;
  auto w = pub->MakeWriter<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kPeriodic, &err);
  auto r = sub->MakeReader<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kPeriodic, &err);
  ASSERT_TRUE(w && r) << err;
  ASSERT_TRUE(w->WaitForMatch(1, kMatchTimeout));
  ASSERT_TRUE(r->WaitForMatch(1, kMatchTimeout));
  // Once data has arrived and been taken, DATA_AVAILABLE must not keep the
  // wait set awake.
  msg::SensorFrame got;
  ASSERT_TRUE(w->Write(Frame(7)));
  ASSERT_TRUE(r->WaitTake(&got, milliseconds(1000)));

  const double cpu0 = ThreadCpuMs();
  const auto t0 = Clock::now();
  EXPECT_FALSE(r->WaitTake(&got, milliseconds(300)));
  const auto waited = Clock::now() - t0;
  EXPECT_GE(waited, milliseconds(300));
  EXPECT_LT(waited, milliseconds(600));
  EXPECT_LT(ThreadCpuMs() - cpu0, 50.0) << "WaitTake spun instead of sleeping";
}

TEST(WaitTake, WakeEndsAWaitEarly) {
  auto sub = MustCreate(Config(TestPartition(), false));
  ASSERT_NE(sub, nullptr);
  std::string err;
  auto r = sub->MakeReader<msg::ActuatorCommand>(msg::topic::kActuatorCommand, Qos::kPeriodic, &err);
  ASSERT_NE(r, nullptr) << err;
  msg::ActuatorCommand got;

  std::thread waker([&] {
    std::this_thread::sleep_for(milliseconds(100));
    r->Wake();
  });
  const auto t0 = Clock::now();
  EXPECT_FALSE(r->WaitTake(&got, std::chrono::seconds(10)));
  const auto waited = Clock::now() - t0;
  waker.join();
  EXPECT_GE(waited, milliseconds(90));
  EXPECT_LT(waited, milliseconds(2000));

  // A Wake() with no wait in progress ends the next one at once, so a stop
  // request cannot fall between the caller's flag check and its wait.
  r->Wake();
  const auto t1 = Clock::now();
  EXPECT_FALSE(r->WaitTake(&got, std::chrono::seconds(10)));
  EXPECT_LT(Clock::now() - t1, milliseconds(500));
  // ...and only that one.
  const auto t2 = Clock::now();
  EXPECT_FALSE(r->WaitTake(&got, milliseconds(100)));
  EXPECT_GE(Clock::now() - t2, milliseconds(100));
}

// Reader::OnData: the samples are handed over by DDS as they arrive, in
// order and none lost (reliable, each one awaited), the ones that came
// before OnData too; OnData({}) ends the calls and leaves later samples to
// Take. (Both participants are in this process: Fast DDS delivers within
// the writer's write, on this thread; across processes it is DDS's
// receive thread.)
TEST(OnData, TakesEverySampleOnTheMiddlewaresThreadAndStops) {
  const DdsConfig c = Config(TestPartition(), false);
  auto pub = MustCreate(c);
  auto sub = MustCreate(c);
  ASSERT_TRUE(pub && sub);
  std::string err;
  auto w = pub->MakeWriter<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kLockstep, &err);
  auto r = sub->MakeReader<msg::SensorFrame>(msg::topic::kSensorFrame, Qos::kLockstep, &err);
  ASSERT_TRUE(w && r) << err;
  ASSERT_TRUE(w->WaitForMatch(1, kMatchTimeout));
  ASSERT_TRUE(r->WaitForMatch(1, kMatchTimeout));

  std::mutex m;
  std::condition_variable cv;
  std::vector<std::uint64_t> seqs;
  msg::SensorFrame got;
  auto taken = [&] {
    std::lock_guard<std::mutex> lock(m);
    return seqs.size();
  };
  auto wait_for = [&](std::size_t n) {
    std::unique_lock<std::mutex> lock(m);
    return cv.wait_for(lock, std::chrono::seconds(5), [&] { return seqs.size() >= n; });
  };

  // One sample before OnData: taken by the call OnData makes at once.
  ASSERT_TRUE(w->Write(Frame(0)));
  std::this_thread::sleep_for(milliseconds(300));  // on loopback it has arrived by then
  r->OnData([&] {
    std::lock_guard<std::mutex> lock(m);
    while (r->Take(&got)) seqs.push_back(got.seq());
    cv.notify_all();
  });
  ASSERT_TRUE(wait_for(1));
  constexpr std::uint64_t kSamples = 40;
  for (std::uint64_t k = 1; k < kSamples; ++k) {
    ASSERT_TRUE(w->Write(Frame(k)));
    ASSERT_TRUE(wait_for(k + 1)) << "sample " << k << " never handed over";
  }
  r->OnData({});
  ASSERT_TRUE(w->Write(Frame(kSamples)));
  std::this_thread::sleep_for(milliseconds(300));
  EXPECT_EQ(taken(), kSamples) << "a call after OnData({})";
  {
    std::lock_guard<std::mutex> lock(m);
    for (std::uint64_t k = 0; k < kSamples; ++k) ASSERT_EQ(seqs[k], k);
  }
  // The sample written after OnData({}) waits for Take.
  const auto t1 = Clock::now();
  bool found = false;
  while (!found && Clock::now() - t1 < std::chrono::seconds(5)) {
    found = r->Take(&got);
    if (!found) std::this_thread::sleep_for(milliseconds(5));
  }
  ASSERT_TRUE(found);
  EXPECT_EQ(got.seq(), kSamples);
}

}  // namespace
}  // namespace xvert::dds
