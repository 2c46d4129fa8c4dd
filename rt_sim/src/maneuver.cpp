#include "xvert/sim/maneuver.hpp"

#include <algorithm>
#include <cmath>

#include "xvert/sim/frames.hpp"

namespace xvert::sim {

ReferenceSample Maneuver::At(double t) const {
  ReferenceSample r;
  const ManeuverParams& p = p_;
  const double h = p.hold_altitude_m;

  // Altitude: ground (P_D = 0) until take-off, climb at a constant rate to
  // the hold altitude, hold, descend at a constant rate from the landing
  // time back to the ground. u_ref is the climb/descent rate while the
  // reference moves (4.2: zero except for take-off and landing).
  if (t < p.takeoff_time_s) {
    r.pd_m = 0.0;
  } else if (t < p.landing_time_s) {
    const double climbed = p.climb_rate_mps * (t - p.takeoff_time_s);
    r.pd_m = -std::min(h, climbed);
    r.u_mps = climbed < h ? p.climb_rate_mps : 0.0;
  } else {
    const double remaining = h - p.descent_rate_mps * (t - p.landing_time_s);
    r.pd_m = -std::max(0.0, remaining);
    r.u_mps = remaining > 0.0 ? -p.descent_rate_mps : 0.0;
  }

  // Attitude stages: for each axis, +a, 0, -a, 0 (first_sign flips them).
  const double ts = t - p.stage_start_s;
  const int stages = 4 * static_cast<int>(p.axis_order.size());
  if (ts >= 0.0 && t < p.landing_time_s) {
    const int k = static_cast<int>(std::floor(ts / p.stage_duration_s));
    if (k < stages) {
      const int phase = k % 4;
      const double sign = phase == 0 ? p.first_sign : (phase == 2 ? -p.first_sign : 0.0);
      if (sign != 0.0) {
        const char axis = p.axis_order[static_cast<size_t>(k / 4)];
        const Eigen::Vector3d e = axis == 'X' ? Eigen::Vector3d::UnitX()
                                  : axis == 'Y' ? Eigen::Vector3d::UnitY()
                                                : Eigen::Vector3d::UnitZ();
        constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
        // Rotation about the body axis, from hover.
        r.q = QuatMultiply(HoverQuat(), QuatFromAxisAngle(e, sign * p.angle_deg * kDegToRad));
      }
    }
  }
  return r;
}

}  // namespace xvert::sim
