#include "xvert/sim/model.hpp"

#include <algorithm>
#include <cmath>

namespace xvert::sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

// Sines and cosines of the angle of attack and sideslip, from the velocity
// components directly (no trigonometric calls): alpha = atan2(w, u),
// beta = asin(v / V).
struct FlowAngles {
  double speed = 0.0;
  double sa = 0.0, ca = 1.0;  // sin, cos alpha
  double sb = 0.0, cb = 1.0;  // sin, cos beta
};

FlowAngles AnglesOf(const Eigen::Vector3d& v) {
  FlowAngles a;
  const double uw2 = v.x() * v.x() + v.z() * v.z();
  const double v2 = uw2 + v.y() * v.y();
  if (v2 <= 0.0) return a;
  a.speed = std::sqrt(v2);
  if (uw2 > 0.0) {
    const double uw = std::sqrt(uw2);
    a.sa = v.z() / uw;
    a.ca = v.x() / uw;
    a.cb = uw / a.speed;
  } else {
    a.cb = 0.0;
  }
  a.sb = v.y() / a.speed;
  return a;
}

// x_w and z_w, the wind axes expressed in body axes (columns 1 and 3 of R_W^B).
Eigen::Vector3d WindX(const FlowAngles& a) { return {a.ca * a.cb, a.sb, a.sa * a.cb}; }
Eigen::Vector3d WindY(const FlowAngles& a) { return {-a.ca * a.sb, a.cb, -a.sa * a.sb}; }
Eigen::Vector3d WindZ(const FlowAngles& a) { return {-a.sa, 0.0, a.ca}; }

using DeltaTerms = ElevonTerms;

DeltaTerms TermsOf(double delta_servo_rad, const VehicleParams& p) {
  // The deflection the air sees (exactly the servo's at the nominal
  // effectiveness of 1).
  const double delta_rad = p.elevon_effectiveness * delta_servo_rad;
  DeltaTerms t;
  t.dn = delta_rad / p.elevon_max_rad;
  t.s02 = std::sin(0.2 * t.dn);
  t.c02 = std::cos(0.2 * t.dn);
  const double f = p.elevon_chord_m / p.mac_m * delta_rad;
  t.sf = std::sin(f);
  t.cf = std::cos(f);
  const double e = std::fabs(0.8 * t.dn);
  t.s08 = std::sin(e);
  t.c08 = std::cos(e);
  return t;
}

struct Coeffs {
  double cl, cd, cm;
};

// The factors of (A1)-(A3) that depend on the angle of attack alone: one
// flow's are shared by every zone and side that sees it (the zone-3 and both
// zone-2 curves see the free stream; both zone-1 curves one slipstream when
// the two induced velocities are equal). Each is the expression CurvesOf
// evaluated before, term for term, so the coefficients are the same to the
// last bit.
struct AlphaTerms {
  double sa = 0.0, ca = 1.0;
  double cl_alpha = 0.0;   // 0.7 (sin 2a + 1.5 sin 2a / (1 + 100 sin^4 a))
  double cl_delta = 0.0;   // -0.2 |sin a| + 0.2 cos^2 a, times dn
  double cm_alpha = 0.0;   // sin a / (1 + 100 h^2)
  double cm_den = 1.0;     // 1 + 400 h^3
};

// Identities used: sin((alpha - pi)/2)^2 = (1 + cos alpha)/2;
// sin(a + b) = sin a cos b + cos a sin b.
AlphaTerms AlphaTermsOf(double sa, double ca) {
  AlphaTerms a;
  a.sa = sa;
  a.ca = ca;
  const double s2a = 2.0 * sa * ca;
  const double sa4 = sa * sa * sa * sa;
  a.cl_alpha = 0.7 * (s2a + 1.5 * s2a / (1.0 + 100.0 * sa4));
  a.cl_delta = -0.2 * std::fabs(sa) + 0.2 * ca * ca;
  const double h = 0.5 * (1.0 + ca);  // sin^2((alpha - pi)/2)
  a.cm_alpha = sa / (1.0 + 100.0 * h * h);
  a.cm_den = 1.0 + 400.0 * h * h * h;
  return a;
}

