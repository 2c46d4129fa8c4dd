// The re-tuning tools: reading hil_server's latency log and report into a
// delay model (and refusing bad ones), synthetic delay specs, the gains file
// round trip, the objective, the search and the delay margin, and the
// command-line tool's refusals (no half-written gains file).
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "xvert/hil/latency_log.hpp"
#include "xvert/hil/tuner.hpp"
#include "xvert/sim/config_io.hpp"
#include "xvert/sim/dispersion_io.hpp"
#include "xvert/sim/experiment.hpp"

namespace {

namespace ctrl = xvert::ctrl;
namespace hil = xvert::hil;
namespace sim = xvert::sim;

const std::string kRoot = XVERT_SOURCE_DIR;
const char kMeta[] = "# xvert latency log v1; rig loopback; partition p; rate_hz 200; late_ms 5; lost_ms 100\n";
const char kHeader[] = "run_id,seq,send_ns,rx_ns,rtt_ns,fc_ns,network_ns,class,out_of_order,boot_id,kernel_timestamp\n";

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("xvert_tune_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  std::filesystem::path dir_;
};

// n exchanges of one run, 5 ms apart, with rtt_ms(i) and class cls(i).
template <typename Rtt, typename Cls>
std::string MakeLog(int n, Rtt rtt_ms, Cls cls, const std::string& meta = kMeta, double period_ms = 5.0) {
  std::ostringstream os;
  os << meta << kHeader;
  for (int i = 0; i < n; ++i) {
    const long long send = 1'000'000'000LL + static_cast<long long>(i * period_ms * 1e6);
    const std::string c = cls(i);
    const long long rtt = c == "lost" ? 0 : static_cast<long long>(rtt_ms(i) * 1e6);
    os << "7," << i << "," << send << "," << (c == "lost" ? 0 : send + rtt) << "," << rtt << ",1000," << rtt - 1000
       << "," << c << ",0,99,1\n";
  }
  return os.str();
}

using LatencyLog = TempDir;

TEST_F(LatencyLog, ReadsCountsDelaysAndRate) {
  const std::string p = Write("log.csv", MakeLog(
      400, [](int i) { return 18.0 + (i % 5); },
      [](int i) { return i % 100 == 3 ? "lost" : (i % 50 == 7 ? "duplicate" : "late"); }));
  const hil::LatencyLogData d = hil::ReadLatencyLog(p);
  EXPECT_EQ(d.meta.rig, "loopback");
  EXPECT_EQ(d.meta.partition, "p");
  EXPECT_DOUBLE_EQ(d.meta.rate_hz, 200.0);
  EXPECT_DOUBLE_EQ(d.meta.lost_ms, 100.0);
  EXPECT_EQ(d.rows, 400u);
  EXPECT_EQ(d.lost, 4u);
  EXPECT_EQ(d.duplicate, 8u);
  EXPECT_EQ(d.late, 388u);
  EXPECT_EQ(d.rtt_s.size(), 388u);
  EXPECT_EQ(d.runs, 1u);
  EXPECT_NEAR(d.send_period_s, 0.005, 1e-9);
  EXPECT_NEAR(d.loss_fraction(), 4.0 / 392.0, 1e-12);
  for (double r : d.rtt_s) {
    EXPECT_GE(r, 0.018 - 1e-12);
    EXPECT_LE(r, 0.022 + 1e-12);
  }
  EXPECT_NO_THROW(hil::CheckLatencyLog(d, {"loopback", 200.0}));

  // The model: every answered round trip plus the DDS hops, the loss.
  const sim::DelayModel m = hil::DelayModelFromLog(d, 100e-6);
  EXPECT_EQ(m.kind(), sim::DelayModel::Kind::kEmpirical);
  EXPECT_NEAR(m.loss(), 4.0 / 392.0, 1e-12);
  EXPECT_NEAR(m.Quantile(0.0), 0.0181, 1e-9);
  EXPECT_NEAR(m.Quantile(1.0), 0.0221, 1e-9);
  EXPECT_NEAR(m.Quantile(0.5), 0.0201, 1e-9);
}

TEST_F(LatencyLog, RefusesBadFilesWithTheLineAndTheReason) {
  struct Case {
    const char* name;
    std::string text;
    const char* message;
  };
  const auto late = [](int) { return "late"; };
  const auto rtt = [](int) { return 20.0; };
  const std::string good = MakeLog(10, rtt, late);
  std::string truncated = good.substr(0, good.size() - 12);  // last row cut
  std::string non_number = good;
  non_number.replace(non_number.find("7,3,"), 4, "7,x3,");
  std::string bad_class = good;
  bad_class.replace(bad_class.rfind("late"), 4, "slow");
  const Case cases[] = {
      {"empty", "", "empty file"},
      {"no_meta", std::string(kHeader) + "7,0,1,2,1,1,0,late,0,1,1\n", "not an xvert latency log"},
      {"meta_lacks_rate", "# xvert latency log v1; rig r; partition p; late_ms 5; lost_ms 100\n" + std::string(kHeader),
       "lacks 'rate_hz'"},
      {"bad_rate", "# xvert latency log v1; rig r; partition p; rate_hz fast; late_ms 5; lost_ms 100\n", "rate_hz"},
      {"no_header", kMeta, "no header line"},
      {"wrong_header", std::string(kMeta) + "a,b,c\n", "header is 'a,b,c'"},
      {"header_only", std::string(kMeta) + kHeader, "no exchanges"},
      {"truncated", truncated, ":12: "},
      {"non_number", non_number, "is not an integer"},
      {"bad_class", bad_class, "class 'slow'"},
      {"all_lost", MakeLog(10, rtt, [](int) { return "lost"; }), "no answered exchange"},
  };
  for (const Case& c : cases) {
    const std::string p = Write(std::string(c.name) + ".csv", c.text);
    try {
      hil::ReadLatencyLog(p);
      ADD_FAILURE() << c.name << ": accepted";
    } catch (const hil::LatencyLogError& e) {
      EXPECT_NE(std::string(e.what()).find(c.message), std::string::npos) << c.name << ": " << e.what();
      EXPECT_EQ(std::string(e.what()).rfind(p, 0), 0u) << c.name << ": names the file: " << e.what();
    }
  }
  EXPECT_THROW(hil::ReadLatencyLog(Path("missing.csv")), hil::LatencyLogError);
}

TEST_F(LatencyLog, RefusesAnotherRigRateOrAHopelessLink) {
  const auto late = [](int) { return "late"; };
  const auto rtt = [](int) { return 20.0; };
  const hil::LatencyLogData ok = hil::ReadLatencyLog(Write("ok.csv", MakeLog(50, rtt, late)));
  try {
    hil::CheckLatencyLog(ok, {"bench2", 200.0});
    ADD_FAILURE() << "another rig accepted";
  } catch (const hil::LatencyLogError& e) {
    EXPECT_NE(std::string(e.what()).find("from rig 'loopback'"), std::string::npos) << e.what();
  }
  try {
    hil::CheckLatencyLog(ok, {"", 500.0});
    ADD_FAILURE() << "another rate accepted";
  } catch (const hil::LatencyLogError& e) {
    EXPECT_NE(std::string(e.what()).find("written at 200 Hz"), std::string::npos) << e.what();
  }
  // Metadata says 200 Hz, the frames say 100 Hz.
  const hil::LatencyLogData slow = hil::ReadLatencyLog(Write("slow.csv", MakeLog(50, rtt, late, kMeta, 10.0)));
  try {
    hil::CheckLatencyLog(slow, {"", 200.0});
    ADD_FAILURE() << "frames 10 ms apart accepted as 200 Hz";
  } catch (const hil::LatencyLogError& e) {
    EXPECT_NE(std::string(e.what()).find("10.000 ms apart"), std::string::npos) << e.what();
  }
  const hil::LatencyLogData lossy =
      hil::ReadLatencyLog(Write("lossy.csv", MakeLog(50, rtt, [](int i) { return i % 3 ? "lost" : "late"; })));
  EXPECT_THROW(hil::CheckLatencyLog(lossy, {"", 200.0}), hil::LatencyLogError);
}

TEST_F(LatencyLog, RotatedPartsReadAsOne) {
  const auto late = [](int) { return "late"; };
  const hil::LatencyLogData a = hil::ReadLatencyLog(Write("a.csv", MakeLog(30, [](int) { return 20.0; }, late)));
  const hil::LatencyLogData b =
      hil::ReadLatencyLog(Write("b.csv", MakeLog(20, [](int) { return 30.0; }, [](int i) { return i < 5 ? "lost" : "late"; })));
  const hil::LatencyLogData m = hil::MergeLatencyLogs({a, b});
  EXPECT_EQ(m.rows, 50u);
  EXPECT_EQ(m.rtt_s.size(), 45u);
  EXPECT_EQ(m.lost, 5u);
  EXPECT_NEAR(m.loss_fraction(), 5.0 / 50.0, 1e-12);
  EXPECT_NEAR(m.send_period_s, 0.005, 1e-9);
  const hil::LatencyLogData other = hil::ReadLatencyLog(Write(
      "c.csv", MakeLog(10, [](int) { return 20.0; }, late,
                       "# xvert latency log v1; rig bench2; partition p; rate_hz 200; late_ms 5; lost_ms 100\n")));
  EXPECT_THROW(hil::MergeLatencyLogs({a, other}), hil::LatencyLogError);
  EXPECT_THROW(hil::MergeLatencyLogs({}), hil::LatencyLogError);
}

TEST_F(LatencyLog, ServerReportGivesAQuantileFunctionAndTheHop) {
  const std::string p = Write("hil_server.json", R"({
  "frames_sent": 1000, "lost": 10, "late": 990,
  "dds_hop_out": {"count": 1000, "min_ns": 20000, "p50_ns": 40000, "p90_ns": 90000, "p99_ns": 280000, "p999_ns": 900000, "max_ns": 3000000},
  "rtt": {"count": 990, "min_ns": 19000000, "p50_ns": 19800000, "p90_ns": 20800000, "p99_ns": 22100000, "p999_ns": 22900000, "max_ns": 27700000}
})");
  double hop = 0.0;
  const sim::DelayModel m = hil::DelayModelFromServerReport(p, 0.0001, &hop);
  EXPECT_NEAR(hop, 40e-6, 1e-12);
  EXPECT_NEAR(m.loss(), 0.01, 1e-12);
  EXPECT_NEAR(m.Quantile(0.5), 0.0198 + 0.0001, 2e-5);
  EXPECT_GE(m.Quantile(0.0), 0.0190 + 0.0001 - 1e-9);
  EXPECT_LE(m.Quantile(1.0), 0.0277 + 0.0001 + 1e-9);
  for (double q = 0.01; q < 1.0; q += 0.01) EXPECT_LE(m.Quantile(q - 0.01), m.Quantile(q));

