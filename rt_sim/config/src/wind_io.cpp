#include "xvert/sim/wind_io.hpp"

#include <string>

namespace xvert::sim {

namespace {

using yaml::NonNegative;
using yaml::Num;
using yaml::Positive;
using yaml::Value;

Eigen::Vector3d Vector3d(const Value& v) {
  const std::array<double, 3> a = v.Array3();
  return {a[0], a[1], a[2]};
}

// A wind speed at 20 ft: a MIL-F-8785C intensity by name, or m/s.
double W20(const Value& v) {
  const YAML::Node& n = v.node();
  if (n.IsScalar() && n.Tag() != "!") {
    const std::string s = n.Scalar();
    if (s == "light") return kW20LightMps;
    if (s == "moderate") return kW20ModerateMps;
    if (s == "severe") return kW20SevereMps;
    if (!s.empty() && (s[0] == '-' || s[0] == '+' || s[0] == '.' || (s[0] >= '0' && s[0] <= '9'))) {
      const double w = v.Number();
      v.Require(w >= 0.0 && w <= 50.0, "must be in [0, 50] m/s");
      return w;
    }
  }
  v.Fail("must be light, moderate, severe (MIL-F-8785C: 15, 30, 45 kt) or a speed in m/s");
}

void ReadTurbulence(const Value& s, TurbulenceParams& t) {
  s.Fields({
      {"enabled", [&](const Value& v) { t.enabled = v.Boolean(); }},
      {"wind_speed_6m", [&](const Value& v) { t.w20_mps = W20(v); }},
      {"min_airspeed_mps",
       [&](const Value& v) {
         t.min_airspeed_mps = Positive(v);
         v.Require(t.min_airspeed_mps >= 0.01, "must be >= 0.01 m/s (the filters' time constants are L / V)");
       }},
      {"seed",
       [&](const Value& v) {
         const int seed = v.Integer();
         v.Require(seed >= 0, "must be >= 0");
         t.seed = static_cast<std::uint64_t>(seed);
       }},
  });
}

void ReadGust(const Value& s, GustParams& g) {
  s.Fields({
      {"amplitude_ned_mps", [&](const Value& v) { g.amplitude_ned_mps = Vector3d(v); }},
      {"length_m", [&](const Value& v) { g.length_m = Positive(v); }},
      {"start_s", [&](const Value& v) { g.start_s = NonNegative(v); }},
  });
}

}  // namespace

WindParams LoadWind(const std::string& path) {
  WindParams w;
  yaml::ReadFile(path, [&](const Value& root) {
    root.Fields({
        {"steady_ned_mps",
         [&](const Value& v) {
           w.steady_ned_mps = Vector3d(v);
           v.Require(w.steady_ned_mps.norm() <= 50.0, "must be at most 50 m/s in magnitude");
         }},
        {"start_s", [&](const Value& v) { w.start_s = NonNegative(v); }},
        {"turbulence", [&](const Value& v) { ReadTurbulence(v, w.turbulence); }},
        {"gusts",
         [&](const Value& v) {
           v.Require(v.node().IsSequence(), "expected a list of gusts (each amplitude_ned_mps, length_m, start_s; [] for none)");
           v.Require(v.node().size() <= static_cast<std::size_t>(WindParams::kMaxGusts),
                     "at most " + std::to_string(WindParams::kMaxGusts) + " gusts, got " +
                         std::to_string(v.node().size()));
           w.gust_count = static_cast<int>(v.node().size());
           for (std::size_t i = 0; i < v.node().size(); ++i) ReadGust(v.Item(i), w.gusts[i]);
         }},
    });
  });
  return w;
}

}  // namespace xvert::sim
