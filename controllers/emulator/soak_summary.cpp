#include "soak_summary.hpp"

#include "xvert/rt/clock.hpp"
#include "xvert/rt/process_memory.hpp"

namespace xvert::emulator {
namespace {

unsigned long long U(std::uint64_t v) { return static_cast<unsigned long long>(v); }
long long L(std::int64_t v) { return static_cast<long long>(v); }

}  // namespace

bool SoakSummary::Open(const char* path, char* buffer, std::size_t size) {
  jsonl_ = std::fopen(path, "w");
  if (jsonl_ == nullptr) return false;
  std::setvbuf(jsonl_, buffer, _IOFBF, size);
  return true;
}

void SoakSummary::Close() {
  if (jsonl_ != nullptr) std::fclose(jsonl_);
  jsonl_ = nullptr;
}

void SoakSummary::Write(const EmulatedFc& fc, bool final_window) {
  const std::int64_t now = rt::MonotonicNs();
  const EmulatedFc::Stats& s = fc.stats();
  const rt::LatencySummary w = s.proc_window_ns.Summary(), a = s.proc_ns.Summary();
  const rt::ProcessMemory mem = rt::ReadProcessMemory();
  const double window_s = static_cast<double>(now - last_ns_) * 1e-9;
  std::fprintf(stderr,
               "[fc] summary %llu%s: %.0f s, datagrams %llu (total %llu), replies %llu (total %llu), dropped %llu, "
               "send failed %llu | proc [us] window p50 %.1f p99 %.1f max %.1f, total p99 %.1f max %.1f | RSS %.1f MiB\n",
               U(index_), final_window ? " (final)" : "", window_s, U(s.datagrams - datagrams_), U(s.datagrams),
               U(s.replies - replies_), U(s.replies), U(s.drops_total() - dropped_), U(s.send_failed - send_failed_),
               static_cast<double>(w.p50_ns) * 1e-3, static_cast<double>(w.p99_ns) * 1e-3,
               static_cast<double>(w.max_ns) * 1e-3, static_cast<double>(a.p99_ns) * 1e-3,
               static_cast<double>(a.max_ns) * 1e-3, static_cast<double>(mem.rss_kib) / 1024.0);
  if (jsonl_ != nullptr) {
    std::fprintf(jsonl_,
                 "{\"process\": \"fc_emulator\", \"type\": \"summary\", \"index\": %llu, \"final\": %s, "
                 "\"unix_s\": %.3f, \"elapsed_s\": %.3f, \"window_s\": %.3f, \"rss_kib\": %lld, "
                 "\"hwm_kib\": %lld, \"window\": {",
                 U(index_), final_window ? "true" : "false", static_cast<double>(rt::RealtimeNs()) * 1e-9,
                 static_cast<double>(now - t0_ns_) * 1e-9, window_s, L(mem.rss_kib), L(mem.hwm_kib));
    WriteJsonCounts(s, w, a);
  }
  ++index_;
  last_ns_ = now;
  datagrams_ = s.datagrams;
  valid_ = s.valid;
  replies_ = s.replies;
  dropped_ = s.drops_total();
  send_failed_ = s.send_failed;
  boots_ = s.boots;
}

void SoakSummary::WriteJsonCounts(const EmulatedFc::Stats& s, const rt::LatencySummary& w,
                                  const rt::LatencySummary& a) {
  const char* kCounts = "\"datagrams\": %llu, \"valid\": %llu, \"replies\": %llu, \"dropped\": %llu, "
                        "\"send_failed\": %llu, \"boots\": %llu";
  const char* kProc = "{\"count\": %llu, \"min_ns\": %lld, \"p50_ns\": %lld, \"p90_ns\": %lld, "
                      "\"p99_ns\": %lld, \"p999_ns\": %lld, \"max_ns\": %lld}";
  std::fprintf(jsonl_, kCounts, U(s.datagrams - datagrams_), U(s.valid - valid_), U(s.replies - replies_),
               U(s.drops_total() - dropped_), U(s.send_failed - send_failed_), U(s.boots - boots_));
  std::fputs(", \"proc\": ", jsonl_);
  std::fprintf(jsonl_, kProc, U(w.count), L(w.min_ns), L(w.p50_ns), L(w.p90_ns), L(w.p99_ns), L(w.p999_ns),
               L(w.max_ns));
  std::fputs("}, \"total\": {", jsonl_);
  std::fprintf(jsonl_, kCounts, U(s.datagrams), U(s.valid), U(s.replies), U(s.drops_total()), U(s.send_failed),
               U(s.boots));
  std::fputs(", \"proc\": ", jsonl_);
  std::fprintf(jsonl_, kProc, U(a.count), L(a.min_ns), L(a.p50_ns), L(a.p90_ns), L(a.p99_ns), L(a.p999_ns),
               L(a.max_ns));
  std::fputs("}}\n", jsonl_);
  std::fflush(jsonl_);
}

}  // namespace xvert::emulator