  EXPECT_THROW(hil::DelayModelFromServerReport(Write("bad.json", "{\"rtt\": [1, 2"), 0.0), hil::LatencyLogError);
  EXPECT_THROW(hil::DelayModelFromServerReport(Write("other.json", "{\"frames\": 3}"), 0.0), hil::LatencyLogError);
  EXPECT_THROW(hil::DelayModelFromServerReport(Path("none.json"), 0.0), hil::LatencyLogError);
}

using DelaySpec = TempDir;

TEST_F(DelaySpec, ParsesEverySyntheticModel) {
  sim::DelayModel m;
  std::string err;
  ASSERT_TRUE(sim::DelayModel::FromSpec("constant:20", 0.01, &m, &err)) << err;
  EXPECT_EQ(m.kind(), sim::DelayModel::Kind::kConstant);
  EXPECT_DOUBLE_EQ(m.Quantile(0.7), 0.020);
  EXPECT_DOUBLE_EQ(m.loss(), 0.01);
  ASSERT_TRUE(sim::DelayModel::FromSpec("uniform:10:30", 0.0, &m, &err)) << err;
  EXPECT_NEAR(m.Quantile(0.5), 0.020, 1e-12);
  ASSERT_TRUE(sim::DelayModel::FromSpec("normal:20:2", 0.0, &m, &err)) << err;
  EXPECT_NEAR(m.Quantile(0.5), 0.020, 1e-9);
  EXPECT_NEAR(m.Quantile(0.8413447), 0.022, 1e-6);
  ASSERT_TRUE(sim::DelayModel::FromSpec("none", 0.0, &m, &err)) << err;
  EXPECT_FALSE(m.enabled());
  const std::string f = Write("d.txt", "# measured\n19.5\n\n20.5  # one\n21.5\n");
  ASSERT_TRUE(sim::DelayModel::FromSpec("empirical:" + f, 0.0, &m, &err)) << err;
  EXPECT_EQ(m.samples().size(), 3u);
  EXPECT_NEAR(m.Quantile(0.0), 0.0195, 1e-12);

  for (const std::string bad : {"constant", "constant:", "constant:x", "constant:-1", "uniform:30:10", "normal:20",
                                "gamma:1:2", "constant:20:5", "empirical:"}) {
    EXPECT_FALSE(sim::DelayModel::FromSpec(bad, 0.0, &m, &err)) << bad;
    EXPECT_FALSE(err.empty()) << bad;
  }
  EXPECT_FALSE(sim::DelayModel::FromSpec("empirical:" + Write("bad.txt", "20\nabc\n"), 0.0, &m, &err));
  EXPECT_NE(err.find(":2: 'abc'"), std::string::npos) << err;
  EXPECT_FALSE(sim::DelayModel::FromSpec("empirical:" + Write("empty.txt", "# nothing\n"), 0.0, &m, &err));
  EXPECT_FALSE(sim::DelayModel::FromSpec("constant:20", 1.0, &m, &err));  // loss must be < 1
}

