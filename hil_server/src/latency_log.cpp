#include "xvert/hil/latency_log.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

namespace xvert::hil {

namespace {

constexpr char kHeader[] =
    "run_id,seq,send_ns,rx_ns,rtt_ns,fc_ns,network_ns,class,out_of_order,boot_id,kernel_timestamp";
constexpr std::size_t kFields = 11;

[[noreturn]] void Fail(const std::string& path, std::uint64_t line, const std::string& what) {
  throw LatencyLogError(path + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + what);
}

bool ToInt64(std::string_view s, std::int64_t* v) {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool ToDouble(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*v);
}

// "# xvert latency log v1; rig R; partition P; rate_hz F; late_ms F; lost_ms F"
LatencyLogMeta ParseMeta(const std::string& path, const std::string& line) {
  const std::string prefix = "# xvert latency log v1;";
  if (line.rfind(prefix, 0) != 0) {
    Fail(path, 1,
         "not an xvert latency log (the first line must be '" + prefix +
             " rig ...', as xvert_hil_server --latency-log writes it)");
  }
  LatencyLogMeta m;
  std::set<std::string> seen;
  std::stringstream ss(line.substr(prefix.size()));
  std::string item;
  while (std::getline(ss, item, ';')) {
    std::stringstream is(item);
    std::string key, value, rest;
    is >> key >> value;
    if (key.empty()) continue;
    if (value.empty() || (is >> rest)) Fail(path, 1, "metadata item '" + item + "' is not 'key value'");
    seen.insert(key);
    double x = 0.0;
    if (key == "rig") m.rig = value;
    else if (key == "partition") m.partition = value;
    else if (key == "rate_hz" || key == "late_ms" || key == "lost_ms") {
      if (!ToDouble(value, &x) || x <= 0.0) Fail(path, 1, "metadata " + key + " '" + value + "' is not a number > 0");
      (key == "rate_hz" ? m.rate_hz : key == "late_ms" ? m.late_ms : m.lost_ms) = x;
    }
  }
  for (const char* k : {"rig", "partition", "rate_hz", "late_ms", "lost_ms"})
    if (!seen.count(k)) Fail(path, 1, std::string("metadata line lacks '") + k + "'");
  return m;
}

}  // namespace

LatencyLogData ReadLatencyLog(const std::string& path) {
  std::ifstream in(path);
  if (!in) Fail(path, 0, "cannot open file");
  LatencyLogData d;
  d.path = path;
  std::string line;
  if (!std::getline(in, line)) Fail(path, 0, "empty file (no metadata line, no header, no rows)");
  d.meta = ParseMeta(path, line);
  if (!std::getline(in, line)) Fail(path, 2, "no header line");
  if (line != kHeader) Fail(path, 2, "header is '" + line + "', expected '" + kHeader + "'");

  std::uint64_t line_no = 2;
  std::set<std::uint32_t> runs;
  std::vector<std::int64_t> periods;
  periods.reserve(1 << 16);
  std::int64_t prev_send = 0;
  std::uint32_t prev_run = 0, prev_seq = 0;
  bool have_prev = false;
  std::array<std::string_view, kFields> f;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::size_t n = 0, from = 0;
    for (;;) {
      const std::size_t c = line.find(',', from);
      if (n == kFields) Fail(path, line_no, "more than " + std::to_string(kFields) + " fields");
      f[n++] = std::string_view(line).substr(from, c == std::string::npos ? std::string::npos : c - from);
      if (c == std::string::npos) break;
      from = c + 1;
    }
    if (n != kFields) {
      Fail(path, line_no,
           std::to_string(n) + " fields, expected " + std::to_string(kFields) + " (a truncated or corrupt row)");
    }
    std::array<std::int64_t, 7> v{};  // run_id, seq, send, rx, rtt, fc, network
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!ToInt64(f[i], &v[i]))
        Fail(path, line_no, "field " + std::to_string(i + 1) + " '" + std::string(f[i]) + "' is not an integer");
    }
    const std::string_view cls = f[7];
    ++d.rows;
    const auto run = static_cast<std::uint32_t>(v[0]);
    const auto seq = static_cast<std::uint32_t>(v[1]);
    runs.insert(run);
    if (f[8] == "1") ++d.out_of_order;
    if (cls == "on_time" || cls == "late") {
      if (v[4] < 0) Fail(path, line_no, "negative round trip " + std::to_string(v[4]) + " ns");
      (cls == "on_time" ? d.on_time : d.late) += 1;
      d.rtt_s.push_back(double(v[4]) * 1e-9);
    } else if (cls == "lost") {
      ++d.lost;
    } else if (cls == "duplicate") {
      ++d.duplicate;
      continue;
    } else if (cls == "after_loss") {
      ++d.after_loss;
      continue;
    } else if (cls == "unknown") {
      ++d.unknown;
      continue;
    } else {
      Fail(path, line_no, "class '" + std::string(cls) + "' is not one of on_time, late, lost, duplicate, after_loss, unknown");
    }
    // Rows come in reply order; frames' send times are spaced by the loop
    // period when consecutive in sequence.
    if (have_prev && run == prev_run && seq == prev_seq + 1 && v[2] > prev_send) periods.push_back(v[2] - prev_send);
    prev_send = v[2];
    prev_run = run;
    prev_seq = seq;
    have_prev = true;
  }
  if (d.rows == 0) Fail(path, line_no, "no exchanges in the log (header only)");
  if (d.rtt_s.empty()) Fail(path, line_no, "no answered exchange in the log (" + std::to_string(d.lost) + " lost)");
  d.runs = runs.size();
  if (!periods.empty()) {
    std::nth_element(periods.begin(), periods.begin() + std::ptrdiff_t(periods.size() / 2), periods.end());
    d.send_period_s = double(periods[periods.size() / 2]) * 1e-9;
  }
  return d;
}

