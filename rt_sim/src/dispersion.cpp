#include "xvert/sim/dispersion.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

namespace xvert::sim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using V = VehicleParams;
using S = SensorParams;
using W = WindParams;

// Plain fields.
#define XVERT_FIELD(NAME, UNIT, OBJ, EXPR, LO, LOC, HI, HIC)                                           \
  DispersedParameter {                                                                               \
    NAME, UNIT, [](const V& v, const S& s, const W&) -> double { (void)v; (void)s; return OBJ.EXPR; }, \
        [](V* v_ptr, S* s_ptr, W*, double x) { (void)v_ptr; (void)s_ptr; OBJ##_ptr->EXPR = x; }, LO, LOC, \
        HI, HIC                                                                                      \
  }

// The positions of every part relative to the CG: a CG displaced by d in
// body axes moves each of them by -d. The inertia about the new CG is left
// to the inertia dispersions (the parallel-axis term of a few millimetres is
// below 1 % of J).
void ShiftCg(V* v, int axis, double d) {
  v->prop_pos_right_m[axis] -= d;
  v->prop_pos_left_m[axis] -= d;
  v->ac_right_m[axis] -= d;
  v->ac_left_m[axis] -= d;
  for (auto& c : v->contact_points_m) c[axis] -= d;
}

// The airframe is nearly flat in its x-y plane (Appendix A's J has
// I_zz within 3.4 % of I_xx + I_yy): mass moved in that plane changes I_zz
// by what it changes I_xx or I_yy. Dispersing I_xx or I_yy therefore moves
// I_zz with it, which keeps J a rigid body's (I_xx + I_yy >= I_zz);
// geometry.inertia_kgm2.zz alone is the out-of-plane part.
void SetPlanarMoment(V* v, int axis, double x) {
  v->inertia_kgm2(2, 2) += x - v->inertia_kgm2(axis, axis);
  v->inertia_kgm2(axis, axis) = x;
}

// A curve C(J) = c0 + c1 J + c2 J^2 dispersed through c0: the whole curve
// scales with it (a propeller that gives more thrust gives it at every
// advance ratio).
void ScaleCurve(std::array<double, 3>* c, double c0) {
  const double k = c0 / (*c)[0];
  for (double& x : *c) x *= k;
}

// The steady wind's horizontal speed and the direction it blows towards
// (deg clockwise from north), each set keeping the other; its vertical
// component is left as the file gives it.
double WindSpeed(const W& w) { return std::hypot(w.steady_ned_mps.x(), w.steady_ned_mps.y()); }
double WindDirectionDeg(const W& w) {
  return WindSpeed(w) > 0.0 ? std::atan2(w.steady_ned_mps.y(), w.steady_ned_mps.x()) * 180.0 / 3.14159265358979323846
                            : 0.0;
}
void SetWind(W* w, double speed, double direction_deg) {
  const double a = direction_deg * 3.14159265358979323846 / 180.0;
  w->steady_ned_mps.x() = speed * std::cos(a);
  w->steady_ned_mps.y() = speed * std::sin(a);
}

const std::vector<DispersedParameter>& Table() {
  static const std::vector<DispersedParameter> t = [] {
    std::vector<DispersedParameter> a{
#define VF(NAME, UNIT, EXPR, LO, LOC, HI, HIC) XVERT_FIELD(NAME, UNIT, v, EXPR, LO, LOC, HI, HIC)
#define SF(NAME, UNIT, EXPR, LO, LOC, HI, HIC) XVERT_FIELD(NAME, UNIT, s, EXPR, LO, LOC, HI, HIC)
        VF("geometry.mass_kg", "kg", mass_kg, 0.0, false, kInf, false),
        {"geometry.inertia_kgm2.xx", "kg m^2", [](const V& v, const S&, const W&) { return v.inertia_kgm2(0, 0); },
         [](V* v, S*, W*, double x) { SetPlanarMoment(v, 0, x); }, 0.0, false, kInf, false},
        {"geometry.inertia_kgm2.yy", "kg m^2", [](const V& v, const S&, const W&) { return v.inertia_kgm2(1, 1); },
         [](V* v, S*, W*, double x) { SetPlanarMoment(v, 1, x); }, 0.0, false, kInf, false},
        VF("geometry.inertia_kgm2.zz", "kg m^2", inertia_kgm2(2, 2), 0.0, false, kInf, false),
        {"geometry.inertia_kgm2.xz", "kg m^2", [](const V& v, const S&, const W&) { return v.inertia_kgm2(0, 2); },
         [](V* v, S*, W*, double x) { v->inertia_kgm2(0, 2) = v->inertia_kgm2(2, 0) = x; }, -kInf, false, kInf, false},
        {"geometry.cg_offset_m.x", "m", [](const V&, const S&, const W&) { return 0.0; },
         [](V* v, S*, W*, double x) { ShiftCg(v, 0, x); }, -0.05, true, 0.05, true},
        {"geometry.cg_offset_m.y", "m", [](const V&, const S&, const W&) { return 0.0; },
         [](V* v, S*, W*, double x) { ShiftCg(v, 1, x); }, -0.05, true, 0.05, true},
        {"geometry.cg_offset_m.z", "m", [](const V&, const S&, const W&) { return 0.0; },
         [](V* v, S*, W*, double x) { ShiftCg(v, 2, x); }, -0.05, true, 0.05, true},
        VF("geometry.elevon_effectiveness", "-", elevon_effectiveness, 0.0, false, kInf, false),
        VF("geometry.wing_incidence_rad", "rad", wing_incidence_rad, -0.2, true, 0.2, true),
        {"propulsion.ct", "-", [](const V& v, const S&, const W&) { return v.ct[0]; },
         [](V* v, S*, W*, double x) { ScaleCurve(&v->ct, x); }, 0.0, false, kInf, false},
        {"propulsion.cp", "-", [](const V& v, const S&, const W&) { return v.cp[0]; },
         [](V* v, S*, W*, double x) { ScaleCurve(&v->cp, x); }, 0.0, false, kInf, false},
        VF("propulsion.prop_radius_m", "m", prop_radius_m, 0.0, false, kInf, false),
        VF("propulsion.battery_v", "V", battery_v, 0.0, false, kInf, false),
        VF("propulsion.motor_resistance_ohm", "ohm", motor_resistance_ohm, 0.0, false, kInf, false),
        VF("propulsion.motor_ke_vspr", "V s/rad", motor_ke_vspr, 0.0, false, kInf, false),
        VF("propulsion.motor_kt_nmpa", "N m/A", motor_kt_nmpa, 0.0, false, kInf, false),
        VF("propulsion.motor_damping_nmspr", "N m s/rad", motor_damping_nmspr, 0.0, true, kInf, false),
        VF("propulsion.rotor_inertia_kgm2", "kg m^2", rotor_inertia_kgm2, 0.0, false, kInf, false),
        VF("aerodynamics.c_l_q", "-", c_l_q, -kInf, false, kInf, false),
        VF("aerodynamics.c_m_q", "-", c_m_q, -kInf, false, 0.0, true),  // pitch damping keeps its sign
        VF("aerodynamics.c_y_beta", "-", c_y_beta, -kInf, false, kInf, false),
        VF("aerodynamics.c_y_p", "-", c_y_p, -kInf, false, kInf, false),
        VF("aerodynamics.c_y_r", "-", c_y_r, -kInf, false, kInf, false),
        VF("aerodynamics.c_roll_beta", "-", c_roll_beta, -kInf, false, kInf, false),
        VF("aerodynamics.c_roll_p", "-", c_roll_p, -kInf, false, 0.0, true),  // roll damping keeps its sign
        VF("aerodynamics.c_roll_r", "-", c_roll_r, -kInf, false, kInf, false),
        VF("aerodynamics.c_n_beta", "-", c_n_beta, -kInf, false, kInf, false),
        VF("aerodynamics.c_n_p", "-", c_n_p, -kInf, false, kInf, false),
        VF("aerodynamics.c_n_r", "-", c_n_r, -kInf, false, kInf, false),
        VF("environment.air_density_kgpm3", "kg/m^3", air_density_kgpm3, 0.0, false, kInf, false),
        SF("sensors.acc_bias_mps2.x", "m/s^2", acc_bias_mps2.x(), -kInf, false, kInf, false),
        SF("sensors.acc_bias_mps2.y", "m/s^2", acc_bias_mps2.y(), -kInf, false, kInf, false),
        SF("sensors.acc_bias_mps2.z", "m/s^2", acc_bias_mps2.z(), -kInf, false, kInf, false),
        SF("sensors.gyr_bias_radps.x", "rad/s", gyr_bias_radps.x(), -kInf, false, kInf, false),
        SF("sensors.gyr_bias_radps.y", "rad/s", gyr_bias_radps.y(), -kInf, false, kInf, false),
        SF("sensors.gyr_bias_radps.z", "rad/s", gyr_bias_radps.z(), -kInf, false, kInf, false),
        SF("sensors.acc_scale.x", "-", acc_scale.x(), 0.0, false, kInf, false),
        SF("sensors.acc_scale.y", "-", acc_scale.y(), 0.0, false, kInf, false),
        SF("sensors.acc_scale.z", "-", acc_scale.z(), 0.0, false, kInf, false),
        SF("sensors.gyr_scale.x", "-", gyr_scale.x(), 0.0, false, kInf, false),
        SF("sensors.gyr_scale.y", "-", gyr_scale.y(), 0.0, false, kInf, false),
        SF("sensors.gyr_scale.z", "-", gyr_scale.z(), 0.0, false, kInf, false),
        SF("sensors.acc_sigma_mps2", "m/s^2", acc_sigma_mps2, 0.0, true, kInf, false),
        SF("sensors.gyr_sigma_radps", "rad/s", gyr_sigma_radps, 0.0, true, kInf, false),
        SF("sensors.sonar_bias_m", "m", sonar_bias_m, -kInf, false, kInf, false),
        SF("sensors.sonar_sigma_m", "m", sonar_sigma_m, 0.0, true, kInf, false),
        SF("sensors.sonar_max_range_m", "m", sonar_max_range_m, 0.0, false, kInf, false),
        {"wind.steady_speed_mps", "m/s", [](const V&, const S&, const W& w) { return WindSpeed(w); },
         [](V*, S*, W* w, double x) { SetWind(w, x, WindDirectionDeg(*w)); }, 0.0, true, 50.0, true},
        {"wind.steady_direction_deg", "deg", [](const V&, const S&, const W& w) { return WindDirectionDeg(w); },
         [](V*, S*, W* w, double x) { SetWind(w, WindSpeed(*w), x); }, -360.0, true, 360.0, true},
        {"wind.turbulence_w20_mps", "m/s", [](const V&, const S&, const W& w) { return w.turbulence.w20_mps; },
         [](V*, S*, W* w, double x) { w->turbulence.w20_mps = x; }, 0.0, true, 50.0, true},
#undef VF
#undef SF
    };
    return a;
  }();
  return t;
}

#undef XVERT_FIELD

// SplitMix64 (Steele, Lea and Flood): a 64-bit mixer whose stream from a
// seed is the same on every platform, unlike the standard distributions.
struct SplitMix64 {
  std::uint64_t x;
  std::uint64_t Next() {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

std::uint64_t Fnv1a(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

double NormalCdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

}  // namespace

std::span<const DispersedParameter> DispersedParameters() { return Table(); }

int FindDispersedParameter(const std::string& name) {
  const auto& t = Table();
  for (std::size_t i = 0; i < t.size(); ++i)
    if (name == t[i].name) return static_cast<int>(i);
  return -1;
}

const char* ToString(DistributionKind k) {
  switch (k) {
    case DistributionKind::kNormal: return "normal";
    case DistributionKind::kUniform: return "uniform";
    case DistributionKind::kScaleNormal: return "scale_normal";
    case DistributionKind::kScaleUniform: return "scale_uniform";
  }
  return "?";
}

double NormalQuantile(double u) {
  // Bisection on the CDF to a bracket of 2^-50, then two Newton steps; a
  // few microseconds, called a few thousand times per campaign.
  double lo = -40.0, hi = 40.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (NormalCdf(mid) < u ? lo : hi) = mid;
  }
  double x = 0.5 * (lo + hi);
  for (int i = 0; i < 2; ++i) {
    const double pdf = std::exp(-0.5 * x * x) / std::sqrt(2.0 * 3.14159265358979323846);
    if (pdf > 1e-300) x -= (NormalCdf(x) - u) / pdf;
  }
  return x;
}

double DispersedValue(const Dispersion& d, double nominal, double u) {
  // A normal truncated at +-k sigma: the quantile of the standard normal at
  // Phi(-k) + u (Phi(k) - Phi(-k)).
  auto truncated = [](double q) {
    const double p0 = NormalCdf(-kTruncationSigma), p1 = NormalCdf(kTruncationSigma);
    return std::clamp(NormalQuantile(p0 + q * (p1 - p0)), -kTruncationSigma, kTruncationSigma);
  };
  switch (d.kind) {
    case DistributionKind::kNormal: return nominal + d.a * truncated(u);
    case DistributionKind::kUniform: return nominal + d.a * (2.0 * u - 1.0);
    case DistributionKind::kScaleNormal: return nominal * (1.0 + d.a * truncated(u));
    case DistributionKind::kScaleUniform: return nominal * (d.a + (d.b - d.a) * u);
  }
  return nominal;
}

void DispersionRange(const Dispersion& d, double nominal, double* lo, double* hi) {
  double a = nominal, b = nominal;
  switch (d.kind) {
    case DistributionKind::kNormal: a = nominal - kTruncationSigma * d.a, b = nominal + kTruncationSigma * d.a; break;
    case DistributionKind::kUniform: a = nominal - d.a, b = nominal + d.a; break;
    case DistributionKind::kScaleNormal:
      a = nominal * (1.0 - kTruncationSigma * d.a), b = nominal * (1.0 + kTruncationSigma * d.a);
      break;
    case DistributionKind::kScaleUniform: a = nominal * d.a, b = nominal * d.b; break;
  }
  *lo = std::min(a, b);
  *hi = std::max(a, b);
}

std::string CheckPhysical(const Dispersion& d, double nominal) {
  const DispersedParameter& p = Table()[static_cast<std::size_t>(d.parameter)];
  double lo = 0.0, hi = 0.0;
  DispersionRange(d, nominal, &lo, &hi);
  const bool normal = d.kind == DistributionKind::kNormal || d.kind == DistributionKind::kScaleNormal;
  const std::string at = normal ? " sigma" : "";
  const std::string unit = std::string(p.unit) == "-" ? "" : std::string(" ") + p.unit;
  std::string range = std::string(p.lo_closed ? "[" : "(") + Num(p.lo) + ", " + Num(p.hi) + (p.hi_closed ? "]" : ")");
  if (p.lo_closed ? lo < p.lo : lo <= p.lo) {
    return "reaches " + Num(lo) + unit + (normal ? " at -" + Num(kTruncationSigma) + at : " at its low end") +
           " from the nominal " + Num(nominal) + "; " + p.name + " must be in " + range;
  }
  if (p.hi_closed ? hi > p.hi : hi >= p.hi) {
    return "reaches " + Num(hi) + unit + (normal ? " at +" + Num(kTruncationSigma) + at : " at its high end") +
           " from the nominal " + Num(nominal) + "; " + p.name + " must be in " + range;
  }
  return {};
}

std::vector<double> LatinHypercubeColumn(std::uint64_t seed, const std::string& name, int n) {
  SplitMix64 rng{seed ^ Fnv1a(name)};
  std::vector<int> perm(static_cast<std::size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  for (int i = n - 1; i > 0; --i) {  // Fisher-Yates
    const int j = static_cast<int>(rng.Next() % static_cast<std::uint64_t>(i + 1));
    std::swap(perm[static_cast<std::size_t>(i)], perm[static_cast<std::size_t>(j)]);
  }
  std::vector<double> u(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double k = perm[static_cast<std::size_t>(i)];
    u[static_cast<std::size_t>(i)] = std::min((k + rng.Uniform()) / n, std::nextafter((k + 1.0) / n, 0.0));
  }
  return u;
}

std::uint64_t SampleNoiseSeed(std::uint64_t seed, int index) {
  SplitMix64 rng{seed * 0x100000001b3ULL + static_cast<std::uint64_t>(index)};
  return rng.Next();
}

std::vector<PlantSample> DrawPlants(const DispersionSet& set, const VehicleParams& vehicle,
                                    const SensorParams& sensors, std::uint64_t seed, int n, const WindParams& wind) {
  std::vector<PlantSample> out(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    out[static_cast<std::size_t>(i)].index = i;
    out[static_cast<std::size_t>(i)].noise_seed = SampleNoiseSeed(seed, i);
    out[static_cast<std::size_t>(i)].values.resize(set.items.size());
  }
  for (std::size_t j = 0; j < set.items.size(); ++j) {
    const Dispersion& d = set.items[j];
    const DispersedParameter& p = Table()[static_cast<std::size_t>(d.parameter)];
    const double nominal = p.get(vehicle, sensors, wind);
    const std::vector<double> u = LatinHypercubeColumn(seed, p.name, n);
    for (int i = 0; i < n; ++i)
      out[static_cast<std::size_t>(i)].values[j] = DispersedValue(d, nominal, u[static_cast<std::size_t>(i)]);
  }
  return out;
}

void ApplyPlantSample(const DispersionSet& set, const PlantSample& s, VehicleParams* vehicle, SensorParams* sensors,
                      WindParams* wind) {
  WindParams scratch;
  for (std::size_t j = 0; j < set.items.size(); ++j)
    Table()[static_cast<std::size_t>(set.items[j].parameter)].set(vehicle, sensors, wind ? wind : &scratch,
                                                                  s.values[j]);
}

}  // namespace xvert::sim