using GainsFile = TempDir;

TEST_F(GainsFile, FormatReadsBackBitForBit) {
  for (const char* preset : {"sim", "hitl", "exp"}) {
    sim::GainPreset g = sim::LoadGains(kRoot + "/config/gains/" + preset + ".yaml");
    // Values no decimal of few digits holds.
    g.bnc.k_ap.y = std::nextafter(411.9f, 1e9f);
    g.indi.tau_cf_s = 0.0f;
    g.indi.lambda = 1.0f / 3.0f;
    const std::string p = Write(std::string(preset) + ".yaml", sim::FormatGainPreset(g, {"a comment", ""}));
    const sim::GainPreset r = sim::LoadGains(p);
    EXPECT_EQ(r.name, g.name);
    EXPECT_EQ(r.dt_s, g.dt_s);
    EXPECT_EQ(r.madgwick.beta, g.madgwick.beta);
    EXPECT_EQ(r.vertical.alpha, g.vertical.alpha);
    EXPECT_EQ(r.vertical.filter_tau_s, g.vertical.filter_tau_s);
    EXPECT_EQ(r.velocity.k_pd, g.velocity.k_pd);
    EXPECT_EQ(r.velocity.k_u, g.velocity.k_u);
    EXPECT_EQ(r.g_diag, g.g_diag);
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(r.bnc.k_ap[i], g.bnc.k_ap[i]);
      EXPECT_EQ(r.bnc.k_ad[i], g.bnc.k_ad[i]);
      EXPECT_EQ(r.ndi.k_w[i], g.ndi.k_w[i]);
      EXPECT_EQ(r.ndi.k_q[i], g.ndi.k_q[i]);
      EXPECT_EQ(r.indi.k_w[i], g.indi.k_w[i]);
      EXPECT_EQ(r.indi.k_q[i], g.indi.k_q[i]);
    }
    EXPECT_EQ(r.indi.omega_sd_radps, g.indi.omega_sd_radps);
    EXPECT_EQ(r.indi.zeta_sd, g.indi.zeta_sd);
    EXPECT_EQ(r.indi.tau_cf_s, g.indi.tau_cf_s);
    EXPECT_EQ(r.indi.lambda, g.indi.lambda);
  }
}