LatencyLogData MergeLatencyLogs(const std::vector<LatencyLogData>& parts) {
  if (parts.empty()) throw LatencyLogError("no latency log given");
  LatencyLogData m = parts.front();
  std::vector<double> periods{m.send_period_s};
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const LatencyLogData& p = parts[i];
    if (p.meta.rig != m.meta.rig || p.meta.rate_hz != m.meta.rate_hz) {
      Fail(p.path, 1, "rig '" + p.meta.rig + "' at " + std::to_string(p.meta.rate_hz) + " Hz, but " + m.path +
                          " is rig '" + m.meta.rig + "' at " + std::to_string(m.meta.rate_hz) +
                          " Hz: not parts of one log");
    }
    m.path += ", " + p.path;
    m.rtt_s.insert(m.rtt_s.end(), p.rtt_s.begin(), p.rtt_s.end());
    m.rows += p.rows;
    m.on_time += p.on_time;
    m.late += p.late;
    m.lost += p.lost;
    m.duplicate += p.duplicate;
    m.after_loss += p.after_loss;
    m.unknown += p.unknown;
    m.out_of_order += p.out_of_order;
    m.runs = std::max(m.runs, p.runs);  // a run continues across files
    periods.push_back(p.send_period_s);
  }
  std::sort(periods.begin(), periods.end());
  m.send_period_s = periods[periods.size() / 2];
  return m;
}

void CheckLatencyLog(const LatencyLogData& log, const LatencyLogExpect& expect) {
  if (!expect.rig.empty() && log.meta.rig != expect.rig) {
    Fail(log.path, 1, "the log is from rig '" + log.meta.rig + "', this tuning run is for rig '" + expect.rig + "'");
  }
  if (expect.rate_hz > 0.0) {
    char b[200];
    if (std::abs(log.meta.rate_hz - expect.rate_hz) > 1e-6 * expect.rate_hz) {
      std::snprintf(b, sizeof b, "the log was written at %g Hz, the gain preset runs at %g Hz", log.meta.rate_hz,
                    expect.rate_hz);
      Fail(log.path, 1, b);
    }
    if (log.send_period_s > 0.0 && std::abs(log.send_period_s * expect.rate_hz - 1.0) > 0.1) {
      std::snprintf(b, sizeof b, "its frames are %.3f ms apart (median), not the %g Hz it names (%.3f ms)",
                    log.send_period_s * 1e3, expect.rate_hz, 1e3 / expect.rate_hz);
      Fail(log.path, 0, b);
    }
  }
  if (log.loss_fraction() >= 0.5) {
    char b[160];
    std::snprintf(b, sizeof b, "%.1f %% of the frames were lost: no delay model can be drawn from this log",
                  log.loss_fraction() * 100.0);
    Fail(log.path, 0, b);
  }
}

