// The plant and the flight controller's model are separate inputs
// (ARCHITECTURE.md, "Plant and the controller's model"): the default FC
// vehicle, or the plant's own file named again, leaves every flight bit for
// bit as it was; an FC that believes in another vehicle flies differently,
// while the plant stays what its own file says; a mismatch factor of 1 on
// the FC's model changes nothing, another factor does.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "../support/scratch_dir.hpp"
#include "xvert/sim/campaign.hpp"
#include "xvert/sim/experiment.hpp"

namespace xvert::sim {
namespace {

const std::string kRoot = XVERT_SOURCE_DIR;

std::string HeavierVehicle(const test::ScratchDir& dir) {
  std::ifstream in(kRoot + "/config/xvert.yaml");
  std::ostringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string from = "mass_kg: 0.220 ";
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos);
  text.replace(at, from.size(), "mass_kg: 0.260 ");
  return dir.Write("heavier.yaml", text);
}

bool SameModel(const ctrl::ControlModel& a, const ctrl::ControlModel& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

SilResult Fly(const LoadedExperiment& e, ctrl::ControllerKind k) {
  SilSetup s = MakeSilSetup(e, k, 1);
  s.record = false;
  return RunSil(s);
}

TEST(FcModel, TheDefaultAndThePlantsOwnFileFlyBitIdentically) {
  const ExperimentConfig base = DefaultExperimentConfig(kRoot);
  ExperimentConfig same = base;
  same.fc_vehicle_path = base.vehicle_path;
  const LoadedExperiment a = LoadExperiment(base), b = LoadExperiment(same);
  EXPECT_TRUE(a.fc_matches_plant);
  EXPECT_TRUE(b.fc_matches_plant);
  EXPECT_EQ(a.config_hash, b.config_hash);
  for (ctrl::ControllerKind k : {ctrl::ControllerKind::kNdi, ctrl::ControllerKind::kIndi}) {
    EXPECT_TRUE(SameModel(MakeFlightControllerParams(a, k).model, MakeFlightControllerParams(b, k).model));
    const SilResult ra = Fly(a, k), rb = Fly(b, k);
    EXPECT_EQ(ra.metrics.rms_q, rb.metrics.rms_q);
    EXPECT_EQ(ra.metrics.mu, rb.metrics.mu);
  }
}

TEST(FcModel, AnFcThatBelievesInAnotherVehicleFliesDifferently) {
  const test::ScratchDir dir;
  const std::string heavier = HeavierVehicle(dir);
  const ExperimentConfig base = DefaultExperimentConfig(kRoot);
  ExperimentConfig mismatched = base;
  mismatched.fc_vehicle_path = heavier;
  const LoadedExperiment nominal = LoadExperiment(base), e = LoadExperiment(mismatched);
  EXPECT_FALSE(e.fc_matches_plant);
  EXPECT_NE(e.config_hash, nominal.config_hash);
  // The plant is still the nominal vehicle, trimmed as before; the FC's
  // model holds the heavier one and its trim.
  EXPECT_EQ(e.vehicle.mass_kg, 0.220);
  EXPECT_EQ(e.fc_vehicle.mass_kg, 0.260);
  EXPECT_EQ(e.trim.omega0_radps, nominal.trim.omega0_radps);
  EXPECT_GT(e.fc_trim.omega0_radps, e.trim.omega0_radps);
  const SilSetup s = MakeSilSetup(e, ctrl::ControllerKind::kIndi, 1);
  EXPECT_EQ(s.vehicle.mass_kg, 0.220);
  EXPECT_EQ(s.fc.model.mass_kg, 0.260f);
  EXPECT_GT(s.fc.model.omega_max_radps, 0.0f);
  for (ctrl::ControllerKind k : {ctrl::ControllerKind::kBnc, ctrl::ControllerKind::kNdi, ctrl::ControllerKind::kIndi}) {
    const SilResult r0 = Fly(nominal, k), r1 = Fly(e, k);
    EXPECT_NE(r0.metrics.rms_q_mean, r1.metrics.rms_q_mean) << ctrl::ToString(k);
    EXPECT_NE(r0.metrics.mu_mean, r1.metrics.mu_mean) << ctrl::ToString(k);
  }
  // The other way round, the old behaviour of --vehicle: the plant and the
  // FC both heavier.
  ExperimentConfig both = base;
  both.vehicle_path = heavier;
  const LoadedExperiment h = LoadExperiment(both);
  EXPECT_TRUE(h.fc_matches_plant);
  EXPECT_EQ(MakeSilSetup(h, ctrl::ControllerKind::kNdi, 1).vehicle.mass_kg, 0.260);
  EXPECT_EQ(MakeSilSetup(h, ctrl::ControllerKind::kNdi, 1).fc.model.mass_kg, 0.260f);
}

TEST(FcModel, AScaleOfOneOnTheFcModelChangesNothingAndAnotherDoes) {
  const LoadedExperiment e = LoadExperiment(DefaultExperimentConfig(kRoot));
  const ctrl::ControllerKind k = ctrl::ControllerKind::kNdi;
  const SilSetup plain = MakeSilSetup(e, k, 1);
  for (FcScaleParam p : {FcScaleParam::kG, FcScaleParam::kInertia, FcScaleParam::kMass}) {
    const SilSetup one = MakeCampaignSetup(e, k, nullptr, nullptr, p, 1.0, 1);
    EXPECT_TRUE(SameModel(one.fc.model, plain.fc.model)) << ToString(p);
    const SilSetup two = MakeCampaignSetup(e, k, nullptr, nullptr, p, 2.0, 1);
    EXPECT_FALSE(SameModel(two.fc.model, plain.fc.model)) << ToString(p);
    EXPECT_EQ(two.vehicle.mass_kg, plain.vehicle.mass_kg);  // the plant stays
  }
  const SilSetup g2 = MakeCampaignSetup(e, k, nullptr, nullptr, FcScaleParam::kG, 2.0, 1);
  EXPECT_EQ(g2.fc.model.g_diag.x, 2.0f * plain.fc.model.g_diag.x);
  const SilSetup j2 = MakeCampaignSetup(e, k, nullptr, nullptr, FcScaleParam::kInertia, 2.0, 1);
  EXPECT_FLOAT_EQ(j2.fc.model.inertia_inv.m[1][1], 0.5f * plain.fc.model.inertia_inv.m[1][1]);
  SilSetup a = MakeCampaignSetup(e, k, nullptr, nullptr, FcScaleParam::kG, 1.0, 1);
  SilSetup b = MakeCampaignSetup(e, k, nullptr, nullptr, FcScaleParam::kG, 2.0, 1);
  a.record = b.record = false;
  EXPECT_EQ(RunSil(a).metrics.rms_q, Fly(e, k).metrics.rms_q);
  EXPECT_NE(RunSil(b).metrics.rms_q_mean, Fly(e, k).metrics.rms_q_mean);
}

TEST(FcModel, SweepSpecs) {
  FcScaleParam p;
  std::vector<double> f;
  std::string err;
  ASSERT_TRUE(ParseFcScaleSweep("g:0.5:2:5", &p, &f, &err)) << err;
  EXPECT_EQ(p, FcScaleParam::kG);
  ASSERT_EQ(f.size(), 5u);
  EXPECT_EQ(f.front(), 0.5);
  EXPECT_NEAR(f[2], 1.0, 1e-15);
  EXPECT_EQ(f.back(), 2.0);
  EXPECT_FALSE(ParseFcScaleSweep("j:0.5:2:5", &p, &f, &err));
  EXPECT_FALSE(ParseFcScaleSweep("g:0:2:5", &p, &f, &err));
  EXPECT_FALSE(ParseFcScaleSweep("g:2:0.5:5", &p, &f, &err));
  EXPECT_FALSE(ParseFcScaleSweep("g:0.5:2:5x", &p, &f, &err));
  EXPECT_FALSE(ParseFcScaleSweep("inertia:0.5:2:1", &p, &f, &err));
}

}  // namespace
}  // namespace xvert::sim