// A problem over the shipped configuration: one seed, the benchmark.
hil::TuneProblem Problem(ctrl::ControllerKind kind, const char* preset, const sim::DelayModel& d) {
  sim::ExperimentConfig c = sim::DefaultExperimentConfig(kRoot);
  c.gains_path = kRoot + "/config/gains/" + preset + ".yaml";
  hil::TuneProblem p;
  p.experiment = sim::LoadExperiment(c);
  p.kind = kind;
  p.delay = d;
  p.seeds = {1, 2};
  return p;
}

TEST(Tuner, BoundsOverridesAreChecked) {
  std::vector<hil::TuneParam> s = hil::DefaultTuneSpace(ctrl::ControllerKind::kIndi);
  ASSERT_EQ(s.size(), 9u);
  hil::OverrideBounds(ctrl::ControllerKind::kIndi, "indi.tau_cf=0:0.02", &s);
  EXPECT_DOUBLE_EQ(s.back().hi, 0.02);
  for (const char* bad : {"indi.tau_cf", "indi.tau_cf=0", "indi.tau_cf=a:1", "indi.tau_cf=0.1:0.01",
                          "bnc.k_ap.x=1:2", "indi.k_w.x=0:10", "indi.tau_cf=-1:1"}) {
    EXPECT_THROW(hil::OverrideBounds(ctrl::ControllerKind::kIndi, bad, &s), std::invalid_argument) << bad;
  }
  EXPECT_EQ(hil::DefaultTuneSpace(ctrl::ControllerKind::kBnc).size(), 6u);
  EXPECT_EQ(hil::DefaultTuneSpace(ctrl::ControllerKind::kNdi).size(), 6u);
}

