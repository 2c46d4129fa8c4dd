// xvert_fc_replay: the same downlinks through another flight controller,
// open loop, and its replies against the recorded ones. Reads a record of
// xvert_pil_bridge (--record: lines "D <hex>" for every datagram the image
// got, "U <hex>" for every reply), sends each recorded downlink, in order
// and one at a time, to --fc (e.g. xvert_fc_emulator: the x86 build of the
// same code), and compares each reply with the image's reply to the same
// frame (by echo_seq): the four commands, the attitude estimate, u_est,
// pd_est and the flags, field by field.
//
// Prints, per field, the max |difference| and the frame where it occurs,
// and how many replies are bit-identical in every compared field; with
// --json FILE the same as JSON. Exit 0 when every recorded reply found its
// counterpart and the max difference is at most --tolerance (default 0:
// bit-identical), 1 otherwise, 2 on bad usage or I/O errors.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include <CLI/CLI.hpp>

#include "xvert/link/protocol.hpp"
#include "xvert/link/udp_transport.hpp"

namespace {

namespace link = xvert::link;

bool ParseHex(const std::string& s, std::vector<std::uint8_t>* out) {
  if (s.size() % 2 != 0) return false;
  out->clear();
  for (std::size_t i = 0; i < s.size(); i += 2) {
    unsigned v = 0;
    if (std::sscanf(s.c_str() + i, "%2x", &v) != 1) return false;
    out->push_back(static_cast<std::uint8_t>(v));
  }
  return true;
}

constexpr int kFields = 11;
const char* const kFieldNames[kFields] = {"delta_right_rad", "delta_left_rad", "tau_right", "tau_left", "q_est_w",
                                          "q_est_x", "q_est_y", "q_est_z", "u_est_mps", "pd_est_m", "flags"};

void Fields(const link::Uplink& u, double* f) {
  f[0] = u.delta_right_rad;
  f[1] = u.delta_left_rad;
  f[2] = u.tau_right;
  f[3] = u.tau_left;
  for (int i = 0; i < 4; ++i) f[4 + i] = u.q_est[i];
  f[8] = u.u_est_mps;
  f[9] = u.pd_est_m;
  f[10] = u.flags & link::kUplinkFlagGroundIdle;  // estimator_reset follows the boot, not the code
}

struct ReplayOptions {
  std::string record, fc = "127.0.0.1:47801", json;
  double tolerance = 0.0;
  int timeout_ms = 1000;
};

void DeclareOptions(CLI::App& app, ReplayOptions* o) {
  app.add_option("record", o->record, "xvert_pil_bridge --record file")->required();
  app.add_option("--fc", o->fc, "the FC to replay through, ADDR:PORT");
  app.add_option("--tolerance", o->tolerance, "largest accepted |difference| of any field (default 0: bit-identical)");
  app.add_option("--timeout-ms", o->timeout_ms, "how long to wait for each reply");
  app.add_option("--json", o->json, "write the comparison as JSON");
}

// The record: every downlink in order, every reply by its echo_seq.
struct Record {
  std::vector<std::vector<std::uint8_t>> downs;
  std::unordered_map<std::uint32_t, link::Uplink> ups;  // by echo_seq
};

// False, the reason printed, when the file cannot be read or is not a record.
bool ReadRecord(const std::string& path, Record* r) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "xvert_fc_replay: cannot open %s\n", path.c_str());
    return false;
  }
  std::string line;
  std::vector<std::uint8_t> bytes;
  while (std::getline(in, line)) {
    if (line.size() < 3 || line[1] != ' ' || !ParseHex(line.substr(2), &bytes)) {
      std::fprintf(stderr, "xvert_fc_replay: %s: bad line '%.40s'\n", path.c_str(), line.c_str());
      return false;
    }
    if (line[0] == 'D') {
      r->downs.push_back(bytes);
    } else if (line[0] == 'U') {
      link::Uplink u;
      if (link::DecodeUplink(bytes.data(), bytes.size(), &u) != link::DecodeError::kOk) {
        std::fprintf(stderr, "xvert_fc_replay: %s: a recorded reply does not decode\n", path.c_str());
        return false;
      }
      r->ups[u.echo_seq] = u;
    }
  }
  return true;
}

// The socket to --fc; null, the reason printed, when it cannot be opened.
std::unique_ptr<link::UdpTransport> OpenFc(const std::string& fc) {
  const auto colon = fc.rfind(':');
  if (colon == std::string::npos) {
    std::fprintf(stderr, "xvert_fc_replay: --fc ADDR:PORT, not '%s'\n", fc.c_str());
    return nullptr;
  }
  link::UdpConfig uc;
  uc.peer_address = fc.substr(0, colon);
  uc.peer_port = static_cast<std::uint16_t>(std::stoi(fc.substr(colon + 1)));
  std::string err;
  auto udp = link::UdpTransport::Open(uc, &err);
  if (!udp) std::fprintf(stderr, "xvert_fc_replay: %s\n", err.c_str());
  return udp;
}

