#include "xvert/ctrl/flight_controller.hpp"

#include "xvert/ctrl/mixer.hpp"

namespace xvert::ctrl {

const char* FlightControllerParams::Validate() const {
  if (!(dt_s > 0.0f && dt_s < 1.0f)) return "dt_s";
  if (!std::isfinite(ground_pd_ref_m)) return "ground_pd_ref_m";
  if (kind != ControllerKind::kBnc && kind != ControllerKind::kNdi && kind != ControllerKind::kIndi)
    return "controller";
  if (const char* e = model.Validate()) return e;
  if (!madgwick.Validate()) return "beta_cf";
  VerticalEstimator::Params v = vertical;
  v.dt_s = dt_s;
  v.g0_mps2 = model.g0_mps2;
  if (const char* e = v.Validate()) return e;
  if (const char* e = velocity.Validate()) return e;
  if (const char* e = bnc.Validate()) return e;
  if (const char* e = ndi.Validate()) return e;
  if (const char* e = indi.Validate(dt_s)) return e;
  return nullptr;
}

const char* FlightController::Configure(const FlightControllerParams& p) {
  configured_ = false;
  params_ = p;
  if (!params_.model.Finalise()) return "inertia";
  if (const char* e = params_.Validate()) return e;
  params_.vertical.dt_s = p.dt_s;
  params_.vertical.g0_mps2 = p.model.g0_mps2;
  attitude_.SetParams(params_.madgwick);
  vertical_.Configure(params_.vertical);
  bnc_.Configure(params_.bnc);
  ndi_.Configure(params_.ndi);
  indi_.Configure(params_.indi, params_.dt_s);
  configured_ = true;
  Reset({0.70710678f, 0.0f, 0.70710678f, 0.0f}, 0.0f);
  return nullptr;
}

void FlightController::Reset(Quatf q0, float sonar_m) {
  attitude_.Reset(q0);
  vertical_.Reset(sonar_m);
  bnc_.Reset();
  ndi_.Reset();
  indi_.Reset({}, {});
}

FlightControllerOutput FlightController::Step(const Sensors& z, const Reference& ref) {
  FlightControllerOutput out;
  if (!configured_) return out;  // neutral: elevons centred, motors off
  const ControlModel& m = params_.model;

  // Estimation (33)-(37).
  Estimate& est = out.estimate;
  est.q = attitude_.Update(z.gyr_radps, z.acc_mps2, params_.dt_s);
  est.w_radps = z.gyr_radps;
  const VerticalEstimator::Output v = vertical_.Update(z.sonar_m, z.acc_mps2.x, est.q);
  est.u_mps = v.u_mps;
  est.pd_m = v.pd_m;

  // Velocity and altitude (49)-(50).
  out.thrust_demand_n = DesiredThrust(m, params_.velocity, est, ref);

  Actuators cmd;
  out.ground_idle = ref.pd_m >= params_.ground_pd_ref_m;
  if (out.ground_idle) {
    cmd = ToSides({0.0f, 0.0f, 0.0f, CollectiveThrottle(m, out.thrust_demand_n)});
    indi_.Reset(z.gyr_radps, {});
  } else if (params_.kind == ControllerKind::kBnc) {
    cmd = bnc_.Update(m, est, ref, out.thrust_demand_n);
  } else {
    const Vec3f u_att = params_.kind == ControllerKind::kNdi ? ndi_.Update(m, est, ref)
                                                             : indi_.Update(m, est, ref, z.gyr_radps);
    cmd = ToSides({u_att.x, u_att.y, u_att.z, CollectiveThrottle(m, out.thrust_demand_n)});
  }

  out.actuators = Saturate(cmd, m.elevon_max_rad);
  out.u = FromSides(out.actuators);
  if (params_.kind == ControllerKind::kIndi && !out.ground_idle) {
    indi_.CommitApplied({out.u.delta_a_rad, out.u.delta_e_rad, out.u.tau_r});
  }
  return out;
}

}  // namespace xvert::ctrl
