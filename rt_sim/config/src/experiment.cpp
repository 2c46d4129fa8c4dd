#include "xvert/sim/experiment.hpp"

#include <cstdio>
#include <memory>
#include <stdexcept>

namespace xvert::sim {

ExperimentConfig DefaultExperimentConfig(const std::string& root) {
  return {root + "/config/xvert.yaml", root + "/config/gains/sim.yaml", root + "/config/maneuver_benchmark.yaml"};
}

LoadedExperiment LoadExperiment(const ExperimentConfig& c) {
  LoadedExperiment e;
  e.vehicle = LoadVehicle(c.vehicle_path);
  e.sensors = LoadSensors(c.vehicle_path);
  e.maneuver = LoadManeuver(c.maneuver_path);
  e.gains = LoadGains(c.gains_path);
  e.trim = SolveHoverTrim(VehicleModel(e.vehicle));
  e.fc_matches_plant = c.fc_vehicle_path.empty() || c.fc_vehicle_path == c.vehicle_path;
  if (e.fc_matches_plant) {
    e.fc_vehicle = e.vehicle;
    e.fc_trim = e.trim;
    e.config_hash = ConfigHash({c.vehicle_path, c.gains_path, c.maneuver_path});
  } else {
    e.fc_vehicle = LoadVehicle(c.fc_vehicle_path);
    e.fc_trim = SolveHoverTrim(VehicleModel(e.fc_vehicle));
    e.config_hash = ConfigHash({c.vehicle_path, c.gains_path, c.maneuver_path, c.fc_vehicle_path});
  }
  if (!c.wind_path.empty()) {
    e.wind = LoadWind(c.wind_path);
    // The hash of the same files without wind stays what it was.
    std::vector<std::string> files{c.vehicle_path, c.gains_path, c.maneuver_path};
    if (!e.fc_matches_plant) files.push_back(c.fc_vehicle_path);
    files.push_back(c.wind_path);
    e.config_hash = ConfigHash(files);
  }
  return e;
}

ctrl::FlightControllerParams MakeFlightControllerParams(const LoadedExperiment& e, ctrl::ControllerKind kind) {
  ctrl::FlightControllerParams p;
  p.kind = kind;
  p.dt_s = e.gains.dt_s;
  p.model = MakeControlModel(e.fc_vehicle, e.fc_trim, e.gains.g_diag);
  p.madgwick = e.gains.madgwick;
  p.vertical = e.gains.vertical;
  p.velocity = e.gains.velocity;
  p.bnc = e.gains.bnc;
  p.ndi = e.gains.ndi;
  p.indi = e.gains.indi;
  return p;
}

SilSetup MakeSilSetup(const LoadedExperiment& e, ctrl::ControllerKind kind, std::uint64_t seed) {
  SilSetup s;
  s.vehicle = e.vehicle;
  s.sensors = e.sensors;
  s.maneuver = e.maneuver;
  s.fc = MakeFlightControllerParams(e, kind);
  s.seed = seed;
  s.wind = e.wind;
  return s;
}

void WriteRunCsv(const std::string& path, const SilResult& r, ctrl::ControllerKind kind) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "w"), &std::fclose);
  if (!f) throw std::runtime_error(path + ": cannot open for writing");
  std::fputs(
      "t_s,controller,q0,q1,q2,q3,q0_ref,q1_ref,q2_ref,q3_ref,q0_est,q1_est,q2_est,q3_est,"
      "pd_m,pd_ref_m,pd_est_m,u_mps,u_ref_mps,u_est_mps,vx_mps,vy_mps,vz_mps,wx_radps,wy_radps,wz_radps,"
      "omega_r_radps,omega_l_radps,delta_a_rad,delta_e_rad,tau_r,tau_t,delta_r_rad,delta_l_rad,tau_right,tau_left,"
      "acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z,sonar_m,sonar_timeout,contacts\n",
      f.get());
  const char* name = ctrl::ToString(kind);
  for (const StepRecord& s : r.log) {
    const auto& x = s.x;
    const Eigen::Matrix3d rbn = BodyToNed(x.segment<4>(StateIndex::kQ));
    const Eigen::Vector3d v_ned = rbn * x.segment<3>(StateIndex::kV);
    std::fprintf(f.get(),
                 "%.3f,%s,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,"
                 "%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,"
                 "%.3f,%.3f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,"
                 "%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%d,%d\n",
                 s.t_s, name, x[9], x[10], x[11], x[12], s.ref.q[0], s.ref.q[1], s.ref.q[2], s.ref.q[3],
                 double(s.est.q.w), double(s.est.q.x), double(s.est.q.y), double(s.est.q.z), x[8], s.ref.pd_m,
                 double(s.est.pd_m), x[0], s.ref.u_mps, double(s.est.u_mps), v_ned.x(), v_ned.y(), v_ned.z(), x[3], x[4],
                 x[5], x[13], x[14], double(s.u.delta_a_rad), double(s.u.delta_e_rad), double(s.u.tau_r),
                 double(s.u.tau_t), double(s.act.delta_right_rad), double(s.act.delta_left_rad),
                 double(s.act.tau_right), double(s.act.tau_left), s.z.acc_mps2.x(), s.z.acc_mps2.y(),
                 s.z.acc_mps2.z(), s.z.gyr_radps.x(), s.z.gyr_radps.y(), s.z.gyr_radps.z(), s.z.sonar_m,
                 s.z.sonar_timeout ? 1 : 0, s.contacts);
  }
  if (std::ferror(f.get())) throw std::runtime_error(path + ": write failed");
}

}  // namespace xvert::sim