// (A1)-(A3) from the angle terms and one deflection's.
Coeffs CurvesOf(const AlphaTerms& a, const DeltaTerms& d) {
  const double sa = a.sa, ca = a.ca;
  const double cl = a.cl_alpha + a.cl_delta * d.dn;
  const double s_af = sa * d.cf + ca * d.sf;
  const double cd = 0.1 + 1.1 * s_af * s_af;
  const double s_a02 = sa * d.c02 + ca * d.s02;
  const double s_a08 = sa * d.c08 + ca * d.s08;
  const double cm = -0.35 * s_a02 - 0.5 * (a.cm_alpha + d.dn * (-0.1 * s_a08) / a.cm_den);
  return {cl, cd, cm};
}

Coeffs CurvesOf(double sa, double ca, const DeltaTerms& d) { return CurvesOf(AlphaTermsOf(sa, ca), d); }

}  // namespace

Eigen::Matrix3d WindToBody(double alpha_rad, double beta_rad) {
  FlowAngles a;
  a.sa = std::sin(alpha_rad);
  a.ca = std::cos(alpha_rad);
  a.sb = std::sin(beta_rad);
  a.cb = std::cos(beta_rad);
  Eigen::Matrix3d r;
  r.col(0) = WindX(a);
  r.col(1) = WindY(a);
  r.col(2) = WindZ(a);
  return r;
}

VehicleModel::VehicleModel(const VehicleParams& p) : p_(p) {
  j_inv_ = p_.inertia_kgm2.inverse();
  const double r = p_.prop_radius_m;
  thrust_scale_ = 4.0 / (kPi * kPi) * p_.air_density_kgpm3 * std::pow(r, 4);
  torque_scale_ = 4.0 / (kPi * kPi * kPi) * p_.air_density_kgpm3 * std::pow(r, 5);
  k_thrust_ = thrust_scale_ * p_.ct[0];
  k_torque_ = torque_scale_ * p_.cp[0];
  sin_incidence_ = std::sin(p_.wing_incidence_rad);
  cos_incidence_ = std::cos(p_.wing_incidence_rad);
  contact_reach_m_ = 0.0;
  for (const auto& rc : p_.contact_points_m) contact_reach_m_ = std::max(contact_reach_m_, rc.norm());
  none_ = TermsOf(0.0, p_);
}

double VehicleModel::CL(double alpha_rad, double delta_rad) const {
  return CurvesOf(std::sin(alpha_rad), std::cos(alpha_rad), TermsOf(delta_rad, p_)).cl;
}
double VehicleModel::CD(double alpha_rad, double delta_rad) const {
  return CurvesOf(std::sin(alpha_rad), std::cos(alpha_rad), TermsOf(delta_rad, p_)).cd;
}
double VehicleModel::Cm(double alpha_rad, double delta_rad) const {
  return CurvesOf(std::sin(alpha_rad), std::cos(alpha_rad), TermsOf(delta_rad, p_)).cm;
}

void VehicleModel::Propeller(double omega_radps, const Eigen::Vector3d& v_air_b, double* thrust_n,
                             double* torque_nm) const {
  // (9)-(11) with C(J) = c2 J^2 + c1 J + c0 multiplied out by Omega^2, so
  // that nothing divides by Omega: J Omega = pi cos(phi) V_t / R = pi u / R.
  const double a = kPi * v_air_b.x() / p_.prop_radius_m;
  const double w = omega_radps;
  const double ct = p_.ct[0] * w * w + p_.ct[1] * a * w + p_.ct[2] * a * a;
  const double cp = p_.cp[0] * w * w + p_.cp[1] * a * w + p_.cp[2] * a * a;
  *thrust_n = thrust_scale_ * ct;
  *torque_nm = torque_scale_ * cp;
}

