// Hover trim (38)-(40), the maximum rotor speed for tau = 1 (3.3), and the
// control-effectiveness matrix G three ways: the paper's printed (48), the
// formula (47) evaluated with our parameters, and a numerical linearisation
// of the full model at hover (rt_sim/README.md, "Trim and G").
#pragma once

#include <vector>

#include <Eigen/Dense>

#include "xvert/ctrl/control_model.hpp"
#include "xvert/sim/dispersion.hpp"
#include "xvert/sim/model.hpp"

namespace xvert::sim {

struct HoverTrim {
  double omega0_radps = 0.0;      // Omega_0: solution of (38)
  double tau_t0 = 0.0;            // tau_t,0: steady state of (12) at Omega_0
  double omega_max_radps = 0.0;   // steady state of (12) for tau = 1, V_t = 0
  double thrust_per_rotor_n = 0.0;
  double drag_per_side_n = 0.0;   // D(alpha_w, delta_e = 0) of (38)
  double v_ind0_mps = 0.0;        // (14) at hover
  double v_slip0_mps = 0.0;       // |v_slip| (15) at hover
  double r_slip0_m = 0.0;         // (16) at hover
  Eigen::Matrix3d g_numeric = Eigen::Matrix3d::Zero();    // d wdot / d [da, de, tr], model linearised
  Eigen::Matrix3d g_formula47 = Eigen::Matrix3d::Zero();  // (47) with our parameters
  double bnc_cx_m2 = 0.0;  // (53) coefficients derived from the model at hover
  double bnc_cy_m2 = 0.0;
};

// The state hovering out of ground effect: zero velocity, q_hover, both
// rotors at omega, at P_D = -50 m.
StateVector HoverState(double omega_radps);

// Speed at which the motor settles for a throttle at zero airspeed.
double SteadyOmega(const VehicleModel& model, double tau);

HoverTrim SolveHoverTrim(const VehicleModel& model);

// The hover trim of one dispersed airframe: the nominal vehicle with the
// sample's values (ApplyPlantSample), trimmed.
HoverTrim DispersedHoverTrim(const DispersionSet& set, const PlantSample& s, const VehicleParams& vehicle,
                             const SensorParams& sensors, const WindParams& wind);

// The airframes that hover with throttle to spare: the plants whose hover
// throttle tau_t,0 is at most max_tau_t0, in their order. The indices of
// the others go to *set_aside (when not null). A vehicle needing all its
// throttle to hover has none left to climb or to control attitude, which
// no gain set can give it: a campaign screens such airframes out, and says
// how many, as one would before a first flight.
std::vector<PlantSample> PlantsThatHover(const DispersionSet& set, const std::vector<PlantSample>& plants,
                                         const VehicleParams& vehicle, const SensorParams& sensors,
                                         const WindParams& wind, double max_tau_t0, std::vector<int>* set_aside);

// The paper's printed G (48), diagonal.
inline Eigen::Vector3d PaperGDiagonal() { return {-25.492, -95.726, -274.151}; }

// What the flight controller is told of the vehicle: Appendix A values and
// the trim, with the configured G diagonal for NDI/INDI.
ctrl::ControlModel MakeControlModel(const VehicleParams& p, const HoverTrim& trim, const Eigen::Vector3d& g_diag);

// State at rest on the ground in hover attitude, motors stopped, settled on
// the lowest contact points.
StateVector RestingOnGround(const VehicleParams& p);

}  // namespace xvert::sim
