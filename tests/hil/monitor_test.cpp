// hil_monitor's aggregation (hil_server/include/xvert/hil/monitor.hpp) and
// its CSV rows (monitor_csv.hpp), with synthetic samples and times.
#include "xvert/hil/monitor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "xvert/hil/monitor_csv.hpp"

namespace xvert::hil {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kT0 = 1'000'000 * kMs;  // an arbitrary CLOCK_MONOTONIC origin
constexpr std::int64_t kPeriod = 5 * kMs;      // 200 Hz
constexpr double kDeg = std::numbers::pi / 180.0;

// Rotation by angle_rad about the body y axis, [w, x, y, z].
std::array<double, 4> AboutY(double angle_rad) { return {std::cos(angle_rad / 2), 0.0, std::sin(angle_rad / 2), 0.0}; }

msg::SensorFrame Frame(std::uint32_t run, std::uint64_t seq, const std::array<double, 4>& q_ref = AboutY(0.0)) {
  msg::SensorFrame f;
  f.run_id(run);
  f.seq(seq);
  f.sim_time_s(double(seq) * 0.005);
  f.q_ref({float(q_ref[0]), float(q_ref[1]), float(q_ref[2]), float(q_ref[3])});
  return f;
}

msg::ActuatorCommand Command(std::uint32_t run, std::uint64_t seq, msg::CommandSource src = msg::COMMAND_FC) {
  msg::ActuatorCommand c;
  c.run_id(run);
  c.frame_seq(seq);
  c.source(src);
  return c;
}

msg::FcTelemetry Telemetry(std::uint32_t run, std::uint64_t seq, const std::array<double, 4>& q_est = AboutY(0.0)) {
  msg::FcTelemetry t;
  t.run_id(run);
  t.frame_seq(seq);
  t.q_est({float(q_est[0]), float(q_est[1]), float(q_est[2]), float(q_est[3])});
  return t;
}

msg::VehicleState State(std::uint32_t run, std::uint64_t seq, const std::array<double, 4>& q) {
  msg::VehicleState s;
  s.run_id(run);
  s.seq(seq);
  s.q(q);
  s.command_age_steps(1);
  return s;
}

msg::LinkStats Link(std::uint32_t run, std::uint64_t sent, std::uint64_t on_time, std::uint64_t lost) {
  msg::LinkStats l;
  l.run_id(run);
  l.frames_sent(sent);
  l.replies_on_time(on_time);
  l.replies_lost(lost);
  return l;
}

const StreamFigures& Of(const MonitorSnapshot& s, MonTopic t) { return s.streams[static_cast<std::size_t>(t)]; }

// Frames k0..k1-1 at 200 Hz from t0, each answered 1 ms later (command and
// telemetry) when `answered`.
void Fly(MonitorAggregator* a, std::uint32_t run, std::uint64_t k0, std::uint64_t k1, std::int64_t t0, bool answered) {
  for (std::uint64_t k = k0; k < k1; ++k) {
    const std::int64_t t = t0 + static_cast<std::int64_t>(k - k0) * kPeriod;
    a->OnFrame(Frame(run, k), t);
    if (answered) {
      a->OnCommand(Command(run, k), t + kMs);
      a->OnTelemetry(Telemetry(run, k), t + kMs);
    }
  }
}

TEST(QuaternionAngle, ZeroForOneAttitudeWhateverTheSign) {
  const auto hover = AboutY(90.0 * kDeg);
  EXPECT_NEAR(QuaternionAngleRad(hover, hover), 0.0, 1e-7);
  const std::array<double, 4> minus{-hover[0], -hover[1], -hover[2], -hover[3]};
  EXPECT_NEAR(QuaternionAngleRad(hover, minus), 0.0, 1e-7);
}

TEST(QuaternionAngle, IsTheRotationBetweenTheTwo) {
  // Hover (nose up) against level: 90 degrees.
  EXPECT_NEAR(QuaternionAngleRad(AboutY(90.0 * kDeg), AboutY(0.0)), 90.0 * kDeg, 1e-12);
  EXPECT_NEAR(QuaternionAngleRad(AboutY(10.0 * kDeg), AboutY(-25.0 * kDeg)), 35.0 * kDeg, 1e-12);
  // About x from hover: the angle of the relative rotation, not of the axes.
  const std::array<double, 4> roll{std::cos(0.1), std::sin(0.1), 0.0, 0.0};  // 0.2 rad about x
  EXPECT_NEAR(QuaternionAngleRad(roll, AboutY(0.0)), 0.2, 1e-12);
  // Not normalised: normalised before the angle is taken.
  EXPECT_NEAR(QuaternionAngleRad({2.0 * roll[0], 2.0 * roll[1], 0.0, 0.0}, AboutY(0.0)), 0.2, 1e-12);
  EXPECT_EQ(QuaternionAngleRad({0, 0, 0, 0}, AboutY(0.0)), 0.0);
}

TEST(MonitorConfig, RejectsNonPositiveAndInconsistentThresholds) {
  std::string err;
  EXPECT_TRUE(MonitorConfig{}.Validate(&err));
  MonitorConfig c;
  c.fc_silent_after_ns = 0;
  EXPECT_FALSE(c.Validate(&err));
  EXPECT_NE(err.find("positive"), std::string::npos);
  c = {};
  c.stream_silent_after_ns = c.fc_silent_after_ns - 1;
  EXPECT_FALSE(c.Validate(&err));
}

TEST(MonitorAggregator, RatesComeFromReceiptCountsOverTheWindow) {
  MonitorAggregator a({}, kT0);
  Fly(&a, 7, 0, 200, kT0, true);  // 1 s of frames, each answered
  const MonitorSnapshot s = a.Snapshot(kT0 + 1000 * kMs);
  EXPECT_EQ(s.window_ns, 1000 * kMs);
  EXPECT_DOUBLE_EQ(Of(s, MonTopic::kSensorFrame).rate_hz, 200.0);
  EXPECT_DOUBLE_EQ(Of(s, MonTopic::kActuatorCommand).rate_hz, 200.0);
  EXPECT_DOUBLE_EQ(Of(s, MonTopic::kFcTelemetry).rate_hz, 200.0);
  EXPECT_EQ(Of(s, MonTopic::kVehicleState).received, 0u);
  EXPECT_EQ(Of(s, MonTopic::kVehicleState).age_ns, -1);
  EXPECT_EQ(Of(s, MonTopic::kSensorFrame).age_ns, 1000 * kMs - 199 * kPeriod);
  EXPECT_EQ(s.commands_by_source_window[msg::COMMAND_FC], 200u);
  EXPECT_TRUE(s.have_run);
  EXPECT_EQ(s.run_id, 7u);

  // A new window counts only its own samples; totals go on.
  a.CloseWindow(kT0 + 1000 * kMs);
  Fly(&a, 7, 200, 300, kT0 + 1000 * kMs, false);  // half a second, unanswered
  const MonitorSnapshot t = a.Snapshot(kT0 + 2000 * kMs);
  EXPECT_DOUBLE_EQ(Of(t, MonTopic::kSensorFrame).rate_hz, 100.0);
  EXPECT_EQ(Of(t, MonTopic::kSensorFrame).received, 300u);
  EXPECT_EQ(Of(t, MonTopic::kActuatorCommand).in_window, 0u);
  EXPECT_EQ(t.commands_by_source_window[msg::COMMAND_FC], 0u);
  EXPECT_EQ(t.commands_by_source_total[msg::COMMAND_FC], 200u);
}

TEST(MonitorAggregator, CountsGapsAndOutOfOrderWithinARun) {
  MonitorAggregator a({}, kT0);
  std::int64_t t = kT0;
  for (std::uint64_t k : {0, 1, 2, 5, 4, 5, 6}) a.OnFrame(Frame(1, k), t += kMs);
  MonitorSnapshot s = a.Snapshot(t);
  EXPECT_EQ(Of(s, MonTopic::kSensorFrame).gaps, 1u);          // 3 and 4 skipped when 5 came, 4 came late
  EXPECT_EQ(Of(s, MonTopic::kSensorFrame).out_of_order, 2u);  // 4 late, 5 again
  // A new simulator run starts its own numbering: no gap across runs.
  for (std::uint64_t k : {0, 1, 2}) a.OnFrame(Frame(2, k), t += kMs);
  s = a.Snapshot(t);
  EXPECT_EQ(Of(s, MonTopic::kSensorFrame).gaps, 1u);
  EXPECT_EQ(Of(s, MonTopic::kSensorFrame).out_of_order, 2u);
  EXPECT_EQ(s.runs_seen, 2u);
  EXPECT_EQ(s.run_id, 2u);
  // Failsafe commands for older frames are out of order; sources are counted.
  a.OnCommand(Command(2, 10), t += kMs);
  a.OnCommand(Command(2, 8, msg::COMMAND_FAILSAFE), t += kMs);
  s = a.Snapshot(t);
  EXPECT_EQ(Of(s, MonTopic::kActuatorCommand).out_of_order, 1u);
  EXPECT_EQ(s.commands_by_source_total[msg::COMMAND_FAILSAFE], 1u);
  EXPECT_EQ(s.commands_by_source_total[msg::COMMAND_FC], 1u);
}

TEST(MonitorAggregator, FcVerdictWithoutAServerIsNeverSeen) {
  MonitorAggregator a({}, kT0);
  EXPECT_EQ(a.Fc(kT0).state, Liveness::kNeverSeen);
  // SIL: frames and SIL commands, no FC, no LinkStats.
  for (std::uint64_t k = 0; k < 100; ++k) {
    a.OnFrame(Frame(1, k), kT0 + std::int64_t(k) * kPeriod);
    a.OnCommand(Command(1, k, msg::COMMAND_SIL), kT0 + std::int64_t(k) * kPeriod);
  }
  EXPECT_EQ(a.Fc(kT0 + 100 * kPeriod).state, Liveness::kNeverSeen);
  EXPECT_EQ(a.Simulator(kT0 + 100 * kPeriod).state, Liveness::kAlive);
}

TEST(MonitorAggregator, FcThatStopsAnsweringIsSilentAfterTheThresholdThenAnsweringAgain) {
  MonitorConfig c;  // FC silent after 250 ms
  MonitorAggregator a(c, kT0);
  Fly(&a, 3, 0, 200, kT0, true);
  const std::int64_t last_reply = kT0 + 199 * kPeriod + kMs;
  EXPECT_EQ(a.Fc(last_reply + 10 * kMs).state, Liveness::kAlive);
  // The FC stops; frames go on (frame 200 + i at t1 + i periods).
  const std::int64_t t1 = kT0 + 200 * kPeriod;
  Fly(&a, 3, 200, 248, t1, false);  // the newest frame 234 ms after the newest reply
  EXPECT_EQ(a.Fc(last_reply + 240 * kMs).state, Liveness::kAlive);
  Fly(&a, 3, 248, 252, t1 + 48 * kPeriod, false);  // and now 254 ms after it
  const SourceVerdict v = a.Fc(last_reply + 260 * kMs);
  EXPECT_EQ(v.state, Liveness::kSilent);
  EXPECT_EQ(v.silent_for_ns, 260 * kMs);
  Fly(&a, 3, 252, 400, t1 + 52 * kPeriod, false);
  const std::int64_t t2 = t1 + 200 * kPeriod;
  EXPECT_EQ(a.Fc(t2).silent_for_ns, t2 - last_reply);
  EXPECT_EQ(a.Simulator(t2).state, Liveness::kAlive);
  const MonitorSnapshot s = a.Snapshot(t2);
  EXPECT_EQ(s.fc.state, Liveness::kSilent);
  EXPECT_NE(FormatMonitor({}, s).find("FC: NOT ANSWERING for 1.0 s"), std::string::npos);
  // It answers again: alive at once.
  a.OnFrame(Frame(3, 400), t2);
  a.OnTelemetry(Telemetry(3, 400), t2 + kMs);
  EXPECT_EQ(a.Fc(t2 + 2 * kMs).state, Liveness::kAlive);
  EXPECT_NE(FormatMonitor({}, a.Snapshot(t2 + 2 * kMs)).find("FC: answering"), std::string::npos);
}

TEST(MonitorAggregator, ASimulatorThatStopsDoesNotMakeTheFcSilent) {
  MonitorAggregator a({}, kT0);
  Fly(&a, 3, 0, 200, kT0, true);  // every frame answered, then nothing at all
  const std::int64_t last_frame = kT0 + 199 * kPeriod;
  EXPECT_EQ(a.Fc(last_frame + 300 * kMs).state, Liveness::kAlive);
  EXPECT_EQ(a.Simulator(last_frame + 300 * kMs).state, Liveness::kAlive);
  EXPECT_EQ(a.Fc(last_frame + 600 * kMs).state, Liveness::kIdle);
  const SourceVerdict sim = a.Simulator(last_frame + 600 * kMs);
  EXPECT_EQ(sim.state, Liveness::kSilent);
  EXPECT_EQ(sim.silent_for_ns, 600 * kMs);
}

TEST(MonitorAggregator, FcIsIdleWhenNoFramesFlowAndSilentIfItNeverAnswered) {
  MonitorAggregator a({}, kT0);
  a.OnLinkStats(Link(1, 0, 0, 0), kT0);  // a HIL server is there
  Fly(&a, 1, 0, 100, kT0, false);         // frames, never answered
  const std::int64_t t = kT0 + 100 * kPeriod;
  const SourceVerdict v = a.Fc(t);
  EXPECT_EQ(v.state, Liveness::kSilent);
  EXPECT_EQ(v.silent_for_ns, t - kT0);  // since the first frame seen
  // The simulator stops too: nothing to answer.
  EXPECT_EQ(a.Fc(t + 600 * kMs).state, Liveness::kIdle);
  EXPECT_EQ(a.Simulator(t + 600 * kMs).state, Liveness::kSilent);
}

TEST(MonitorAggregator, ServerIsAliveWhileItsStatisticsAreFresh) {
  MonitorAggregator a({}, kT0);
  EXPECT_EQ(a.Server(kT0).state, Liveness::kNeverSeen);
  a.OnLinkStats(Link(1, 200, 200, 0), kT0);
  EXPECT_EQ(a.Server(kT0 + 2400 * kMs).state, Liveness::kAlive);
  const SourceVerdict v = a.Server(kT0 + 2600 * kMs);
  EXPECT_EQ(v.state, Liveness::kSilent);
  EXPECT_EQ(v.silent_for_ns, 2600 * kMs);
}

TEST(MonitorAggregator, LinkRatesAreDeltasBetweenTwoLinkStats) {
  MonitorAggregator a({}, kT0);
  a.OnLinkStats(Link(1, 1000, 990, 10), kT0);
  EXPECT_FALSE(a.Snapshot(kT0).link_rates.valid);
  a.OnLinkStats(Link(1, 1200, 1100, 100), kT0 + 1000 * kMs);
  const MonitorSnapshot s = a.Snapshot(kT0 + 1000 * kMs);
  ASSERT_TRUE(s.link_rates.valid);
  EXPECT_DOUBLE_EQ(s.link_rates.frames_hz, 200.0);
  EXPECT_DOUBLE_EQ(s.link_rates.answered_hz, 110.0);
  EXPECT_DOUBLE_EQ(s.link_rates.lost_hz, 90.0);
  EXPECT_EQ(s.link.frames_sent(), 1200u);
  // Another run: no rate across runs.
  a.OnLinkStats(Link(2, 5, 5, 0), kT0 + 2000 * kMs);
  EXPECT_FALSE(a.Snapshot(kT0 + 2000 * kMs).link_rates.valid);
}

TEST(MonitorAggregator, AttitudeErrorAgainstTheReferenceOfTheSameStep) {
  MonitorAggregator a({}, kT0);
  const auto hover = AboutY(90.0 * kDeg);
  for (std::uint64_t k = 0; k < 4; ++k) a.OnFrame(Frame(1, k, hover), kT0 + std::int64_t(k) * kPeriod);
  // Truth 2, 4, 6 degrees off the reference of its own step.
  a.OnState(State(1, 0, AboutY(92.0 * kDeg)), kT0 + kMs);
  a.OnState(State(1, 1, AboutY(86.0 * kDeg)), kT0 + kPeriod + kMs);
  a.OnState(State(1, 2, AboutY(96.0 * kDeg)), kT0 + 2 * kPeriod + kMs);
  // A state whose frame was never seen is not counted.
  a.OnState(State(1, 50, AboutY(0.0)), kT0 + 3 * kPeriod + kMs);
  a.OnTelemetry(Telemetry(1, 3, AboutY(91.0 * kDeg)), kT0 + 3 * kPeriod + kMs);
  const MonitorSnapshot s = a.Snapshot(kT0 + 4 * kPeriod);
  EXPECT_EQ(s.att_truth.n, 3u);
  EXPECT_NEAR(s.att_truth.last_deg, 6.0, 1e-4);
  EXPECT_NEAR(s.att_truth.mean_deg, 4.0, 1e-4);
  EXPECT_NEAR(s.att_truth.max_deg, 6.0, 1e-4);
  EXPECT_EQ(s.att_fc_estimate.n, 1u);
  EXPECT_NEAR(s.att_fc_estimate.last_deg, 1.0, 1e-3);  // float q_est
  EXPECT_EQ(s.command_age_steps, 1);
  a.CloseWindow(kT0 + 4 * kPeriod);
  EXPECT_EQ(a.Snapshot(kT0 + 5 * kPeriod).att_truth.n, 0u);
}

TEST(MonitorReport, JsonCarriesEveryFigureOnOneLine) {
  MonitorAggregator a({}, kT0);
  Fly(&a, 9, 0, 200, kT0, true);
  msg::LinkStats l = Link(9, 200, 198, 2);
  l.replies_late(0);
  l.jitter_ns(1500.0);
  msg::LatencySummary rtt;
  rtt.count(200);
  rtt.p50_ns(120'000);
  rtt.p99_ns(400'000);
  l.rtt_window(rtt);
  a.OnLinkStats(l, kT0 + 999 * kMs);
  msg::LoopStats loop;
  loop.run_id(9);
  loop.steps(200);
  loop.overruns(3);
  a.OnLoopStats(loop, kT0 + 999 * kMs);
  MonitorContext c{4, "rig_\"x\"", "bench_1", {{"xvert_rt_sim", "0102", "bench_1", {"xvert_sensor_frame"}, {}}}};
  const std::string j = MonitorJson(c, a.Snapshot(kT0 + 1000 * kMs), "tick");
  EXPECT_EQ(j.find('\n'), std::string::npos);
  EXPECT_EQ(j.front(), '{');
  EXPECT_EQ(j.back(), '}');
  int depth = 0;
  for (char ch : j) depth += ch == '{' ? 1 : ch == '}' ? -1 : 0;
  EXPECT_EQ(depth, 0);
  for (const char* key :
       {"\"event\": \"tick\"", "\"domain\": 4", "\"partition\": \"rig_\\\"x\\\"\"", "\"run_id\": 9",
        "\"xvert_sensor_frame\": {\"rate_hz\": 200.00", "\"frames_sent\": 200", "\"lost\": 2",
        "\"jitter_us\": 1.50", "\"p50_us\": 120.0", "\"p99_us\": 400.0", "\"overruns\": 3",
        "\"fc\": {\"state\": \"alive\"", "\"name\": \"xvert_rt_sim\"", "\"writes\": [\"xvert_sensor_frame\"]",
        "\"rig\": \"bench_1\", \"run_id\"", "\"id\": \"0102\", \"rig\": \"bench_1\""}) {
    EXPECT_NE(j.find(key), std::string::npos) << key << " not in " << j;
  }
}

// Columns in a CSV line (no quoting in these files).
std::size_t Columns(const std::string& line) {
  std::size_t n = 1;
  for (char c : line) n += c == ',';
  return n;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
  return out;
}

TEST(MonitorCsv, HeaderNamesEveryFieldAndRowsMatchIt) {
  const std::string h = CsvHeader(MonTopic::kSensorFrame);
  EXPECT_EQ(h,
            "rx_mono_ns,run_id,seq,sim_time_s,send_mono_ns,acc_mps2_0,acc_mps2_1,acc_mps2_2,gyr_radps_0,gyr_radps_1,"
            "gyr_radps_2,sonar_m,sonar_timeout,u_ref_mps,w_ref_radps_0,w_ref_radps_1,w_ref_radps_2,pd_ref_m,q_ref_0,"
            "q_ref_1,q_ref_2,q_ref_3");
  msg::SensorFrame f = Frame(42, 17);
  f.sim_time_s(0.085);
  f.acc_mps2({9.81f, -0.5f, 0.25f});
  f.sonar_timeout(true);
  std::string row;
  AppendCsvRow(f, 123456789, &row);
  ASSERT_EQ(row.back(), '\n');
  row.pop_back();
  ASSERT_EQ(Columns(row), Columns(h));
  const auto cells = Split(row);
  EXPECT_EQ(cells[0], "123456789");
  EXPECT_EQ(cells[1], "42");
  EXPECT_EQ(cells[2], "17");
  EXPECT_EQ(std::stod(cells[3]), 0.085);  // exact round trip
  EXPECT_EQ(std::stof(cells[5]), 9.81f);
  EXPECT_EQ(cells[12], "1");

  // Nested summaries and the 16-bin histogram are spread over columns.
  const std::string lh = CsvHeader(MonTopic::kLoopStats);
  EXPECT_NE(lh.find(",wakeup_window_count,wakeup_window_min_ns,wakeup_window_p50_ns,"), std::string::npos);
  EXPECT_NE(lh.find(",command_age_hist_15,no_command_steps"), std::string::npos);
  msg::LoopStats loop;
  loop.wakeup_window().p99_ns(-7);
  std::string lrow;
  AppendCsvRow(loop, 1, &lrow);
  lrow.pop_back();
  EXPECT_EQ(Columns(lrow), Columns(lh));
  EXPECT_NE(lrow.find(",-7,"), std::string::npos);
}

TEST(MonitorCsv, EveryTopicsRowHasItsHeadersColumnCount) {
  std::string rows[6];
  AppendCsvRow(msg::SensorFrame{}, 0, &rows[0]);
  AppendCsvRow(msg::ActuatorCommand{}, 0, &rows[1]);
  AppendCsvRow(msg::VehicleState{}, 0, &rows[2]);
  AppendCsvRow(msg::FcTelemetry{}, 0, &rows[3]);
  AppendCsvRow(msg::LoopStats{}, 0, &rows[4]);
  AppendCsvRow(msg::LinkStats{}, 0, &rows[5]);
  // rx_mono_ns + every IDL field, arrays and summaries spread: e.g. LoopStats
  // 1 + 20 scalars + 4 summaries x 7 + 16 age bins + 6 refusal reasons
  // (LoopStatsColumnsFollowTheIdl below checks the names against the IDL).
  const std::size_t expected[6] = {22, 14, 25, 15, 71, 53};
  for (std::size_t i = 0; i < 6; ++i) {
    rows[i].pop_back();
    const std::string h = CsvHeader(static_cast<MonTopic>(i));
    EXPECT_EQ(Columns(rows[i]), Columns(h)) << TopicName(static_cast<MonTopic>(i));
    EXPECT_EQ(Columns(h), expected[i]) << h;
  }
}

// Every field of LoopStats in idl/xvert_msgs.idl has its column(s), in IDL
// order: a field added to the IDL and not to the CSV fails here.
TEST(MonitorCsv, LoopStatsColumnsFollowTheIdl) {
  std::ifstream in(std::string(XVERT_SOURCE_DIR) + "/idl/xvert_msgs.idl");
  ASSERT_TRUE(in) << "idl/xvert_msgs.idl";
  std::vector<std::string> fields;
  bool inside = false;
  for (std::string line; std::getline(in, line);) {
    if (line.find("struct LoopStats {") != std::string::npos) {
      inside = true;
      continue;
    }
    if (!inside) continue;
    if (line.find("};") != std::string::npos) break;
    const std::string code = line.substr(0, line.find("//"));
    const auto semi = code.find(';');
    if (semi == std::string::npos) continue;
    std::string decl = code.substr(0, semi);
    decl = decl.substr(0, decl.find('['));
    const auto last = decl.find_last_of(" \t");
    fields.push_back(decl.substr(last + 1));
  }
  ASSERT_GE(fields.size(), 20u);
  const std::vector<std::string> cols = Split(CsvHeader(MonTopic::kLoopStats));
  std::size_t at = 1;  // after rx_mono_ns
  for (const std::string& f : fields) {
    ASSERT_LT(at, cols.size()) << "no column for " << f;
    EXPECT_EQ(cols[at].rfind(f, 0), 0u) << "column " << at << " is " << cols[at] << ", expected field " << f;
    while (at < cols.size() && cols[at].rfind(f, 0) == 0) ++at;
  }
  EXPECT_EQ(at, cols.size()) << "columns beyond the IDL's fields";
}

// The fields added to LoopStats with commands in effect at their arrival.
TEST(MonitorCsv, LoopStatsRowCarriesTheLoopDelayApplyModeAndStaleCommands) {
  msg::LoopStats loop;
  loop.loop_delay_total().count(999);
  loop.loop_delay_total().p50_ns(420'000);
  loop.loop_delay_total().p99_ns(1'170'000);
  loop.apply_mode(1);
  loop.commands_stale(5);
  std::string row;
  AppendCsvRow(loop, 7, &row);
  row.pop_back();
  const auto cols = Split(CsvHeader(MonTopic::kLoopStats));
  const auto cells = Split(row);
  ASSERT_EQ(cols.size(), cells.size());
  auto cell = [&](const std::string& name) {
    for (std::size_t i = 0; i < cols.size(); ++i)
      if (cols[i] == name) return cells[i];
    ADD_FAILURE() << "no column " << name;
    return std::string();
  };
  EXPECT_EQ(cell("loop_delay_total_count"), "999");
  EXPECT_EQ(cell("loop_delay_total_p50_ns"), "420000");
  EXPECT_EQ(cell("loop_delay_total_p99_ns"), "1170000");
  EXPECT_EQ(cell("apply_mode"), "1");
  EXPECT_EQ(cell("commands_stale"), "5");
}

// --- A lab of rigs ---------------------------------------------------------------

TEST(Lab, ARigIsAPartitionWhereTheRigsOwnProcessesWrite) {
  const PeerInfo sim{"xvert_rt_sim", "01", "bench_1", {"xvert_loop_stats", "xvert_sensor_frame"}, {"xvert_actuator_command"}};
  const PeerInfo server{"xvert_hil_server", "02", "bench_1_srv", {"xvert_actuator_command", "xvert_link_stats"}, {}};
  const PeerInfo monitor{"xvert_hil_monitor", "03", "", {}, {"xvert_sensor_frame", "xvert_link_stats"}};
  const PeerInfo bridge{"xvert_foxglove_bridge", "04", "", {}, {"xvert_sensor_frame"}};
  EXPECT_FALSE(IdentifyRig({}).is_rig);
  EXPECT_FALSE(IdentifyRig({monitor, bridge}).is_rig) << "observers alone are no rig";
  const RigIdentity both = IdentifyRig({monitor, server, sim});
  EXPECT_TRUE(both.is_rig);
  EXPECT_EQ(both.name, "bench_1") << "the simulator's name first";
  const RigIdentity server_only = IdentifyRig({server, monitor});
  EXPECT_TRUE(server_only.is_rig);
  EXPECT_EQ(server_only.name, "bench_1_srv");
  PeerInfo anonymous = sim;
  anonymous.rig = "";
  EXPECT_TRUE(IdentifyRig({anonymous}).is_rig);
  EXPECT_EQ(IdentifyRig({anonymous}).name, "");

  // Shown by its name, or by its partition when it has none or the name is taken.
  EXPECT_EQ(LabRigLabel({true, "bench_1"}, "lab_p1", {}), "bench_1");
  EXPECT_EQ(LabRigLabel({true, "bench_1"}, "lab_p2", {"bench_1"}), "lab_p2");
  EXPECT_EQ(LabRigLabel({true, ""}, "lab_p3", {}), "lab_p3");
}

TEST(Lab, OneLinePerRigWithItsFigures) {
  MonitorAggregator a({}, kT0);
  Fly(&a, 9, 0, 200, kT0, true);
  msg::LinkStats l = Link(9, 200, 197, 3);
  msg::LatencySummary rtt;
  rtt.p99_ns(569'000);
  l.rtt_window(rtt);
  rtt.p99_ns(255'000);
  l.rtt_total(rtt);
  a.OnLinkStats(l, kT0 + 999 * kMs);
  msg::LoopStats loop;
  loop.run_id(9);
  loop.steps(1400);
  loop.overruns(2);
  a.OnLoopStats(loop, kT0 + 999 * kMs);
  const MonitorContext c{0, "lab_p1", "bench_1", {}};
  const std::string line = FormatLabLine(c, a.Snapshot(kT0 + 1000 * kMs));
  EXPECT_EQ(line.find('\n'), std::string::npos);
  const auto header = LabHeader();
  for (const char* col : {"rig", "partition", "rate [Hz]", "steps", "RTT p99", "lost", "overruns", "FC"})
    EXPECT_NE(header.find(col), std::string::npos) << col;
  std::istringstream in(line);
  std::vector<std::string> w;
  for (std::string x; in >> x;) w.push_back(x);
  ASSERT_GE(w.size(), 11u) << line;
  EXPECT_EQ(w[0], "bench_1");
  EXPECT_EQ(w[1], "lab_p1");
  EXPECT_EQ(w[2], "200.0");
  EXPECT_EQ(w[3], "1400");
  EXPECT_EQ(w[4], "569");
  EXPECT_EQ(w[6], "255");
  EXPECT_EQ(w[7], "3");
  EXPECT_EQ(w[8], "(1.50");
  EXPECT_EQ(w[10], "2");
  EXPECT_EQ(w[11], "answering");

  // No server: no link figures, the FC "none".
  MonitorAggregator sil({}, kT0);
  const std::string quiet = FormatLabLine({0, "lab_p2", "", {}}, sil.Snapshot(kT0 + kMs));
  EXPECT_EQ(quiet.rfind("-", 0), 0u) << quiet;
  EXPECT_NE(quiet.find("none"), std::string::npos) << quiet;
}

}  // namespace
}  // namespace xvert::hil