double VehicleModel::InducedVelocity(double thrust_n, double airspeed_mps, double cos_phi) const {
  // (14): V^4 + 2 cos(phi) V_t V^3 + V_t^2 V^2 = c^2, c = T / (2 rho pi R^2).
  // Newton from V0 = sqrt(c) + V_t, which lies right of the largest root
  // (h(V0) >= 0), converging monotonically onto the physical (largest) root.
  if (!(thrust_n > 0.0)) return 0.0;
  const double c = thrust_n / (2.0 * p_.air_density_kgpm3 * kPi * p_.prop_radius_m * p_.prop_radius_m);
  const double a = cos_phi * airspeed_mps;
  const double b = airspeed_mps * airspeed_mps;
  const double c2 = c * c;
  double v = std::sqrt(c) + airspeed_mps;
  for (int i = 0; i < 30; ++i) {
    const double v2 = v * v;
    const double h = v2 * (v2 + 2.0 * a * v + b) - c2;
    const double dh = v * (4.0 * v2 + 6.0 * a * v + 2.0 * b);
    if (!(dh > 0.0)) break;
    const double step = h / dh;
    v -= step;
    if (v < 0.0) {
      v = 0.0;
      break;
    }
    if (std::fabs(step) < 1e-12 * (1.0 + v)) break;
  }
  return v;
}

double VehicleModel::MotorAcceleration(double omega_radps, double tau, double torque_nm) const {
  const double current = (p_.battery_v * tau - p_.motor_ke_vspr * omega_radps) / p_.motor_resistance_ohm;  // (13)
  return (p_.motor_kt_nmpa * current - torque_nm - p_.motor_damping_nmspr * omega_radps) /
         p_.rotor_inertia_kgm2;  // (12)
}

