// The dispersions of a Monte Carlo campaign (rt_sim/README.md, "Monte
// Carlo"): every sample reproducible from (file, seed, samples, index), the
// Latin hypercube's strata, the distributions' moments within statistical
// bounds, the shipped file, and every class of bad input rejected on one
// line naming the file, line and key.
#include "xvert/sim/dispersion.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>
#include <string>

#include "../support/scratch_dir.hpp"
#include "xvert/sim/config_io.hpp"
#include "xvert/sim/dispersion_io.hpp"
#include "xvert/sim/statistics.hpp"
#include "xvert/sim/trim.hpp"

namespace xvert::sim {
namespace {

const std::string kVehicle = std::string(XVERT_SOURCE_DIR) + "/config/xvert.yaml";
const std::string kShipped = std::string(XVERT_SOURCE_DIR) + "/config/dispersions/xvert.yaml";

struct Nominal {
  VehicleParams v = LoadVehicle(kVehicle);
  SensorParams s = LoadSensors(kVehicle);
};

// A sample holding every parameter of the set at its nominal value.
PlantSample NominalSample(const DispersionSet& set, const Nominal& n) {
  PlantSample p;
  for (const Dispersion& d : set.items)
    p.values.push_back(DispersedParameters()[d.parameter].get(n.v, n.s, WindParams{}));
  return p;
}

Dispersion Of(const char* name, DistributionKind k, double a, double b = 0.0) {
  Dispersion d;
  d.parameter = FindDispersedParameter(name);
  EXPECT_GE(d.parameter, 0) << name;
  d.kind = k;
  d.a = a;
  d.b = b;
  return d;
}

double Mean(const std::vector<double>& x) { return std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(x.size()); }
double Sd(const std::vector<double>& x) {
  const double m = Mean(x);
  double s = 0.0;
  for (double v : x) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(x.size() - 1));
}

TEST(Dispersion, EverySampleIsReproducibleFromFileSeedAndIndex) {
  const Nominal n;
  const DispersionSet set = LoadDispersions(kShipped, n.v, n.s);
  const std::vector<PlantSample> a = DrawPlants(set, n.v, n.s, 7, 50);
  const std::vector<PlantSample> b = DrawPlants(LoadDispersions(kShipped, n.v, n.s), n.v, n.s, 7, 50);
  ASSERT_EQ(a.size(), 50u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].index, static_cast<int>(i));
    EXPECT_EQ(a[i].values, b[i].values) << "sample " << i;
    EXPECT_EQ(a[i].noise_seed, b[i].noise_seed);
    EXPECT_EQ(a[i].noise_seed, SampleNoiseSeed(7, static_cast<int>(i)));
  }
  // Another seed, another design; distinct noise seeds within a campaign.
  const std::vector<PlantSample> c = DrawPlants(set, n.v, n.s, 8, 50);
  EXPECT_NE(a[0].values, c[0].values);
  std::set<std::uint64_t> seeds;
  for (const auto& p : a) seeds.insert(p.noise_seed);
  EXPECT_EQ(seeds.size(), a.size());
  // A column is keyed by its parameter's name: dropping the other
  // parameters leaves the mass's draws as they were.
  DispersionSet only_mass;
  for (const Dispersion& d : set.items)
    if (std::string(DispersedParameters()[d.parameter].name) == "geometry.mass_kg") only_mass.items.push_back(d);
  ASSERT_EQ(only_mass.items.size(), 1u);
  const std::size_t j = static_cast<std::size_t>(
      std::find_if(set.items.begin(), set.items.end(), [&](const Dispersion& d) { return d.parameter == only_mass.items[0].parameter; }) -
      set.items.begin());
  const std::vector<PlantSample> m = DrawPlants(only_mass, n.v, n.s, 7, 50);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(m[i].values[0], a[i].values[j]);
}

