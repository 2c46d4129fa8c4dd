#include "xvert/ctrl/madgwick.hpp"

namespace xvert::ctrl {

Quatf MadgwickImu::Update(Vec3f gyr_radps, Vec3f acc_mps2, float dt_s) {
  const float q0 = q_.w, q1 = q_.x, q2 = q_.y, q3 = q_.z;

  // Rate of change from the gyroscope: 1/2 q (x) [0, w].
  float d0 = 0.5f * (-q1 * gyr_radps.x - q2 * gyr_radps.y - q3 * gyr_radps.z);
  float d1 = 0.5f * (q0 * gyr_radps.x + q2 * gyr_radps.z - q3 * gyr_radps.y);
  float d2 = 0.5f * (q0 * gyr_radps.y - q1 * gyr_radps.z + q3 * gyr_radps.x);
  float d3 = 0.5f * (q0 * gyr_radps.z + q1 * gyr_radps.y - q2 * gyr_radps.x);

  const float an = Norm(acc_mps2);
  if (an > 0.0f && params_.beta > 0.0f) {
    // Madgwick's earth reference is "up" as the accelerometer sees it; with
    // NED and a specific-force sensor that is the negated reading.
    const float ax = -acc_mps2.x / an, ay = -acc_mps2.y / an, az = -acc_mps2.z / an;
    // f = [2(q1q3 - q0q2) - ax, 2(q0q1 + q2q3) - ay, 2(1/2 - q1^2 - q2^2) - az]
    const float f0 = 2.0f * (q1 * q3 - q0 * q2) - ax;
    const float f1 = 2.0f * (q0 * q1 + q2 * q3) - ay;
    const float f2 = 2.0f * (0.5f - q1 * q1 - q2 * q2) - az;
    // J^T f with J = [[-2q2, 2q3, -2q0, 2q1], [2q1, 2q0, 2q3, 2q2], [0, -4q1, -4q2, 0]].
    float s0 = -2.0f * q2 * f0 + 2.0f * q1 * f1;
    float s1 = 2.0f * q3 * f0 + 2.0f * q0 * f1 - 4.0f * q1 * f2;
    float s2 = -2.0f * q0 * f0 + 2.0f * q3 * f1 - 4.0f * q2 * f2;
    float s3 = 2.0f * q1 * f0 + 2.0f * q2 * f1;
    const float sn = std::sqrt(s0 * s0 + s1 * s1 + s2 * s2 + s3 * s3);
    if (sn > 0.0f) {
      const float k = params_.beta / sn;
      d0 -= k * s0;
      d1 -= k * s1;
      d2 -= k * s2;
      d3 -= k * s3;
    }
  }

  q_ = Normalized({q0 + d0 * dt_s, q1 + d1 * dt_s, q2 + d2 * dt_s, q3 + d3 * dt_s});
  return q_;
}

}  // namespace xvert::ctrl