void VehicleModel::Aerodynamics(const Eigen::Vector3d& v_air_b, const Eigen::Vector3d& w_b, const PreparedInput& u,
                                const double v_ind[2], const double r_slip[2], Eigen::Vector3d* f,
                                Eigen::Vector3d* m) const {
  const double rho = p_.air_density_kgpm3;
  const double c = p_.mac_m;
  const double b = p_.wingspan_m;
  const FlowAngles free = AnglesOf(v_air_b);
  // The wing's own angle of attack, alpha + i_w (rotated without a
  // trigonometric call; untouched at the nominal i_w = 0): the curves see it,
  // the forces stay along the wind axes of the flow.
  auto incidence = [this](FlowAngles a) {
    if (p_.wing_incidence_rad != 0.0) {
      const double sa = a.sa * cos_incidence_ + a.ca * sin_incidence_;
      a.ca = a.ca * cos_incidence_ - a.sa * sin_incidence_;
      a.sa = sa;
    }
    return a;
  };
  const FlowAngles free_wing = incidence(free);
  const double qbar = 0.5 * rho * free.speed * free.speed;
  const Eigen::Vector3d xw = WindX(free), zw = WindZ(free);
  const AlphaTerms free_terms = AlphaTermsOf(free_wing.sa, free_wing.ca);
  const Coeffs z3 = CurvesOf(free_terms, u.none);
  // Zone 3 span: the printed b_w/3 - b_e is negative for Table A1; the
  // remainder of a half wing is b_w/2 - b_e (rt_sim/README.md,
  // "Interpretations and mappings").
  const double b3 = std::max(0.0, 0.5 * b - p_.elevon_span_m);

  f->setZero();
  m->setZero();
  const ElevonTerms* terms[2] = {&u.right, &u.left};
  const Eigen::Vector3d* ac[2] = {&p_.ac_right_m, &p_.ac_left_m};
  // The slipstream's flow, recomputed only when the sides' induced
  // velocities differ (with the total thrust in (14) they never do).
  FlowAngles sl;
  AlphaTerms sl_terms;
  for (int s = 0; s < 2; ++s) {
    const ElevonTerms& dt = *terms[s];
    // Zone 1: elevon in the slipstream (21)-(23). (15) is printed as
    // v_a + [-2 V_ind, 0, 0]; with v_a the vehicle's velocity relative to the
    // air, the slipstream adds +2 V_ind along body x, which is what gives the
    // paper's alpha_slip = 0 at hover (3.2).
    if (s == 0 || v_ind[1] != v_ind[0]) {
      const Eigen::Vector3d v_slip = v_air_b + Eigen::Vector3d(2.0 * v_ind[s], 0.0, 0.0);
      sl = AnglesOf(v_slip);
      const FlowAngles sl_wing = incidence(sl);
      sl_terms = AlphaTermsOf(sl_wing.sa, sl_wing.ca);
    }
    const double b1 = 2.0 * r_slip[s];
    const double q1 = 0.5 * rho * sl.speed * sl.speed;
    const Coeffs z1 = CurvesOf(sl_terms, dt);
    // Zone 2: elevon outside the slipstream, free stream.
    const double b2 = std::max(0.0, p_.elevon_span_m - b1);
    const Coeffs z2 = CurvesOf(free_terms, dt);

    const double d1 = q1 * c * b1 * z1.cd, l1 = q1 * c * b1 * z1.cl;
    const double d23 = qbar * c * (b2 * z2.cd + b3 * z3.cd);
    const double l23 = qbar * c * (b2 * z2.cl + b3 * z3.cl);
    // (19): drag along -x_w, lift along -z_w of each flow.
    const Eigen::Vector3d fs = -d1 * WindX(sl) - l1 * WindZ(sl) - d23 * xw - l23 * zw;
    // (20): zone pitching moments plus the moment of the side's force.
    const double my = q1 * c * c * b1 * z1.cm + qbar * c * c * (b2 * z2.cm + b3 * z3.cm);
    *f += fs;
    *m += Eigen::Vector3d(0.0, my, 0.0) + ac[s]->cross(fs);
  }

  // (24)-(25), multiplied out so that nothing divides by V_t:
  // 1/2 rho V^2 * (l / 2V) = rho V l / 4.
  const double vt = free.speed;
  const double k2 = qbar * b * c;           // 1/2 rho V^2 b c
  const double k1 = 0.25 * rho * vt * b * c;  // 1/2 rho V^2 b c / (2 V)
  const double p = w_b.x(), q = w_b.y(), r = w_b.z();
  const double fy = k2 * p_.c_y_beta * free.sb + k1 * b * (p_.c_y_p * p + p_.c_y_r * r);
  // Lift from the pitch rate acts along -z_w (the paper prints +z_w).
  const double fz = -k1 * c * p_.c_l_q * q;
  *f += fy * WindY(free) + fz * zw;
  const double sin2b = 2.0 * free.sb * free.cb;  // the printed "(2 beta)", read as sin(2 beta)
  *m += Eigen::Vector3d(k2 * b * p_.c_roll_beta * free.sb + k1 * b * b * (p_.c_roll_p * p + p_.c_roll_r * r),
                        k1 * c * c * p_.c_m_q * q,
                        k2 * b * p_.c_n_beta * sin2b + k1 * b * b * (p_.c_n_p * p + p_.c_n_r * r));
}