// The comparison, field by field: the max |difference| and the seq of the
// frame where it first occurs, and the replies identical in every field.
struct Comparison {
  double max_diff[kFields] = {};
  std::uint32_t max_at[kFields] = {};
  std::uint64_t compared = 0, identical = 0, unanswered = 0, not_recorded = 0;

  void Add(std::uint32_t seq, const link::Uplink& recorded, const link::Uplink& replayed) {
    double a[kFields], b[kFields];
    Fields(recorded, a);
    Fields(replayed, b);
    bool same = true;
    for (int i = 0; i < kFields; ++i) {
      const double diff = std::fabs(a[i] - b[i]);
      if (a[i] != b[i]) same = false;
      if (diff > max_diff[i]) {
        max_diff[i] = diff;
        max_at[i] = seq;
      }
    }
    ++compared;
    if (same) ++identical;
  }
  double worst() const {
    double w = 0.0;
    for (double m : max_diff) w = std::fmax(w, m);
    return w;
  }
};

// Each recorded downlink, in order and one at a time, through the FC; false
// when one cannot be sent.
bool Replay(const ReplayOptions& o, const Record& r, link::UdpTransport& udp, Comparison* c) {
  std::uint8_t buf[256];
  link::UdpTransport::Datagram dg;
  for (const auto& d : r.downs) {
    link::Downlink dl;
    const bool valid = link::DecodeDownlink(d.data(), d.size(), &dl) == link::DecodeError::kOk;
    if (!udp.Send(d.data(), d.size())) {
      std::fprintf(stderr, "xvert_fc_replay: send to %s failed\n", o.fc.c_str());
      return false;
    }
    if (!valid) continue;  // neither FC answers it
    link::Uplink u;
    bool got = false;
    while (!got && udp.WaitReadable(std::int64_t{o.timeout_ms} * 1'000'000)) {
      while (udp.Receive(buf, sizeof buf, &dg)) {
        if (link::DecodeUplink(buf, dg.len, &u) == link::DecodeError::kOk && u.echo_seq == dl.seq) got = true;
      }
    }
    if (!got) {
      ++c->unanswered;
      continue;
    }
    const auto it = r.ups.find(dl.seq);
    if (it == r.ups.end()) {
      ++c->not_recorded;
      continue;
    }
    c->Add(dl.seq, it->second, u);
  }
  return true;
}

void Print(const ReplayOptions& o, const Record& r, const Comparison& c) {
  std::printf("xvert_fc_replay: %zu downlinks replayed through %s, %llu replies compared, %llu bit-identical in every "
              "field, %llu unanswered, %llu without a recorded reply; max |difference| %g\n",
              r.downs.size(), o.fc.c_str(), static_cast<unsigned long long>(c.compared),
              static_cast<unsigned long long>(c.identical), static_cast<unsigned long long>(c.unanswered),
              static_cast<unsigned long long>(c.not_recorded), c.worst());
  for (int i = 0; i < kFields; ++i) {
    std::printf("  %-16s max |diff| %-12g%s\n", kFieldNames[i], c.max_diff[i],
                c.max_diff[i] > 0.0 ? (" at seq " + std::to_string(c.max_at[i])).c_str() : "");
  }
}

// False, the reason printed, when the file cannot be written.
bool WriteJson(const std::string& path, const Record& r, const Comparison& c) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) {
    std::fprintf(stderr, "xvert_fc_replay: --json '%s': cannot write\n", path.c_str());
    return false;
  }
  std::fprintf(f, "{\n  \"downlinks\": %zu,\n  \"compared\": %llu,\n  \"identical\": %llu,\n  \"unanswered\": %llu,\n"
               "  \"not_recorded\": %llu,\n  \"max_abs_diff\": %.9g,\n  \"fields\": {",
               r.downs.size(), static_cast<unsigned long long>(c.compared), static_cast<unsigned long long>(c.identical),
               static_cast<unsigned long long>(c.unanswered), static_cast<unsigned long long>(c.not_recorded),
               c.worst());
  for (int i = 0; i < kFields; ++i) {
    std::fprintf(f, "%s\n    \"%s\": {\"max_abs_diff\": %.9g, \"at_seq\": %u}", i ? "," : "", kFieldNames[i],
                 c.max_diff[i], c.max_at[i]);
  }
  std::fprintf(f, "\n  }\n}\n");
  std::fclose(f);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"xvert_fc_replay: recorded downlinks through another FC, its replies against the recorded ones"};
  ReplayOptions o;
  DeclareOptions(app, &o);
  CLI11_PARSE(app, argc, argv);

  Record r;
  if (!ReadRecord(o.record, &r)) return 2;
  const std::unique_ptr<link::UdpTransport> udp = OpenFc(o.fc);
  if (!udp) return 2;
  Comparison c;
  if (!Replay(o, r, *udp, &c)) return 2;
  Print(o, r, c);
  if (!o.json.empty() && !WriteJson(o.json, r, c)) return 2;
  const bool ok = c.compared > 0 && c.unanswered == 0 && c.not_recorded == 0 && c.compared == r.ups.size() &&
                  c.worst() <= o.tolerance;
  return ok ? 0 : 1;
}
