// The mixer between the side inputs [delta_R, delta_L, tau_R, tau_L] and
// u = [delta_a, delta_e, tau_r, tau_t], paper (1) and (54):
//
//   delta_a = (delta_R - delta_L) / 2     delta_e = (delta_R + delta_L) / 2
//   tau_r   = (tau_R - tau_L) / 2         tau_t   = (tau_R + tau_L) / 2
#pragma once

#include "xvert/ctrl/types.hpp"

namespace xvert::ctrl {

constexpr ControlInputs FromSides(const Actuators& a) {
  return {0.5f * (a.delta_right_rad - a.delta_left_rad), 0.5f * (a.delta_right_rad + a.delta_left_rad),
          0.5f * (a.tau_right - a.tau_left), 0.5f * (a.tau_right + a.tau_left)};
}

constexpr Actuators ToSides(const ControlInputs& u) {
  return {u.delta_e_rad + u.delta_a_rad, u.delta_e_rad - u.delta_a_rad, u.tau_t + u.tau_r,
          u.tau_t - u.tau_r};
}

// Actuator limits: |delta| <= delta_max, tau in [0, 1]. NaN becomes the
// neutral value so that a bad computation never reaches a servo.
inline Actuators Saturate(const Actuators& a, float delta_max_rad) {
  auto sat = [](float v, float lo, float hi, float neutral) {
    return std::isfinite(v) ? Clamp(v, lo, hi) : neutral;
  };
  return {sat(a.delta_right_rad, -delta_max_rad, delta_max_rad, 0.0f),
          sat(a.delta_left_rad, -delta_max_rad, delta_max_rad, 0.0f), sat(a.tau_right, 0.0f, 1.0f, 0.0f),
          sat(a.tau_left, 0.0f, 1.0f, 0.0f)};
}

}  // namespace xvert::ctrl
