#include "truth_recorder.hpp"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <utility>

namespace xvert::sim::node {

namespace {

constexpr const char* kTruthHeader =
    "seq,sim_time_s,pn_m,pe_m,pd_m,u_mps,v_mps,w_mps,p_radps,q_radps,r_radps,q0,q1,q2,q3,omega_r_radps,"
    "omega_l_radps,contacts,applied_cmd_seq,command_age_steps,qref0,qref1,qref2,qref3,delta_a_rad,delta_e_rad,"
    "tau_r\n";

void WriteTruthRow(rt::RotatingFile& f, const StatePod& s) {
  char row[768];
  const int n = std::snprintf(row, sizeof row,
               "%" PRIu64 ",%.3f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
               "%.17g,%.17g,%u,%" PRIu64 ",%" PRId64 ",%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n",
               s.seq, s.sim_time_s, s.p_ned_m[0], s.p_ned_m[1], s.p_ned_m[2], s.v_body_mps[0], s.v_body_mps[1],
               s.v_body_mps[2], s.w_body_radps[0], s.w_body_radps[1], s.w_body_radps[2], s.q[0], s.q[1], s.q[2],
               s.q[3], s.omega_rotor_radps[0], s.omega_rotor_radps[1], unsigned(s.contacts), s.applied_cmd_seq,
               s.command_age_steps, s.q_ref[0], s.q_ref[1], s.q_ref[2], s.q_ref[3], double(s.u_att[0]),
               double(s.u_att[1]), double(s.u_att[2]));
  const bool ok = n > 0 && f.Write(row, std::min(sizeof row - 1, static_cast<size_t>(n)));
  if (!ok && f.records_lost() == 1)  // said once, live; the report and the exit status say the rest
    std::fprintf(stderr, "[rt_sim] ground-truth CSV: ROWS ARE BEING LOST: %s\n", f.last_error().c_str());
}

}  // namespace

bool TruthRecorder::Open(const NodeOptions& o, std::size_t reserve_rows, std::string* error) {
  csv_ = !o.truth_csv_path.empty();
  keep_ = o.keep_truth;
  if (csv_) {
    rt::RotatingFile::Options to;
    to.path = o.truth_csv_path;
    to.max_bytes = o.truth_max_bytes;
    to.keep = o.truth_keep;
    to.preamble = kTruthHeader;
    if (!file_.Open(to, error)) return false;
  }
  if (reserve_rows > 0) rows_.reserve(reserve_rows);
  return true;
}

void TruthRecorder::Record(const StatePod& s) {
  if (csv_) WriteTruthRow(file_, s);
  if (keep_) rows_.push_back(s);
}

void TruthRecorder::Finish(NodeResult* r) {
  file_.Close();
  r->truth_rotations = file_.rotations();
  r->truth_csv = csv_;
  r->truth_rows_written = file_.records_written();
  r->truth_rows_lost = file_.records_lost();
  r->truth_rows_on_disk = file_.records_on_disk();
  if (file_.records_lost() > 0) r->truth_write_error = file_.last_error();
  r->truth = std::move(rows_);
}

}  // namespace xvert::sim::node
