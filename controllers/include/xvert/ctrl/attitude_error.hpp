// Error quaternion q_err = q* (x) q_ref (paper 3.4.1): the rotation, in body
// axes, from the current attitude to the reference. Its vector part is
// sin(theta/2) times the rotation axis; the short way round is taken.
#pragma once

#include "xvert/ctrl/math.hpp"

namespace xvert::ctrl {

inline Vec3f AttitudeErrorVector(Quatf q, Quatf q_ref) {
  Quatf e = Conjugate(q) * q_ref;
  if (e.w < 0.0f) e = {-e.w, -e.x, -e.y, -e.z};
  return e.Vec();
}

}  // namespace xvert::ctrl
