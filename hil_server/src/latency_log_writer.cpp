#include "latency_log_writer.hpp"

#include <algorithm>
#include <cinttypes>

namespace xvert::hil {

bool LatencyLogWriter::Open(const ServerOptions& o, std::string* error) {
  if (o.latency_log_path.empty()) return true;
  char meta[512];
  std::snprintf(meta, sizeof meta, "# xvert latency log v1; rig %s; partition %s; rate_hz %g; late_ms %g; lost_ms %g\n",
                o.rig_name.empty() ? "-" : o.rig_name.c_str(), o.dds.partition.c_str(), o.rate_hz,
                double(o.monitor.late_after_ns) * 1e-6, double(o.monitor.lost_after_ns) * 1e-6);
  rt::RotatingFile::Options lo;
  lo.path = o.latency_log_path;
  lo.max_bytes = o.latency_log_max_bytes;
  lo.max_age_s = o.latency_log_max_age_s;
  lo.keep = o.latency_log_keep;
  lo.preamble = std::string(meta) +
                "run_id,seq,send_ns,rx_ns,rtt_ns,fc_ns,network_ns,class,out_of_order,boot_id,kernel_timestamp\n";
  return file_.Open(lo, error);
}

bool LatencyLogWriter::WriteQueued(std::FILE* log_stream) {
  bool any = false;
  LatencyRow r;
  char row[256];
  while (q_->Pop(&r)) {
    any = true;
    if (!file_.is_open()) continue;
    const char* cls = r.cls == LatencyRow::kLostClass ? "lost" : ToString(static_cast<ReplyClass>(r.cls));
    const int n = std::snprintf(row, sizeof row, "%u,%u,%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64
                                ",%s,%d,%u,%d\n", r.run_id, r.seq, r.send_ns, r.rx_ns, r.rtt_ns, r.fc_ns,
                                r.network_ns, cls, r.out_of_order ? 1 : 0, r.boot_id, r.kernel_timestamp ? 1 : 0);
    if (n > 0 && file_.Write(row, std::min(sizeof row - 1, static_cast<std::size_t>(n)))) {
      rows_.fetch_add(1, std::memory_order_relaxed);
    } else if (file_.records_lost() == 1) {
      // Said once, live (this thread writes the log stream itself); the
      // report and the exit status say the rest.
      std::fprintf(log_stream, "[hil] latency log: ROWS ARE BEING LOST: %s\n", file_.last_error().c_str());
      std::fflush(log_stream);
    }
    rotations_.store(file_.rotations(), std::memory_order_relaxed);
  }
  return any;
}

void LatencyLogWriter::Close(ServerResult* r) {
  r->log_rows = rows();
  r->log_rotations = file_.rotations();
  r->log_write_lost = file_.records_lost();
  r->log_rows_on_disk = file_.records_on_disk();
  if (file_.records_lost() > 0) r->log_write_error = file_.last_error();
  file_.Close();
}

}  // namespace xvert::hil