TEST(Tuner, EvaluationIsReproducibleAndScoresACrashAboveAnyFlight) {
  const hil::TuneProblem p = Problem(ctrl::ControllerKind::kIndi, "sim", sim::DelayModel::Constant(0.020));
  const hil::Evaluation a = hil::Evaluate(p, p.experiment.gains);
  const hil::Evaluation b = hil::Evaluate(p, p.experiment.gains);
  EXPECT_EQ(a.objective, b.objective);
  // The paper's simulation INDI (tau_CF 10 ms, lambda 0.2) does not survive 20 ms.
  EXPECT_FALSE(a.flown);
  EXPECT_EQ(a.seeds_crashed, 2);
  EXPECT_GE(a.objective, 1.0);
  EXPECT_LE(a.objective, 2.0);
  // Without the delay it flies, and scores below any crash.
  const sim::DelayModel none = sim::DelayModel::None();
  const hil::Evaluation z = hil::Evaluate(p, p.experiment.gains, &none);
  EXPECT_TRUE(z.flown);
  EXPECT_LT(z.objective, 0.05);
  EXPECT_NEAR(z.objective, z.rms_q_mean + z.mu_mean, 1e-12);
}

TEST(Tuner, RobustEvaluationFliesEachPlantAndScoresMeanPlusRiskTimesP90) {
  // INDI with the HITL gains under 4.5 ms, one seed, on 4 airframes drawn
  // from the shipped dispersion file: 4 flights, the same in every
  // evaluation (common random numbers).
  hil::TuneProblem p = Problem(ctrl::ControllerKind::kIndi, "hitl", sim::DelayModel::Constant(0.0045));
  p.seeds = {1};
  const sim::LoadedExperiment& e = p.experiment;
  p.dispersions = sim::LoadDispersions(kRoot + "/config/dispersions/xvert.yaml", e.vehicle, e.sensors, e.wind);
  p.plants = sim::DrawPlants(p.dispersions, e.vehicle, e.sensors, 1, 4, e.wind);
  p.risk_weight = 0.5;
  p.max_crash_fraction = 1.0;
  const hil::Evaluation a = hil::Evaluate(p, e.gains);
  const hil::Evaluation b = hil::Evaluate(p, e.gains);
  EXPECT_EQ(a.seeds, 4);
  ASSERT_EQ(a.no_takeoff, 0);  // these four airframes all climb
  EXPECT_EQ(a.objective, b.objective);
  EXPECT_EQ(a.objective, a.objective_mean + 0.5 * a.objective_p90);
  EXPECT_LE(a.objective_mean, a.objective_p90);
  EXPECT_LE(a.objective_p90, a.objective_p95);
  // Each plant alone (a constant delay draws nothing, so the flight index
  // that seeds the draws does not matter): the mean is theirs, the p90 lies
  // between the worst two of them.
  double sum = 0.0;
  std::vector<double> each;
  for (const sim::PlantSample& plant : std::vector<sim::PlantSample>(p.plants)) {
    hil::TuneProblem one = p;
    one.plants = {plant};
    const hil::Evaluation ev = hil::Evaluate(one, e.gains);
    EXPECT_EQ(ev.objective_p90, ev.objective_mean);
    sum += ev.objective_mean / 4.0;
    each.push_back(ev.objective_mean);
  }
  EXPECT_NEAR(a.objective_mean, sum, 1e-12);
  std::sort(each.begin(), each.end());
  EXPECT_GE(a.objective_p90, each[2]);
  EXPECT_LE(a.objective_p90, each[3]);
  // The dispersed airframes are not the nominal one.
  hil::TuneProblem nominal = p;
  nominal.plants.clear();
  EXPECT_NE(hil::Evaluate(nominal, e.gains).objective_mean, a.objective_mean);
}