void VehicleModel::GroundContact(const StateVector& x, const Eigen::Matrix3d& r_bn, Eigen::Vector3d* f,
                                 Eigen::Vector3d* m, int* contacts, double* lowest) const {
  // (26)-(28): a spring-damper at each of the five points, in NED, pushing
  // only (upper limit of zero on the vertical force) and only in contact.
  const Eigen::Vector3d v = x.segment<3>(StateIndex::kV);
  const Eigen::Vector3d w = x.segment<3>(StateIndex::kW);
  const Eigen::Vector3d pos = x.segment<3>(StateIndex::kP);
  f->setZero();
  m->setZero();
  *contacts = 0;
  // Far above the ground no point can touch it: skip the per-point work.
  if (-pos.z() > contact_reach_m_) {
    *lowest = -pos.z() - contact_reach_m_;
    return;
  }
  *lowest = 1e300;
  const double mk_p = p_.mass_kg * p_.contact_kp_per_s2;
  const double mk_v = p_.mass_kg * p_.contact_kv_per_s;
  for (const Eigen::Vector3d& rc : p_.contact_points_m) {
    const double depth = pos.z() + r_bn.row(2).dot(rc);
    *lowest = std::min(*lowest, -depth);
    if (depth <= 0.0) continue;
    ++*contacts;
    const Eigen::Vector3d v_k = r_bn * (v + w.cross(rc));
    Eigen::Vector3d fk = -mk_v * v_k;
    fk.z() = std::min(0.0, fk.z() - mk_p * depth);
    const Eigen::Vector3d fk_b = r_bn.transpose() * fk;
    *f += fk_b;
    *m += rc.cross(fk_b);
  }
}

PreparedInput VehicleModel::Prepare(const PlantInput& in) const {
  PreparedInput pi;
  pi.u = in;
  pi.u.tau_right = std::clamp(in.tau_right, 0.0, 1.0);
  pi.u.tau_left = std::clamp(in.tau_left, 0.0, 1.0);
  pi.u.delta_right_rad = std::clamp(in.delta_right_rad, -p_.elevon_max_rad, p_.elevon_max_rad);
  pi.u.delta_left_rad = std::clamp(in.delta_left_rad, -p_.elevon_max_rad, p_.elevon_max_rad);
  pi.right = TermsOf(pi.u.delta_right_rad, p_);
  pi.left = TermsOf(pi.u.delta_left_rad, p_);
  pi.none = none_;
  return pi;
}