sim::DelayModel DelayModelFromLog(const LatencyLogData& log, double extra_delay_s) {
  std::vector<double> d = log.rtt_s;
  for (double& x : d) x += extra_delay_s;
  return sim::DelayModel::Empirical(std::move(d), log.loss_fraction());
}

sim::DelayModel DelayModelFromServerReport(const std::string& path, double extra_delay_s, double* dds_hop_out_p50_s) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    Fail(path, 0, "cannot open file");
  } catch (const YAML::Exception& e) {
    Fail(path, static_cast<std::uint64_t>(e.mark.line + 1), "not a JSON report: " + e.msg);
  }
  auto number = [&](const YAML::Node& n, const std::string& key) {
    if (!n || !n.IsScalar()) Fail(path, 0, "the report has no number '" + key + "' (not a hil_server report?)");
    double x = 0.0;
    if (!ToDouble(n.Scalar(), &x)) Fail(path, 0, "'" + key + "' = '" + n.Scalar() + "' is not a number");
    return x;
  };
  if (!root.IsMap()) Fail(path, 0, "not a hil_server report (no JSON object)");
  const YAML::Node rtt = root["rtt"];
  if (!rtt || !rtt.IsMap()) Fail(path, 0, "the report has no 'rtt' summary (not a hil_server report?)");
  const double sent = number(root["frames_sent"], "frames_sent");
  const double lost = number(root["lost"], "lost");
  const double count = number(rtt["count"], "rtt.count");
  if (count <= 0.0) Fail(path, 0, "the report counts no answered exchange");
  // Quantile knots: (p, value).
  const std::array<std::pair<double, const char*>, 6> knots{
      {{0.0, "min_ns"}, {0.5, "p50_ns"}, {0.9, "p90_ns"}, {0.99, "p99_ns"}, {0.999, "p999_ns"}, {1.0, "max_ns"}}};
  std::array<double, 6> v{};
  for (std::size_t i = 0; i < knots.size(); ++i) {
    v[i] = number(rtt[knots[i].second], std::string("rtt.") + knots[i].second) * 1e-9;
    if (v[i] < 0.0 || (i > 0 && v[i] < v[i - 1])) Fail(path, 0, "rtt percentiles are not increasing");
  }
  if (dds_hop_out_p50_s) {
    const YAML::Node hop = root["dds_hop_out"];
    *dds_hop_out_p50_s = hop && hop.IsMap() ? number(hop["p50_ns"], "dds_hop_out.p50_ns") * 1e-9 : 0.0;
  }
  constexpr int kPoints = 1000;
  std::vector<double> samples;
  samples.reserve(kPoints);
  for (int i = 0; i < kPoints; ++i) {
    const double p = (i + 0.5) / kPoints;
    std::size_t k = 1;
    while (k + 1 < knots.size() && knots[k].first < p) ++k;
    const double p0 = knots[k - 1].first, p1 = knots[k].first;
    samples.push_back(v[k - 1] + (v[k] - v[k - 1]) * (p - p0) / (p1 - p0) + extra_delay_s);
  }
  const double loss = sent > 0.0 ? lost / sent : 0.0;
  if (loss >= 0.5) Fail(path, 0, "more than half of the frames were lost: no delay model can be drawn");
  return sim::DelayModel::Empirical(std::move(samples), loss);
}

}  // namespace xvert::hil