TEST(Tuner, FindsGainsThatFlyTheDelayAndLowersThem) {
  // BNC from the simulation gains under a constant 20 ms: the issue's figure
  // is a 30 % better objective; a short search already gets there.
  hil::TuneProblem p = Problem(ctrl::ControllerKind::kBnc, "sim", sim::DelayModel::Constant(0.020));
  p.seeds = {1};
  hil::TuneOptions o;
  o.max_evaluations = 60;
  const hil::TuneResult r = hil::Tune(p, p.experiment.gains, o);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_TRUE(r.best.flown);
  EXPECT_LE(r.best.objective, 0.7 * r.start.objective) << r.start.objective << " -> " << r.best.objective;
  EXPECT_LE(r.evaluations, 61);
  // The paper's observation (4.4.2): lower gains under delay.
  for (int i = 0; i < 3; ++i) EXPECT_LT(r.best_gains.bnc.k_ad[i], p.experiment.gains.bnc.k_ad[i]) << i;
  // Only BNC's gains moved; everything else is the start's.
  EXPECT_EQ(r.best_gains.indi.lambda, p.experiment.gains.indi.lambda);
  EXPECT_EQ(r.best_gains.ndi.k_w.y, p.experiment.gains.ndi.k_w.y);
  EXPECT_EQ(r.best_gains.velocity.k_pd, p.experiment.gains.velocity.k_pd);
}

TEST(Tuner, BoundsThatExcludeEveryStableGainAreAnError) {
  // INDI with a large increment scaling and a slow command filter pinned:
  // nothing in the box survives 20 ms.
  hil::TuneProblem p = Problem(ctrl::ControllerKind::kIndi, "sim", sim::DelayModel::Constant(0.020));
  p.seeds = {1};
  hil::TuneOptions o;
  o.space = hil::DefaultTuneSpace(p.kind);
  hil::OverrideBounds(p.kind, "indi.lambda=0.8:1", &o.space);
  hil::OverrideBounds(p.kind, "indi.tau_cf=0.04:0.05", &o.space);
  hil::OverrideBounds(p.kind, "indi.omega_sd=5:10", &o.space);
  o.max_evaluations = 40;
  const hil::TuneResult r = hil::Tune(p, p.experiment.gains, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("no gain set within the bounds flew"), std::string::npos) << r.error;
}

TEST(Tuner, DelayMarginStopsAtTheFirstCrash) {
  const hil::TuneProblem p = Problem(ctrl::ControllerKind::kIndi, "sim", sim::DelayModel::None());
  double margin = 0.0;
  const std::vector<hil::MarginPoint> pts = hil::SweepDelay(p, p.experiment.gains, {0.0, 0.005, 0.010, 0.015}, &margin);
  ASSERT_EQ(pts.size(), 4u);
  EXPECT_TRUE(pts[0].eval.flown);
  EXPECT_TRUE(pts[1].eval.flown);
  EXPECT_FALSE(pts[2].eval.flown);  // the paper's simulation INDI: one step late flies, two do not
  EXPECT_DOUBLE_EQ(margin, 0.005);
  EXPECT_LT(pts[0].eval.objective, pts[1].eval.objective);
}