TEST(Dispersion, LatinHypercubeHasOneSampleInEveryStratum) {
  for (int n : {1, 2, 7, 200, 1000}) {
    for (const char* name : {"geometry.mass_kg", "propulsion.ct", "sensors.gyr_bias_radps.x"}) {
      const std::vector<double> u = LatinHypercubeColumn(3, name, n);
      ASSERT_EQ(u.size(), static_cast<std::size_t>(n));
      std::vector<int> strata;
      for (double x : u) {
        ASSERT_GE(x, 0.0);
        ASSERT_LT(x, 1.0);
        strata.push_back(static_cast<int>(std::floor(x * n)));
      }
      std::sort(strata.begin(), strata.end());
      for (int k = 0; k < n; ++k) ASSERT_EQ(strata[static_cast<std::size_t>(k)], k) << name << ", n = " << n;
    }
  }
  // Two parameters' orders are not the same permutation.
  EXPECT_NE(LatinHypercubeColumn(3, "geometry.mass_kg", 50), LatinHypercubeColumn(3, "propulsion.ct", 50));
}

TEST(Dispersion, MomentsWithinStatisticalBounds) {
  // Bounds of 4 standard errors of iid draws: a Latin hypercube's means are
  // tighter still, so these hold with room and can still fail on a wrong
  // transform (a wrong sigma, scale, centre or truncation).
  const int n = 4000;
  const double se = 1.0 / std::sqrt(static_cast<double>(n));
  auto draw = [&](const Dispersion& d, double nominal) {
    std::vector<double> x;
    for (double u : LatinHypercubeColumn(11, DispersedParameters()[d.parameter].name, n))
      x.push_back(DispersedValue(d, nominal, u));
    return x;
  };
  // A normal truncated at 3 sigma: variance sigma^2 (1 - 2 k phi(k) / (2 Phi(k) - 1)), k = 3.
  const double k = kTruncationSigma;
  const double phi = std::exp(-0.5 * k * k) / std::sqrt(2.0 * 3.14159265358979323846);
  const double trunc_sd = std::sqrt(1.0 - 2.0 * k * phi / std::erf(k / std::sqrt(2.0)));
  EXPECT_NEAR(trunc_sd, 0.9866, 1e-3);
  {
    const std::vector<double> x = draw(Of("geometry.mass_kg", DistributionKind::kNormal, 0.01), 0.22);
    EXPECT_NEAR(Mean(x), 0.22, 4 * 0.01 * se);
    EXPECT_NEAR(Sd(x), 0.01 * trunc_sd, 0.01 * 0.05);
    EXPECT_GE(*std::min_element(x.begin(), x.end()), 0.22 - 3 * 0.01);
    EXPECT_LE(*std::max_element(x.begin(), x.end()), 0.22 + 3 * 0.01);
    EXPECT_LT(*std::min_element(x.begin(), x.end()), 0.22 - 2.5 * 0.01);  // the tails are reached
  }
  {
    const std::vector<double> x = draw(Of("propulsion.battery_v", DistributionKind::kUniform, 0.6), 7.4);
    EXPECT_NEAR(Mean(x), 7.4, 4 * 0.6 / std::sqrt(3.0) * se);
    EXPECT_NEAR(Sd(x), 0.6 / std::sqrt(3.0), 0.6 * 0.03);
    EXPECT_GE(*std::min_element(x.begin(), x.end()), 6.8);
    EXPECT_LT(*std::max_element(x.begin(), x.end()), 8.0);
  }
  {
    const std::vector<double> x = draw(Of("propulsion.ct", DistributionKind::kScaleNormal, 0.05), 0.1342);
    EXPECT_NEAR(Mean(x), 0.1342, 4 * 0.1342 * 0.05 * se);
    EXPECT_NEAR(Sd(x), 0.1342 * 0.05 * trunc_sd, 0.1342 * 0.05 * 0.05);
  }
  {
    const std::vector<double> x =
        draw(Of("sensors.gyr_sigma_radps", DistributionKind::kScaleUniform, 0.5, 2.0), 0.03);
    EXPECT_NEAR(Mean(x), 0.03 * 1.25, 4 * 0.03 * 1.5 / std::sqrt(12.0) * se);
    EXPECT_GE(*std::min_element(x.begin(), x.end()), 0.015);
    EXPECT_LT(*std::max_element(x.begin(), x.end()), 0.06);
  }
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-9);
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.001), -3.090232306167813, 1e-9);
}