StateVector VehicleModel::Derivative(const StateVector& x, const PreparedInput& pu, ForceBreakdown* out) const {
  const Eigen::Vector3d v = x.segment<3>(StateIndex::kV);
  const Eigen::Vector3d w = x.segment<3>(StateIndex::kW);
  const Quat q = x.segment<4>(StateIndex::kQ);
  const Eigen::Matrix3d r_bn = BodyToNed(q);
  const double omega[2] = {x[StateIndex::kOmegaR], x[StateIndex::kOmegaL]};

  const double tau[2] = {pu.u.tau_right, pu.u.tau_left};

  // The air-relative velocity, paper 2.1.1: v_a^B = v_g^B - v_w^B, the wind
  // rotated into body axes; every aerodynamic, propeller, induced-velocity
  // and slipstream term below sees v_a. In still air exactly v_g. The wind's
  // angular rates are not modelled: w_a = w_g.
  const Eigen::Vector3d v_air = pu.wind_ned.isZero(0.0) ? v : Eigen::Vector3d(v - r_bn.transpose() * pu.wind_ned);
  const double vt = v_air.norm();
  const double cos_phi = vt > 0.0 ? v_air.x() / vt : 1.0;

  // Propulsion (7)-(13).
  double thrust[2], torque[2], omega_dot[2];
  for (int i = 0; i < 2; ++i) {
    Propeller(omega[i], v_air, &thrust[i], &torque[i]);
    omega_dot[i] = MotorAcceleration(omega[i], tau[i], torque[i]);
  }
  const Eigen::Vector3d f_prop(thrust[0] + thrust[1], 0.0, 0.0);
  const Eigen::Vector3d m_prop = Eigen::Vector3d(torque[0] - torque[1], 0.0, 0.0) +
                                 p_.prop_pos_right_m.cross(Eigen::Vector3d(thrust[0], 0.0, 0.0)) +
                                 p_.prop_pos_left_m.cross(Eigen::Vector3d(thrust[1], 0.0, 0.0));

  // Induced velocity (14) and slipstream radius (16).
  double v_ind[2], r_slip[2];
  const double total = thrust[0] + thrust[1];
  // With the total thrust in (14) both sides solve the same quartic: solved
  // once (InducedVelocity is deterministic, so the copy is the same value).
  const bool shared = p_.induced_velocity_thrust == InducedVelocityThrust::kTotal;
  for (int i = 0; i < 2; ++i) {
    if (i == 1 && shared) {
      v_ind[1] = v_ind[0];
      r_slip[1] = r_slip[0];
      break;
    }
    const double t_ind = shared ? total : thrust[i];
    v_ind[i] = InducedVelocity(t_ind, vt, cos_phi);
    const double den = vt + 2.0 * v_ind[i];
    r_slip[i] = den > 0.0 ? p_.prop_radius_m * std::sqrt((vt + v_ind[i]) / den) : p_.prop_radius_m;
  }

  Eigen::Vector3d f_prop_total = f_prop, m_prop_total = m_prop;
  if (p_.rotor_momentum_drag) {
    const Eigen::Vector3d v_inplane(0.0, v_air.y(), v_air.z());
    const Eigen::Vector3d* pos[2] = {&p_.prop_pos_right_m, &p_.prop_pos_left_m};
    for (int i = 0; i < 2; ++i) {
      const double mdot = p_.air_density_kgpm3 * kPi * p_.prop_radius_m * p_.prop_radius_m * v_ind[i];
      const Eigen::Vector3d fd = -mdot * v_inplane;
      f_prop_total += fd;
      m_prop_total += pos[i]->cross(fd);
    }
  }

  Eigen::Vector3d f_aero, m_aero;
  Aerodynamics(v_air, w, pu, v_ind, r_slip, &f_aero, &m_aero);

  Eigen::Vector3d f_contact, m_contact;
  int contacts;
  double lowest;
  GroundContact(x, r_bn, &f_contact, &m_contact, &contacts, &lowest);

  const Eigen::Vector3d f_grav = p_.mass_kg * p_.gravity_mps2 * r_bn.row(2).transpose();  // (29)

  const Eigen::Vector3d f_ng = f_prop_total + f_aero + f_contact;
  const Eigen::Vector3d f_total = f_ng + f_grav;  // (5)
  const Eigen::Vector3d m_total = m_prop_total + m_aero + m_contact;  // (6)

  StateVector dx;
  dx.segment<3>(StateIndex::kV) = f_total / p_.mass_kg - w.cross(v);  // (2)
  dx.segment<3>(StateIndex::kW) = j_inv_ * (m_total - w.cross(p_.inertia_kgm2 * w));  // (3)
  dx.segment<3>(StateIndex::kP) = r_bn * v;  // (4)
  dx.segment<4>(StateIndex::kQ) = 0.5 * QuatMultiply(q, Quat(0.0, w.x(), w.y(), w.z()));  // (4)
  dx[StateIndex::kOmegaR] = omega_dot[0];
  dx[StateIndex::kOmegaL] = omega_dot[1];

  if (out) {
    out->f_prop_b = f_prop_total;
    out->m_prop_b = m_prop_total;
    out->f_aero_b = f_aero;
    out->m_aero_b = m_aero;
    out->f_contact_b = f_contact;
    out->m_contact_b = m_contact;
    out->f_grav_b = f_grav;
    for (int i = 0; i < 2; ++i) {
      out->thrust_n[i] = thrust[i];
      out->torque_nm[i] = torque[i];
      out->v_ind_mps[i] = v_ind[i];
      out->r_slip_m[i] = r_slip[i];
    }
    out->contacts = contacts;
    out->lowest_point_height_m = lowest;
    out->specific_force_b = f_ng / p_.mass_kg;
    out->v_air_b = v_air;
  }
  return dx;
}

}  // namespace xvert::sim
