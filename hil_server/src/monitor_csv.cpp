// The CSV rows of hil_monitor's record mode (monitor_csv.hpp). Each type's
// fields are listed once, in IDL order, in a Fields() visitor that both the
// header and the row writer walk.
#include "xvert/hil/monitor_csv.hpp"

#include <array>
#include <cinttypes>
#include <cstdio>
#include <type_traits>

namespace xvert::hil {

namespace {

template <class V>
void Fields(const msg::LatencySummary& m, V& v) {
  v("count", m.count());
  v("min_ns", m.min_ns());
  v("p50_ns", m.p50_ns());
  v("p90_ns", m.p90_ns());
  v("p99_ns", m.p99_ns());
  v("p999_ns", m.p999_ns());
  v("max_ns", m.max_ns());
}

template <class V>
void Fields(const msg::SensorFrame& m, V& v) {
  v("run_id", m.run_id());
  v("seq", m.seq());
  v("sim_time_s", m.sim_time_s());
  v("send_mono_ns", m.send_mono_ns());
  v("acc_mps2", m.acc_mps2());
  v("gyr_radps", m.gyr_radps());
  v("sonar_m", m.sonar_m());
  v("sonar_timeout", m.sonar_timeout());
  v("u_ref_mps", m.u_ref_mps());
  v("w_ref_radps", m.w_ref_radps());
  v("pd_ref_m", m.pd_ref_m());
  v("q_ref", m.q_ref());
}

template <class V>
void Fields(const msg::ActuatorCommand& m, V& v) {
  v("run_id", m.run_id());
  v("frame_seq", m.frame_seq());
  v("frame_send_mono_ns", m.frame_send_mono_ns());
  v("send_mono_ns", m.send_mono_ns());
  v("source", static_cast<std::uint32_t>(m.source()));  // 0 SIL, 1 FC, 2 failsafe
  v("delta_right_rad", m.delta_right_rad());
  v("delta_left_rad", m.delta_left_rad());
  v("tau_right", m.tau_right());
  v("tau_left", m.tau_left());
  v("delta_a_rad", m.delta_a_rad());
  v("delta_e_rad", m.delta_e_rad());
  v("tau_r", m.tau_r());
  v("tau_t", m.tau_t());
}

template <class V>
void Fields(const msg::VehicleState& m, V& v) {
  v("run_id", m.run_id());
  v("seq", m.seq());
  v("sim_time_s", m.sim_time_s());
  v("p_ned_m", m.p_ned_m());
  v("v_body_mps", m.v_body_mps());
  v("w_body_radps", m.w_body_radps());
  v("q", m.q());
  v("omega_rotor_radps", m.omega_rotor_radps());
  v("specific_force_mps2", m.specific_force_mps2());
  v("contacts", m.contacts());
  v("applied_cmd_seq", m.applied_cmd_seq());
  v("command_age_steps", m.command_age_steps());
}

template <class V>
void Fields(const msg::FcTelemetry& m, V& v) {
  v("run_id", m.run_id());
  v("frame_seq", m.frame_seq());
  v("boot_id", m.boot_id());
  v("loop_counter", m.loop_counter());
  v("fc_proc_ns", m.fc_proc_ns());
  v("q_est", m.q_est());
  v("u_est_mps", m.u_est_mps());
  v("pd_est_m", m.pd_est_m());
  v("w_est_radps", m.w_est_radps());
}

template <class V>
void Fields(const msg::LoopStats& m, V& v) {
  v("run_id", m.run_id());
  v("steps", m.steps());
  v("sim_time_s", m.sim_time_s());
  v("realtime", m.realtime());
  v("priority", m.priority());
  v("cpu", m.cpu());
  v("rate_hz", m.rate_hz());
  v("overruns", m.overruns());
  v("missed_deadlines", m.missed_deadlines());
  v("command_timeouts", m.command_timeouts());
  v("commands_received", m.commands_received());
  v("frames_dropped", m.frames_dropped());
  v("wakeup_window", m.wakeup_window());
  v("wakeup_total", m.wakeup_total());
  v("compute_total", m.compute_total());
  v("command_age_hist", m.command_age_hist());
  v("no_command_steps", m.no_command_steps());
  v("loop_delay_total", m.loop_delay_total());
  v("apply_mode", m.apply_mode());  // 0 at arrival, 1 at the next frame
  v("commands_stale", m.commands_stale());
  v("commands_rejected", m.commands_rejected());  // foreign_writer, wrong_source, wrong_run, future_frame, non_finite, out_of_range
  v("stale_events", m.stale_events());
  v("failsafe_periods", m.failsafe_periods());
  v("failsafe_longest_periods", m.failsafe_longest_periods());
  v("failsafe_engaged", m.failsafe_engaged());
  v("failsafe_action", m.failsafe_action());  // 0 hold, 1 hover, 2 motors off, 3 stop
}

template <class V>
void Fields(const msg::LinkStats& m, V& v) {
  v("run_id", m.run_id());
  v("frames_sent", m.frames_sent());
  v("replies_on_time", m.replies_on_time());
  v("replies_late", m.replies_late());
  v("replies_lost", m.replies_lost());
  v("replies_duplicate", m.replies_duplicate());
  v("replies_out_of_order", m.replies_out_of_order());
  v("rejected_packets", m.rejected_packets());
  v("fc_reboots", m.fc_reboots());
  v("jitter_ns", m.jitter_ns());
  v("rtt_window", m.rtt_window());
  v("rtt_total", m.rtt_total());
  v("fc_proc_total", m.fc_proc_total());
  v("network_total", m.network_total());
  v("server_downlink_total", m.server_downlink_total());
  v("server_uplink_total", m.server_uplink_total());
}

// Column names: name, name_i for arrays, name_field for a LatencySummary.
struct HeaderWriter {
  std::string* out;
  std::string prefix;
  template <class T>
  void operator()(const char* name, const T& value) {
    if constexpr (std::is_same_v<T, msg::LatencySummary>) {
      HeaderWriter inner{out, prefix + name + "_"};
      Fields(value, inner);
    } else if constexpr (requires { std::tuple_size<T>::value; }) {
      for (std::size_t i = 0; i < std::tuple_size<T>::value; ++i) *out += "," + prefix + name + "_" + std::to_string(i);
    } else {
      *out += "," + prefix + name;
    }
  }
};

struct RowWriter {
  std::string* out;
  template <class T>
  void operator()(const char* name, const T& value) {
    if constexpr (std::is_same_v<T, msg::LatencySummary>) {
      Fields(value, *this);
    } else if constexpr (requires { std::tuple_size<T>::value; }) {
      for (const auto& x : value) (*this)(name, x);
    } else {
      char buf[40];
      int n = 0;
      if constexpr (std::is_same_v<T, bool>) {
        n = std::snprintf(buf, sizeof buf, ",%d", value ? 1 : 0);
      } else if constexpr (std::is_same_v<T, double>) {
        n = std::snprintf(buf, sizeof buf, ",%.17g", value);
      } else if constexpr (std::is_same_v<T, float>) {
        n = std::snprintf(buf, sizeof buf, ",%.9g", static_cast<double>(value));
      } else if constexpr (std::is_signed_v<T>) {
        n = std::snprintf(buf, sizeof buf, ",%" PRId64, static_cast<std::int64_t>(value));
      } else {
        n = std::snprintf(buf, sizeof buf, ",%" PRIu64, static_cast<std::uint64_t>(value));
      }
      if (n > 0) out->append(buf, static_cast<std::size_t>(n));
    }
  }
};

template <class T>
std::string Header() {
  std::string out = "rx_mono_ns";
  HeaderWriter h{&out, ""};
  Fields(T{}, h);
  return out;
}

template <class T>
void Row(const T& m, std::int64_t rx_ns, std::string* out) {
  char buf[32];
  const int n = std::snprintf(buf, sizeof buf, "%" PRId64, rx_ns);
  if (n > 0) out->append(buf, static_cast<std::size_t>(n));
  RowWriter r{out};
  Fields(m, r);
  *out += '\n';
}

}  // namespace

std::string CsvHeader(MonTopic t) {
  switch (t) {
    case MonTopic::kSensorFrame:
      return Header<msg::SensorFrame>();
    case MonTopic::kActuatorCommand:
      return Header<msg::ActuatorCommand>();
    case MonTopic::kVehicleState:
      return Header<msg::VehicleState>();
    case MonTopic::kFcTelemetry:
      return Header<msg::FcTelemetry>();
    case MonTopic::kLoopStats:
      return Header<msg::LoopStats>();
    case MonTopic::kLinkStats:
      return Header<msg::LinkStats>();
  }
  return {};
}

void AppendCsvRow(const msg::SensorFrame& m, std::int64_t rx_ns, std::string* out) { Row(m, rx_ns, out); }
void AppendCsvRow(const msg::ActuatorCommand& m, std::int64_t rx_ns, std::string* out) { Row(m, rx_ns, out); }
void AppendCsvRow(const msg::VehicleState& m, std::int64_t rx_ns, std::string* out) { Row(m, rx_ns, out); }
void AppendCsvRow(const msg::FcTelemetry& m, std::int64_t rx_ns, std::string* out) { Row(m, rx_ns, out); }
void AppendCsvRow(const msg::LoopStats& m, std::int64_t rx_ns, std::string* out) { Row(m, rx_ns, out); }
void AppendCsvRow(const msg::LinkStats& m, std::int64_t rx_ns, std::string* out) { Row(m, rx_ns, out); }

}  // namespace xvert::hil
