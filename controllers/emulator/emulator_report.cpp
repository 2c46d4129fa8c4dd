#include "emulator_report.hpp"

#include <cstdio>

#include "xvert/rt/run_metadata.hpp"

namespace xvert::emulator {
namespace {

unsigned long long U(std::uint64_t v) { return static_cast<unsigned long long>(v); }
long long L(std::int64_t v) { return static_cast<long long>(v); }

// The FC's counters; the stats JSON's lines after the configuration's.
void WriteFcCounters(std::FILE* f, const EmulatedFc& fc) {
  const EmulatedFc::Stats& s = fc.stats();
  std::fprintf(f, "  \"dropped_booting\": %llu,\n", U(s.dropped_booting));
  std::fprintf(f, "  \"first_boot_id\": %u,\n  \"boot_id\": %u,\n  \"boots\": %llu,\n", fc.first_boot_id(), fc.boot_id(),
               U(s.boots));
  std::fprintf(f, "  \"datagrams\": %llu,\n  \"valid\": %llu,\n  \"replies\": %llu,\n  \"send_failed\": %llu,\n",
               U(s.datagrams), U(s.valid), U(s.replies), U(s.send_failed));
  std::fprintf(f, "  \"run_resets\": %llu,\n  \"dropped\": %llu,\n  \"drops\": {", U(s.run_resets), U(s.drops_total()));
  bool first = true;
  for (std::size_t i = 1; i < link::kDecodeErrorCount; ++i) {
    std::fprintf(f, "%s\n    \"%s\": %llu", first ? "" : ",", ReasonKey(static_cast<link::DecodeError>(i)).c_str(),
                 U(s.drops[i]));
    first = false;
  }
  std::fprintf(f, "\n  },\n");
}

}  // namespace

std::string ReasonKey(link::DecodeError e) {
  std::string s = link::ToString(e);
  for (char& c : s) {
    if (c == ' ' || c == '-') c = '_';
  }
  return s;
}

std::string DropList(const EmulatedFc::Stats& s) {
  std::string drops;
  for (std::size_t i = 1; i < link::kDecodeErrorCount; ++i) {
    if (s.drops[i] == 0) continue;
    drops += (drops.empty() ? "" : ", ") + ReasonKey(static_cast<link::DecodeError>(i)) + " " + std::to_string(s.drops[i]);
  }
  return drops;
}

std::string SummaryTail(const EmulatedFc::Stats& s, double elapsed_s, bool interrupted) {
  const rt::LatencySummary p = s.proc_ns.Summary();
  char buf[320];
  std::snprintf(buf, sizeof buf, "proc p50 %.1f us p99 %.1f us max %.1f us, %llu boot(s), %llu run reset(s), %.1f s%s",
                static_cast<double>(p.p50_ns) * 1e-3, static_cast<double>(p.p99_ns) * 1e-3,
                static_cast<double>(p.max_ns) * 1e-3, U(s.boots), U(s.run_resets), elapsed_s,
                interrupted ? " (interrupted)" : "");
  return buf + M0AppliedNote(s.m0_ns) + "\n";
}

std::string ConfigJson(const EmulatorOptions& o, const EmulatorSetup& s, const std::string* udp_bind) {
  std::string j = "  \"controller\": " + rt::JsonQuote(ctrl::ToString(s.kind)) + ",\n" +
                  "  \"gains\": " + rt::JsonQuote(o.cfg.gains_path) + ",\n";
  if (udp_bind != nullptr) j += "  \"vehicle\": " + rt::JsonQuote(o.cfg.vehicle_path) + ",\n";
  j += "  \"config_hash\": " + rt::JsonQuote(s.config_hash) + ",\n";
  if (udp_bind != nullptr) {
    j += "  \"bind\": " + rt::JsonQuote(*udp_bind) + ",\n" + "  \"server\": " + rt::JsonQuote(o.server) + ",\n";
  }
  return j + "  \"kernel_timestamps\": " + (o.user_rx_timestamps ? "false" : "true") + ",\n" +
         "  \"proc_delay_us\": " + std::to_string(o.proc_delay_us) + ",\n" +
         "  \"proc_jitter_us\": " + std::to_string(o.proc_jitter_us) + ",\n" +
         "  \"seed\": " + std::to_string(o.seed) + ",\n" +
         "  \"reboot_after\": " + std::to_string(o.reboot_after) + ",\n" + M0TableJson(s.m0_time);
}

int WriteStatsJson(const std::string& path, const std::string& config_json, const EmulatedFc& fc,
                   const link::UdpTransport::Counters& c, double elapsed_s, bool interrupted) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  bool ok = f != nullptr;
  if (ok) {
    const EmulatedFc::Stats& s = fc.stats();
    const rt::LatencySummary p = s.proc_ns.Summary();
    std::fprintf(f, "{\n%s", config_json.c_str());
    std::fprintf(f, "  \"elapsed_s\": %.3f,\n  \"interrupted\": %s,\n", elapsed_s, interrupted ? "true" : "false");
    WriteFcCounters(f, fc);
    std::fprintf(f, "  \"transport\": {\"received\": %llu, \"rejected_source\": %llu, \"truncated\": %llu, "
                 "\"kernel_dropped\": %llu, \"receive_errors\": %llu, \"sent\": %llu, \"send_failed\": %llu},\n",
                 U(c.received), U(c.rejected_source), U(c.truncated), U(c.kernel_dropped), U(c.receive_errors),
                 U(c.sent), U(c.send_failed));
    const rt::LatencySummary m = s.m0_ns.Summary();
    std::fprintf(f, "  \"m0_time_applied_ns\": {\"count\": %llu, \"total\": %lld, \"min\": %lld, \"p50\": %lld, "
                 "\"p99\": %lld, \"max\": %lld},\n",
                 U(m.count), L(s.m0_total_ns), L(m.min_ns), L(m.p50_ns), L(m.p99_ns), L(m.max_ns));
    std::fprintf(f, "  \"proc_ns\": {\"count\": %llu, \"min\": %lld, \"p50\": %lld, \"p90\": %lld, \"p99\": %lld, "
                 "\"p999\": %lld, \"max\": %lld}\n}\n",
                 U(p.count), L(p.min_ns), L(p.p50_ns), L(p.p90_ns), L(p.p99_ns), L(p.p999_ns), L(p.max_ns));
    ok = !std::ferror(f);
    ok = std::fclose(f) == 0 && ok;
  }
  if (ok) return 0;
  std::fprintf(stderr, "xvert_fc_emulator: --stats-json '%s': cannot write\n", path.c_str());
  return 1;
}

}  // namespace xvert::emulator
