#include "xvert/sim/wind.hpp"

#include <algorithm>
#include <cmath>

namespace xvert::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSqrt3 = 1.7320508075688772;

}  // namespace

DrydenScales LowAltitudeScales(double height_m, double w20_mps) {
  // MIL-F-8785C 3.7.2.3, in feet as the specification writes it.
  const double h_ft = std::clamp(height_m / kFootM, 10.0, 1000.0);
  const double k = 0.177 + 0.000823 * h_ft;
  DrydenScales s;
  s.l_w_m = h_ft * kFootM;
  s.l_u_m = s.l_v_m = h_ft / std::pow(k, 1.2) * kFootM;
  s.sigma_w_mps = 0.1 * w20_mps;
  s.sigma_u_mps = s.sigma_v_mps = s.sigma_w_mps / std::pow(k, 0.4);
  return s;
}

double OneMinusCosine(double x_m, double length_m, double amplitude) {
  if (x_m < 0.0) return 0.0;
  if (x_m > length_m) return amplitude;
  return 0.5 * amplitude * (1.0 - std::cos(kPi * x_m / length_m));
}

std::uint64_t TurbulenceSeed(std::uint64_t file_seed, std::uint64_t flight_seed) {
  std::uint64_t z = file_seed * 0x9E3779B97F4A7C15ull + flight_seed + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

DrydenTurbulence::DrydenTurbulence(std::uint64_t seed) : rng_(seed) {
  // A draw from the stationary distribution: variance 1 for u; for the
  // cascades, the Cholesky factor of [[1/2, 1/4], [1/4, 1/4]].
  u_ = Gauss();
  const double l11 = std::sqrt(0.5), l21 = 0.25 / l11, l22 = std::sqrt(0.25 - l21 * l21);
  for (auto* z : {&v_, &w_}) {
    const double n1 = Gauss(), n2 = Gauss();
    (*z)[0] = l11 * n1;
    (*z)[1] = l21 * n1 + l22 * n2;
  }
}

Eigen::Vector3d DrydenTurbulence::Step(double dt_s, double v_mps, const DrydenScales& s) {
  // Outputs of the present state. Longitudinal: sigma u. Transverse: the
  // cascade z1' = (n - z1)/T, z2' = (z1 - z2)/T (T = L/V) has
  // 1/(1 + T s)^2 from n to z2, and (1 + sqrt(3) T s) z2 = sqrt(3) z1 +
  // (1 - sqrt(3)) z2, whose variance on the normalised states is exactly 1.
  const Eigen::Vector3d out(s.sigma_u_mps * u_, s.sigma_v_mps * (kSqrt3 * v_[0] + (1.0 - kSqrt3) * v_[1]),
                            s.sigma_w_mps * (kSqrt3 * w_[0] + (1.0 - kSqrt3) * w_[1]));
  // First order: a = exp(-V dt / L_u), noise variance 1 - a^2.
  {
    const double a = std::exp(-v_mps * dt_s / s.l_u_m);
    u_ = a * u_ + std::sqrt(std::max(0.0, 1.0 - a * a)) * Gauss();
  }
  // Second order: Phi = a [[1, 0], [r, 1]], r = dt/T, a = exp(-r);
  // Q = P - Phi P Phi^T with P = [[1/2, 1/4], [1/4, 1/4]]:
  //   Q11 = (1 - a^2)/2, Q12 = 1/4 - a^2 (r/2 + 1/4),
  //   Q22 = 1/4 - a^2 (r^2/2 + r/2 + 1/4).
  auto cascade = [&](std::array<double, 2>& z, double l_m) {
    const double r = v_mps * dt_s / l_m;
    const double a = std::exp(-r), a2 = a * a;
    const double q11 = 0.5 * (1.0 - a2);
    const double q12 = 0.25 - a2 * (0.5 * r + 0.25);
    const double q22 = 0.25 - a2 * (0.5 * r * r + 0.5 * r + 0.25);
    const double l11 = std::sqrt(std::max(0.0, q11));
    const double l21 = l11 > 0.0 ? q12 / l11 : 0.0;
    const double l22 = std::sqrt(std::max(0.0, q22 - l21 * l21));
    const double n1 = Gauss(), n2 = Gauss();
    const double z1 = a * z[0];
    const double z2 = a * (r * z[0] + z[1]);
    z[0] = z1 + l11 * n1;
    z[1] = z2 + l21 * n1 + l22 * n2;
  };
  cascade(v_, s.l_v_m);
  cascade(w_, s.l_w_m);
  return out;
}

WindModel::WindModel(const WindParams& p, std::uint64_t flight_seed)
    : p_(p), enabled_(p.enabled()), dryden_(TurbulenceSeed(p.turbulence.seed, flight_seed)) {
  // Turbulence axes (MIL-F-8785C 3.7.2.3, low altitude): u along the steady
  // wind's horizontal direction (north when calm), v horizontal to its
  // right, w down.
  Eigen::Vector3d x(p.steady_ned_mps.x(), p.steady_ned_mps.y(), 0.0);
  const double n = x.norm();
  x = n > 0.0 ? Eigen::Vector3d(x / n) : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  turb_to_ned_.col(0) = x;
  turb_to_ned_.col(1) = z.cross(x);
  turb_to_ned_.col(2) = z;
  last_.steady = p.steady_ned_mps;
  last_.total = p.steady_ned_mps;
}

const WindSample& WindModel::Step(double t_s, double dt_s, const Eigen::Vector3d& p_ned,
                                  const Eigen::Vector3d& v_ned) {
  WindSample& w = last_;
  const bool on = t_s >= p_.start_s;
  w.steady = on ? p_.steady_ned_mps : Eigen::Vector3d::Zero();
  const double v_rel = (v_ned - w.steady).norm();
  const double v = std::max(v_rel, p_.turbulence.min_airspeed_mps);
  w.airspeed_for_filters_mps = v;
  if (p_.turbulence.enabled) {
    const DrydenScales s = LowAltitudeScales(-p_ned.z(), p_.turbulence.w20_mps);
    const Eigen::Vector3d g = turb_to_ned_ * dryden_.Step(dt_s, v, s);
    w.turbulence = on ? g : Eigen::Vector3d::Zero();
  }
  w.gust.setZero();
  for (int i = 0; i < p_.gust_count; ++i) {
    const GustParams& g = p_.gusts[static_cast<std::size_t>(i)];
    if (t_s < g.start_s) continue;
    double& x = gust_x_m_[static_cast<std::size_t>(i)];
    const double shape = OneMinusCosine(x, g.length_m, 1.0);
    w.gust += shape * g.amplitude_ned_mps;
    x += v * dt_s;
  }
  w.total = w.steady + w.turbulence + w.gust;
  return w;
}

}  // namespace xvert::sim
