#include "m0_time.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "xvert/rt/run_metadata.hpp"

namespace xvert::emulator {

bool LoadM0Time(const std::string& path, M0Time* t, std::string* err) {
  std::ifstream in(path);
  if (!in) {
    *err = "cannot open " + path;
    return false;
  }
  t->path = path;
  std::string line;
  std::uint64_t row = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      const std::string kv = line.substr(line.find_first_not_of("# "));
      const std::size_t comma = kv.find(',');
      if (comma == std::string::npos) continue;
      const std::string key = kv.substr(0, comma), value = kv.substr(comma + 1);
      try {
        if (key == "controller") t->controller = value;
        else if (key == "f_cpu_hz") t->f_cpu_hz = std::stod(value);
        else if (key == "every") t->every = std::stoull(value);
      } catch (const std::exception&) {
        *err = path + ": bad '" + key + "' line";
        return false;
      }
      continue;
    }
    if (line.rfind("k,", 0) == 0) continue;  // the column header
    std::istringstream ss(line);
    std::string k_s, t_s, cycles_s;
    if (!std::getline(ss, k_s, ',') || !std::getline(ss, t_s, ',') || !std::getline(ss, cycles_s, ',')) {
      *err = path + ": bad row '" + line + "'";
      return false;
    }
    try {
      const std::uint64_t k = std::stoull(k_s);
      const double cycles = std::stod(cycles_s);
      if (t->every == 0 || t->f_cpu_hz <= 0.0) {
        *err = path + ": rows before the 'every' and 'f_cpu_hz' lines";
        return false;
      }
      if (k != row * t->every || !(cycles > 0.0)) {
        *err = path + ": row " + std::to_string(row) + " has k " + k_s + " (expected " +
               std::to_string(row * t->every) + ") or cycles " + cycles_s;
        return false;
      }
      t->step_ns.push_back(static_cast<std::int64_t>(cycles * 1e9 / t->f_cpu_hz + 0.5));
    } catch (const std::exception&) {
      *err = path + ": bad row '" + line + "'";
      return false;
    }
    ++row;
  }
  if (t->step_ns.empty() || t->controller.empty()) {
    *err = path + ": no controller line or no rows";
    return false;
  }
  std::vector<std::int64_t> sorted = t->step_ns;
  std::sort(sorted.begin(), sorted.end());
  t->p50_ns = sorted[(sorted.size() - 1) / 2];
  t->max_ns = sorted.back();
  return true;
}

std::string M0TableNote(const M0Time& t) {
  char note[512] = "";
  if (t.enabled()) {
    std::snprintf(note, sizeof note,
                  ", + modelled M0+ time per step from %s (%s, %zu steps, every %llu frames: p50 %.1f us, max %.1f us)",
                  t.path.c_str(), t.controller.c_str(), t.step_ns.size(), static_cast<unsigned long long>(t.every),
                  static_cast<double>(t.p50_ns) * 1e-3, static_cast<double>(t.max_ns) * 1e-3);
  }
  return note;
}

std::string M0TableJson(const M0Time& t) {
  if (!t.enabled()) return "  \"m0_time\": null,\n";
  return "  \"m0_time\": {\"table\": " + rt::JsonQuote(t.path) + ", \"controller\": " + rt::JsonQuote(t.controller) +
         ", \"steps\": " + std::to_string(t.step_ns.size()) + ", \"every\": " + std::to_string(t.every) +
         ", \"p50_ns\": " + std::to_string(t.p50_ns) + ", \"max_ns\": " + std::to_string(t.max_ns) + "},\n";
}

std::string M0AppliedNote(const rt::LatencyHistogram& h) {
  const rt::LatencySummary m = h.Summary();
  if (m.count == 0) return "";
  char buf[160];
  std::snprintf(buf, sizeof buf, "; modelled M0+ time waited for by %llu replies: p50 %.1f us, max %.1f us",
                static_cast<unsigned long long>(m.count), static_cast<double>(m.p50_ns) * 1e-3,
                static_cast<double>(m.max_ns) * 1e-3);
  return buf;
}

}  // namespace xvert::emulator