TEST(Dispersion, ShippedFileGivesPhysicalPlantsAndMovesWhatItNames) {
  const Nominal n;
  const DispersionSet set = LoadDispersions(kShipped, n.v, n.s);
  EXPECT_GE(set.items.size(), 30u);
  const std::vector<PlantSample> plants = DrawPlants(set, n.v, n.s, 1, 200);
  double mass_lo = 1e9, mass_hi = 0.0;
  for (const PlantSample& p : plants) {
    VehicleParams v = n.v;
    SensorParams s = n.s;
    ApplyPlantSample(set, p, &v, &s);
    ASSERT_GT(v.mass_kg, 0.0);
    mass_lo = std::min(mass_lo, v.mass_kg);
    mass_hi = std::max(mass_hi, v.mass_kg);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(v.inertia_kgm2, Eigen::EigenvaluesOnly);
    const Eigen::Vector3d m = eig.eigenvalues();
    ASSERT_GT(m(0), 0.0);
    ASSERT_GE(m(0) + m(1), m(2));
    ASSERT_GT(v.elevon_effectiveness, 0.0);
    ASSERT_GT(v.ct[0], 0.0);
    ASSERT_LT(v.c_m_q, 0.0);
    // The propellers, wing and feet move together with the CG.
    ASSERT_NEAR(v.prop_pos_right_m.x() - v.contact_points_m[0].x(), n.v.prop_pos_right_m.x() - n.v.contact_points_m[0].x(), 1e-12);
  }
  EXPECT_LT(mass_lo, 0.22 - 0.02);
  EXPECT_GT(mass_hi, 0.22 + 0.02);
}

TEST(Dispersion, NominalValuesLeaveThePlantAsItWas) {
  const Nominal n;
  const DispersionSet set = LoadDispersions(kShipped, n.v, n.s);
  const PlantSample p = NominalSample(set, n);
  VehicleParams v = n.v;
  SensorParams s = n.s;
  ApplyPlantSample(set, p, &v, &s);
  EXPECT_EQ(v.inertia_kgm2, n.v.inertia_kgm2);
  EXPECT_EQ(v.ct, n.v.ct);
  EXPECT_EQ(v.prop_pos_left_m, n.v.prop_pos_left_m);
  EXPECT_EQ(s.acc_scale, n.s.acc_scale);
  EXPECT_EQ(v.mass_kg, n.v.mass_kg);
}

// The hover trim of a sample at the nominal values is the nominal trim; the
// screen keeps exactly the airframes at or below the throttle, in order, and
// names the others.
TEST(Dispersion, HoverScreenKeepsExactlyTheAirframesAtOrBelowTheThrottle) {
  const Nominal n;
  const DispersionSet set = LoadDispersions(kShipped, n.v, n.s);
  EXPECT_EQ(DispersedHoverTrim(set, NominalSample(set, n), n.v, n.s, WindParams{}).tau_t0,
            SolveHoverTrim(VehicleModel(n.v)).tau_t0);

  const std::vector<PlantSample> plants = DrawPlants(set, n.v, n.s, 1, 16);
  std::vector<double> tau;
  for (const PlantSample& p : plants) tau.push_back(DispersedHoverTrim(set, p, n.v, n.s, WindParams{}).tau_t0);
  // Seed 1 of the shipped file has an airframe that cannot hover at all.
  EXPECT_GT(*std::max_element(tau.begin(), tau.end()), 1.0);
  for (double limit : {0.85, 0.9, 0.95, 1.0}) {
    std::vector<int> aside;
    const std::vector<PlantSample> kept = PlantsThatHover(set, plants, n.v, n.s, WindParams{}, limit, &aside);
    std::vector<int> want_kept, want_aside;
    for (std::size_t i = 0; i < plants.size(); ++i) (tau[i] <= limit ? want_kept : want_aside).push_back(plants[i].index);
    std::vector<int> got_kept;
    for (const PlantSample& p : kept) got_kept.push_back(p.index);
    EXPECT_EQ(got_kept, want_kept) << limit;
    EXPECT_EQ(aside, want_aside) << limit;
    EXPECT_EQ(kept.size() + aside.size(), plants.size());
    for (const PlantSample& p : kept) EXPECT_EQ(p.values, plants[static_cast<std::size_t>(p.index)].values);
  }
  EXPECT_TRUE(PlantsThatHover(set, plants, n.v, n.s, WindParams{}, 0.5, nullptr).empty());
}