// The command-line tool: refusals exit 2 with the reason, and never leave a
// gains file behind (nor touch an existing one).
using TuneCli = TempDir;

int RunTool(const std::string& args, std::string* err) {
  const std::string cmd = std::string(XVERT_HIL_TUNE) + " " + args + " 2>&1";
  FILE* f = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (f && std::fgets(buf, sizeof buf, f)) out += buf;
  const int st = f ? ::pclose(f) : -1;
  *err = out;
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST_F(TuneCli, BadInputIsAClearErrorAndWritesNothing) {
  const std::string out = Path("tuned.yaml");
  const std::string keep = Write("keep.yaml", "previous contents\n");
  struct Case {
    std::string args;
    const char* message;
  };
  const auto late = [](int) { return "late"; };
  const auto rtt = [](int) { return 20.0; };
  const std::string other_rig =
      Write("rig2.csv", MakeLog(50, rtt, late,
                                "# xvert latency log v1; rig bench2; partition p; rate_hz 200; late_ms 5; lost_ms 100\n"));
  const std::string other_rate =
      Write("rate.csv", MakeLog(50, rtt, late,
                                "# xvert latency log v1; rig loopback; partition p; rate_hz 100; late_ms 10; lost_ms 100\n",
                                10.0));
  const Case cases[] = {
      {"--latency-log " + Write("empty.csv", ""), "empty file"},
      {"--latency-log " + Write("corrupt.csv", std::string(kMeta) + kHeader + "7,1,2,3\n"), "4 fields"},
      {"--latency-log " + other_rig, "from rig 'bench2'"},
      {"--latency-log " + other_rate, "written at 100 Hz"},
      {"--delay constant:20 --bounds indi.lambda=0.8:1 --bounds indi.tau_cf=0.04:0.05 --bounds indi.omega_sd=5:10 "
       "--seeds 1 --max-evals 30",
       "no gain set within the bounds flew"},
      {"--delay constant:20 --bounds indi.nothing=1:2", "is not a tuned gain"},
      {"--delay constant:5 --dispersions " + Write("nodisp.yaml", "sampling: latin_hypercube\nparameters:\n  nothing.at_all: {normal: 1}\n"),
       "nothing.at_all"},
  };
  for (const Case& c : cases) {
    for (const std::string& target : {out, keep}) {
      std::string msg;
      const int rc = RunTool("tune --controller INDI --quiet " + c.args + " --out " + target, &msg);
      EXPECT_EQ(rc, 2) << c.args << "\n" << msg;
      EXPECT_NE(msg.find(c.message), std::string::npos) << c.args << "\n" << msg;
    }
    EXPECT_FALSE(std::filesystem::exists(out)) << c.args;
    std::ifstream in(keep);
    std::string line;
    std::getline(in, line);
    EXPECT_EQ(line, "previous contents") << c.args;
  }
  // No temporaries left behind either.
  for (const auto& e : std::filesystem::directory_iterator(dir_))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
}

TEST_F(TuneCli, WritesAGainsFileRtSimReadsAndTheFirmwareHeader) {
  const std::string out = Path("tuned.yaml"), header = Path("tuned.hpp"), report = Path("tuned.md");
  std::string msg;
  const int rc = RunTool("tune --controller BNC --quiet --delay constant:20 --seeds 1 --max-evals 30 --out " + out +
                         " --header-out " + header + " --report " + report,
                     &msg);
  ASSERT_EQ(rc, 0) << msg;
  const sim::GainPreset g = sim::LoadGains(out);
  EXPECT_EQ(g.name, "sim_tuned_BNC");
  std::ifstream h(header);
  const std::string text((std::istreambuf_iterator<char>(h)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("kFlightControllerParams"), std::string::npos);
  EXPECT_NE(text.find("kGainPreset[] = \"sim_tuned_BNC\""), std::string::npos);
  std::ifstream r(report);
  const std::string rep((std::istreambuf_iterator<char>(r)), std::istreambuf_iterator<char>());
  EXPECT_NE(rep.find("| bnc.k_ad.x |"), std::string::npos);
  EXPECT_NE(rep.find("improvement under the delay"), std::string::npos);
}

}  // namespace
