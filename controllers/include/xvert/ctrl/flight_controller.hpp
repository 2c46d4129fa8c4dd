// The flight-control software of the FC (the green blocks of the paper's
// Figure 7): estimators (34)-(37), velocity law (49)-(50) and one of the
// three attitude laws, BNC (51)-(54), NDI (55)-(56) or INDI (57)-(59),
// then the mixer (1)/(54) and the actuator limits.
//
// This one class runs in rt_sim (SIL), in fc_emulator, and on the Nano 33
// IoT. Configure() validates; Step() is real-time safe (no allocation, no
// locks, no I/O, bounded time).
#pragma once

#include "xvert/ctrl/bnc.hpp"
#include "xvert/ctrl/control_model.hpp"
#include "xvert/ctrl/indi.hpp"
#include "xvert/ctrl/madgwick.hpp"
#include "xvert/ctrl/ndi.hpp"
#include "xvert/ctrl/types.hpp"
#include "xvert/ctrl/velocity_controller.hpp"
#include "xvert/ctrl/vertical_estimator.hpp"

namespace xvert::ctrl {

struct FlightControllerParams {
  ControllerKind kind = ControllerKind::kIndi;
  float dt_s = 0.005f;  // T_s,cont
  ControlModel model;
  MadgwickImu::Params madgwick;
  VerticalEstimator::Params vertical;  // its dt_s and g0 are taken from above
  VelocityGains velocity;
  Bnc::Params bnc;
  Ndi::Params ndi;
  Indi::Params indi;
  // Ground idle: while the altitude reference is at or below the ground
  // (P_D,ref >= ground_pd_ref_m: before take-off and after touch-down) the
  // attitude laws are held at neutral and INDI's increment is reset. On the
  // ground the tail contacts react the elevons' lift, which reverses the
  // apparent pitch effectiveness, and an incremental law would wind up
  // against the ground until it tips the vehicle over.
  float ground_pd_ref_m = 0.0f;

  // nullptr when valid, else the name of the first offending parameter.
  const char* Validate() const;
};

struct FlightControllerOutput {
  Actuators actuators;  // after the limits: what is sent to servos and ESCs
  ControlInputs u;      // the same, as [delta_a, delta_e, tau_r, tau_t]
  Estimate estimate;    // y_est (33)
  float thrust_demand_n = 0.0f;  // F_d of (49)-(50)
  bool ground_idle = false;      // attitude laws held at neutral (see above)
};

class FlightController {
 public:
  // Returns nullptr on success, else the name of the offending parameter
  // (the controller is then left unconfigured and Step() commands neutral).
  const char* Configure(const FlightControllerParams& p);

  // Initial state: attitude estimate q0 and the sonar range at rest.
  void Reset(Quatf q0, float sonar_m);

  // One control period. Real-time safe.
  FlightControllerOutput Step(const Sensors& z, const Reference& ref);

  const FlightControllerParams& params() const { return params_; }
  bool configured() const { return configured_; }

 private:
  FlightControllerParams params_;
  bool configured_ = false;
  MadgwickImu attitude_;
  VerticalEstimator vertical_;
  Bnc bnc_;
  Ndi ndi_;
  Indi indi_;
};

}  // namespace xvert::ctrl