// --- Bad input ---------------------------------------------------------------

// Loads `text` as a dispersion file; returns the one-line error (empty if it loaded).
std::string ErrorOf(const test::ScratchDir& dir, const std::string& text, std::string* path_out = nullptr) {
  const Nominal n;
  const std::string path = dir.Write("d.yaml", text);
  if (path_out) *path_out = path;
  try {
    (void)LoadDispersions(path, n.v, n.s);
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_EQ(msg.rfind(path + ":", 0), 0u) << msg;
    return msg.substr(path.size());
  }
  return {};
}

TEST(Dispersion, BadInputIsOneLineNamingFileLineAndKey) {
  const test::ScratchDir dir;
  const std::string head = "sampling: latin_hypercube\nparameters:\n";
  EXPECT_EQ(ErrorOf(dir, head + "  geometry.mass_kg: {normal: 0.01}\n"), "");
  EXPECT_EQ(ErrorOf(dir, head + "  geometry.mas_kg: {normal: 0.01}\n"),
            ":3: unknown key 'parameters.geometry.mas_kg' (did you mean 'geometry.mass_kg'?)");
  // A spread that can reach a negative mass.
  EXPECT_EQ(ErrorOf(dir, head + "  propulsion.ct: {scale_normal: 0.05}\n  geometry.mass_kg: {normal: 0.1}\n"),
            ":4: key 'parameters.geometry.mass_kg.normal' = '0.1': normal reaches -0.08 kg at -3 sigma from the "
            "nominal 0.22; geometry.mass_kg must be in (0, inf)");
  EXPECT_EQ(ErrorOf(dir, head + "  geometry.mass_kg: {uniform: 0.3}\n"),
            ":3: key 'parameters.geometry.mass_kg.uniform' = '0.3': uniform reaches -0.08 kg at its low end from the "
            "nominal 0.22; geometry.mass_kg must be in (0, inf)");
  EXPECT_EQ(ErrorOf(dir, head + "  aerodynamics.c_m_q: {scale_uniform: [-0.5, 1.5]}\n"),
            ":3: key 'parameters.aerodynamics.c_m_q.scale_uniform': scale_uniform reaches 1.22435 at its high end "
            "from the nominal -2.4487; aerodynamics.c_m_q must be in (-inf, 0]");
  EXPECT_EQ(ErrorOf(dir, head + "  geometry.mass_kg: {scale_uniform: [1.1, 0.9]}\n"),
            ":3: key 'parameters.geometry.mass_kg.scale_uniform': LOW must be <= HIGH");
  EXPECT_EQ(ErrorOf(dir, head + "  geometry.mass_kg: {normal: 0.01, uniform: 0.01}\n"),
            ":3: key 'parameters.geometry.mass_kg': expected one distribution: normal: SIGMA | uniform: HALF_WIDTH | "
            "scale_normal: SIGMA | scale_uniform: [LOW, HIGH]");
  EXPECT_EQ(ErrorOf(dir, head + "  geometry.mass_kg: {gauss: 0.01}\n"),
            ":3: unknown key 'parameters.geometry.mass_kg.gauss'");
  EXPECT_EQ(ErrorOf(dir, head + "  geometry.mass_kg: {normal: -0.01}\n"),
            ":3: key 'parameters.geometry.mass_kg.normal' = '-0.01': must be >= 0");
  EXPECT_EQ(ErrorOf(dir, head + "  geometry.mass_kg: {normal: 0.01}\n  geometry.mass_kg: {normal: 0.02}\n"),
            ":4: duplicate key 'parameters.geometry.mass_kg' (first on line 3)");
  // Inertia entries that, together, can leave a rigid body's.
  EXPECT_EQ(ErrorOf(dir, head + "  geometry.inertia_kgm2.zz: {scale_normal: 0.05}\n"),
            ":3: key 'parameters.geometry.inertia_kgm2.zz': with the other inertia dispersions this reaches principal "
            "moments 0.00062, 0.00299981, 0.00402519, not a rigid body's (positive, I1 + I2 >= I3)");
  EXPECT_EQ(ErrorOf(dir, "sampling: sobol\nparameters:\n  geometry.mass_kg: {normal: 0.01}\n"),
            ":1: key 'sampling' = 'sobol': unknown sampling (the one implemented: latin_hypercube)");
  EXPECT_EQ(ErrorOf(dir, "sampling: latin_hypercube\nparameters: {}\n"),
            ":2: key 'parameters': no parameter to disperse");
  // Empty files: nothing at all, or comments only.
  EXPECT_EQ(ErrorOf(dir, ""), ":1: missing key 'parameters': the file is empty, nothing to disperse");
  EXPECT_EQ(ErrorOf(dir, "# only a comment\n"), ":1: missing key 'parameters': the file is empty, nothing to disperse");
  EXPECT_EQ(ErrorOf(dir, "sampling: latin_hypercube\n"), ":1: missing key 'parameters'");
}

// --- Statistics ------------------------------------------------------------

TEST(Statistics, QuantilesRanksAndSpearman) {
  const std::vector<double> s{1.0, 2.0, 3.0, 4.0, 5.0};
  EXPECT_DOUBLE_EQ(Quantile(s, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(Quantile(s, 0.95), 4.8);  // numpy.percentile(.., 95)
  EXPECT_DOUBLE_EQ(Quantile(s, 1.0), 5.0);
  // On an order statistic next to a crashed flight's +inf: that statistic,
  // not 0 * inf; between a finite one and +inf: +inf.
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_DOUBLE_EQ(Quantile({1.0, 2.0, inf}, 0.5), 2.0);
  EXPECT_TRUE(std::isinf(Quantile({1.0, 2.0, inf}, 0.75)));
  const MetricSummary m = Summarise({3.0, 1.0, std::nan(""), 2.0});
  EXPECT_EQ(m.n, 4);
  EXPECT_EQ(m.n_finite, 3);
  EXPECT_DOUBLE_EQ(m.mean, 2.0);
  EXPECT_TRUE(std::isinf(m.worst));  // a diverged flight is the worst
  EXPECT_DOUBLE_EQ(m.p50, 2.5);
  EXPECT_EQ(Ranks({10.0, 30.0, 20.0, 20.0}), (std::vector<double>{1.0, 4.0, 2.5, 2.5}));
  const std::vector<double> x{1, 2, 3, 4, 5, 6};
  EXPECT_DOUBLE_EQ(SpearmanRho(x, {1, 4, 9, 16, 25, 36}), 1.0);  // monotone, not linear
  EXPECT_DOUBLE_EQ(SpearmanRho(x, {6, 5, 4, 3, 2, 1}), -1.0);
  EXPECT_NEAR(SpearmanRho(x, {1, 3, 2, 5, 4, 6}), 1.0 - 6.0 * 4.0 / (6.0 * 35.0), 1e-12);  // 1 - 6 sum d^2 / n(n^2-1)
  EXPECT_TRUE(std::isnan(SpearmanRho(x, {2, 2, 2, 2, 2, 2})));
}

}  // namespace
}  // namespace xvert::sim
