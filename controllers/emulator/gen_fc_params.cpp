// xvert_gen_fc_params: writes the flight-controller parameters of one
// controller as a C++ header (xvert_fc_params.hpp) for the Nano 33 IoT
// firmware, so that the board runs exactly the parameters the host builds
// from the YAML configuration (config/xvert.yaml, config/gains/*.yaml, the
// hover trim) and never parses YAML itself.
//
// The header holds one constexpr FlightControllerParams written as a C++20
// designated aggregate initialiser, every member named, in declaration order:
// a renamed, removed or reordered member is a compile error in the firmware
// rather than a value silently landing in the wrong field. Members added to
// the parameter structs without a matching line here would silently take
// their defaults, so the sizes of the structs are pinned below: adding a
// member stops this tool from compiling until it writes the member too.
//
// Floats are written with the fewest digits that read back to the same
// float (at most 9), so the firmware's values are bit-identical to the
// host's: the emulator (fc_emulator) and the board compute the same commands.
//
// Host-only (allocates, reads files, exceptions): never linked into firmware.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "xvert/ctrl/flight_controller.hpp"
#include "xvert/ctrl/gains_config.hpp"
#include "xvert/sim/experiment.hpp"

namespace {

namespace ctrl = xvert::ctrl;
namespace sim = xvert::sim;

// If one of these fails, a member was added to (or removed from) a parameter
// struct: declare it in the gains file's field table (GainFields(),
// controllers/config) or, for the model, write it in EmitModel below; then
// update the size.
static_assert(sizeof(ctrl::Vec3f) == 3 * sizeof(float));
static_assert(sizeof(ctrl::Mat3f) == 9 * sizeof(float));
static_assert(sizeof(ctrl::ControlModel) == 39 * sizeof(float));
static_assert(sizeof(ctrl::MadgwickImu::Params) == 1 * sizeof(float));
static_assert(sizeof(ctrl::VerticalEstimator::Params) == 4 * sizeof(float));
static_assert(sizeof(ctrl::VelocityGains) == 2 * sizeof(float));
static_assert(sizeof(ctrl::Bnc::Params) == 6 * sizeof(float));
static_assert(sizeof(ctrl::Ndi::Params) == 6 * sizeof(float));
static_assert(sizeof(ctrl::Indi::Params) == 10 * sizeof(float));
// kind (1 byte, padded to 4), dt_s, the nested structs, ground_pd_ref_m.
static_assert(sizeof(ctrl::FlightControllerParams) ==
              sizeof(float) + sizeof(float) + sizeof(ctrl::ControlModel) + sizeof(ctrl::MadgwickImu::Params) +
                  sizeof(ctrl::VerticalEstimator::Params) + sizeof(ctrl::VelocityGains) + sizeof(ctrl::Bnc::Params) +
                  sizeof(ctrl::Ndi::Params) + sizeof(ctrl::Indi::Params) + sizeof(float));

const char* KindEnumerator(ctrl::ControllerKind k) {
  switch (k) {
    case ctrl::ControllerKind::kBnc: return "kBnc";
    case ctrl::ControllerKind::kNdi: return "kNdi";
    case ctrl::ControllerKind::kIndi: return "kIndi";
  }
  return "kIndi";
}

// A float literal that reads back as exactly v: the shortest %.Ng that
// round-trips, with a '.' or exponent so that the 'f' suffix is legal.
// Non-finite values cannot be written as literals: throws.
std::string FloatLiteral(float v, const std::string& name) {
  if (!std::isfinite(v)) throw std::runtime_error("parameter '" + name + "' is not finite");
  char buf[48];
  for (int digits = 6; digits <= 9; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, static_cast<double>(v));
    if (std::strtof(buf, nullptr) == v) break;
  }
  std::string s = buf;
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s + "f";
}

class Writer {
 public:
  explicit Writer(std::string* out) : out_(out) {}

  void Line(int indent, const std::string& text) { *out_ += std::string(static_cast<std::size_t>(indent) * 2, ' ') + text + "\n"; }
  void Float(int indent, const char* member, float v, const std::string& path) {
    Line(indent, std::string(".") + member + " = " + FloatLiteral(v, path + member) + ",");
  }
  void Vec(int indent, const char* member, const ctrl::Vec3f& v, const std::string& path) {
    const std::string p = path + member + ".";
    Line(indent, std::string(".") + member + " = {.x = " + FloatLiteral(v.x, p + "x") + ", .y = " +
                     FloatLiteral(v.y, p + "y") + ", .z = " + FloatLiteral(v.z, p + "z") + "},");
  }
  void Mat(int indent, const char* member, const ctrl::Mat3f& m, const std::string& path) {
    Line(indent, std::string(".") + member + " = {.m = {");
    for (int r = 0; r < 3; ++r) {
      std::string row = "{";
      for (int c = 0; c < 3; ++c) {
        const std::string p = path + member + "[" + std::to_string(r) + "][" + std::to_string(c) + "]";
        row += FloatLiteral(m.m[r][c], p) + (c < 2 ? ", " : "");
      }
      Line(indent + 2, row + "},");
    }
    Line(indent, "}},");
  }
  void Open(int indent, const char* member) { Line(indent, std::string(".") + member + " = {"); }
  void Close(int indent) { Line(indent, "},"); }

 private:
  std::string* out_;
};

// One function per struct, members in declaration order (the designated
// initialiser requires that order).
void EmitModel(Writer& w, int i, const ctrl::ControlModel& m) {
  const std::string p = "model.";
  w.Open(i, "model");
  w.Float(i + 1, "mass_kg", m.mass_kg, p);
  w.Float(i + 1, "g0_mps2", m.g0_mps2, p);
  w.Mat(i + 1, "inertia_kgm2", m.inertia_kgm2, p);
  w.Mat(i + 1, "inertia_inv", m.inertia_inv, p);
  w.Float(i + 1, "k_thrust", m.k_thrust, p);
  w.Float(i + 1, "k_torque", m.k_torque, p);
  w.Float(i + 1, "air_density_kgpm3", m.air_density_kgpm3, p);
  w.Float(i + 1, "prop_radius_m", m.prop_radius_m, p);
  w.Float(i + 1, "prop_arm_y_m", m.prop_arm_y_m, p);
  w.Float(i + 1, "battery_v", m.battery_v, p);
  w.Float(i + 1, "motor_resistance_ohm", m.motor_resistance_ohm, p);
  w.Float(i + 1, "motor_ke_vspr", m.motor_ke_vspr, p);
  w.Float(i + 1, "motor_kt_nmpa", m.motor_kt_nmpa, p);
  w.Float(i + 1, "motor_damping_nmspr", m.motor_damping_nmspr, p);
  w.Float(i + 1, "omega_max_radps", m.omega_max_radps, p);
  w.Float(i + 1, "elevon_max_rad", m.elevon_max_rad, p);
  w.Float(i + 1, "bnc_cx_m2", m.bnc_cx_m2, p);
  w.Float(i + 1, "bnc_cy_m2", m.bnc_cy_m2, p);
  w.Vec(i + 1, "g_diag", m.g_diag, p);
  w.Float(i + 1, "slip_min_mps", m.slip_min_mps, p);
  w.Float(i + 1, "thrust_max_fraction", m.thrust_max_fraction, p);
  w.Close(i);
}

// The gain blocks of FlightControllerParams, in declaration order, each
// written by a walk of the gains file's field table (GainFields(), members
// in declaration order within a block), so that a gain is named once.
// vertical.g0_mps2 and vertical.dt_s are not in the gains file (the
// vehicle's g0 and the top-level dt_s, as Configure() sets them).
void EmitGainBlock(Writer& w, int i, const char* block, const ctrl::FlightControllerParams& fp) {
  // The table's accessors address a GainPreset, whose blocks are those of
  // FlightControllerParams.
  ctrl::GainPreset g;
  g.madgwick = fp.madgwick;
  g.vertical = fp.vertical;
  g.velocity = fp.velocity;
  g.bnc = fp.bnc;
  g.ndi = fp.ndi;
  g.indi = fp.indi;
  const std::string path = std::string(block) + ".";
  w.Open(i, block);
  for (const ctrl::GainField& f : ctrl::GainFields()) {
    if (std::strcmp(f.block, block) != 0) continue;
    if (f.type == ctrl::GainType::kScalar) w.Float(i + 1, f.member, *f.scalar(g), path);
    else if (f.type == ctrl::GainType::kDiagonal) w.Vec(i + 1, f.member, *f.diagonal(g), path);
  }
  if (std::strcmp(block, "vertical") == 0) {
    w.Float(i + 1, "g0_mps2", fp.vertical.g0_mps2, path);
    w.Float(i + 1, "dt_s", fp.vertical.dt_s, path);
  }
  w.Close(i);
}

void EmitParams(Writer& w, const ctrl::FlightControllerParams& fp) {
  const int i = 1;
  w.Line(i, std::string(".kind = ::xvert::ctrl::ControllerKind::") + KindEnumerator(fp.kind) + ",");
  w.Float(i, "dt_s", fp.dt_s, "");
  EmitModel(w, i, fp.model);
  for (const char* block : {"madgwick", "vertical", "velocity", "bnc", "ndi", "indi"}) EmitGainBlock(w, i, block, fp);
  w.Float(i, "ground_pd_ref_m", fp.ground_pd_ref_m, "");
}

// Paths in the header comment relative to the source tree when inside it.
std::string Display(const std::string& path, const std::string& root) {
  if (path.compare(0, root.size() + 1, root + "/") == 0) return path.substr(root.size() + 1);
  return path;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Write the flight-controller parameters as a constexpr C++ header for the Nano 33 IoT firmware"};
  const std::string root = XVERT_SOURCE_DIR;
  sim::ExperimentConfig cfg = sim::DefaultExperimentConfig(root);
  cfg.gains_path = root + "/config/gains/hitl.yaml";
  std::string controller = "INDI";
  std::string out_path = "-";
  app.add_option("--vehicle", cfg.vehicle_path, "vehicle and sensor parameters (Appendix A)");
  app.add_option("--fc-vehicle", cfg.fc_vehicle_path,
                 "the vehicle as the flight controller knows it, the source of the header's model (default: --vehicle)");
  app.add_option("--gains", cfg.gains_path, "gain preset (config/gains/*.yaml; default hitl)");
  app.add_option("--maneuver", cfg.maneuver_path, "maneuver file (read and checked with the others; not in the header)");
  app.add_option("--controller", controller, "BNC, NDI or INDI");
  app.add_option("--out", out_path, "header to write ('-': standard output)");
  CLI11_PARSE(app, argc, argv);

  ctrl::ControllerKind kind;
  if (!ctrl::ParseControllerKind(controller.c_str(), &kind)) {
    std::fprintf(stderr, "xvert_gen_fc_params: --controller: unknown controller '%s' (BNC, NDI, INDI)\n",
                 controller.c_str());
    return 2;
  }

  std::string text;
  try {
    const sim::LoadedExperiment e = sim::LoadExperiment(cfg);
    ctrl::FlightControllerParams p = sim::MakeFlightControllerParams(e, kind);
    // Write what Configure() would hold (inertia inverse, the vertical
    // estimator's dt_s and g0 taken from the top level), after checking that
    // Configure() accepts it.
    ctrl::FlightController fc;
    if (const char* bad = fc.Configure(p)) {
      std::fprintf(stderr, "xvert_gen_fc_params: %s: Configure() rejects parameter '%s'\n", cfg.gains_path.c_str(), bad);
      return 2;
    }
    p = fc.params();

    char trim_line[160];
    std::snprintf(trim_line, sizeof trim_line, "// Hover trim: Omega_0 %.3f rad/s, tau_t0 %.4f, Omega_max %.3f rad/s.",
                  e.fc_trim.omega0_radps, e.fc_trim.tau_t0, e.fc_trim.omega_max_radps);
    Writer w(&text);
    w.Line(0, "// xvert_fc_params.hpp: the flight-controller parameters of the Nano 33 IoT firmware.");
    w.Line(0, "//");
    w.Line(0, "// GENERATED by xvert_gen_fc_params (controllers/emulator/gen_fc_params.cpp): do not edit.");
    w.Line(0, "// Regenerate with controllers/arduino/prepare_sketch.sh, or:");
    w.Line(0, "//   xvert_gen_fc_params --controller " + std::string(ctrl::ToString(kind)) + " --gains " +
                  Display(cfg.gains_path, root) + " --vehicle " + Display(cfg.vehicle_path, root) +
                  (e.fc_matches_plant ? "" : " --fc-vehicle " + Display(cfg.fc_vehicle_path, root)) + " --out FILE");
    w.Line(0, "// Gain preset '" + e.gains.name + "', controller " + ctrl::ToString(kind) + ", config hash " +
                  e.config_hash + (e.fc_matches_plant ? " (vehicle, gains, maneuver files)." : " (vehicle, gains, maneuver, FC vehicle files)."));
    w.Line(0, trim_line);
    w.Line(0, "// Values are bit-identical to what the host's MakeFlightControllerParams() and");
    w.Line(0, "// FlightController::Configure() hold (shortest round-trip float literals).");
    w.Line(0, "// Needs C++20 designated initialisers (-std=gnu++20; README.md beside the sketch).");
    w.Line(0, "#pragma once");
    w.Line(0, "");
    w.Line(0, "#include \"xvert/ctrl/flight_controller.hpp\"");
    w.Line(0, "");
    w.Line(0, "namespace xvert::fc_params {");
    w.Line(0, "");
    w.Line(0, "inline constexpr char kGainPreset[] = \"" + e.gains.name + "\";");
    w.Line(0, "inline constexpr char kController[] = \"" + std::string(ctrl::ToString(kind)) + "\";");
    w.Line(0, "inline constexpr char kConfigHash[] = \"" + e.config_hash + "\";");
    w.Line(0, "");
    w.Line(0, "inline constexpr ::xvert::ctrl::FlightControllerParams kFlightControllerParams = {");
    EmitParams(w, p);
    w.Line(0, "};");
    w.Line(0, "");
    w.Line(0, "}  // namespace xvert::fc_params");
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "xvert_gen_fc_params: %s\n", ex.what());
    return 2;
  }

  if (out_path == "-") {
    std::fputs(text.c_str(), stdout);
    return 0;
  }
  std::FILE* f = std::fopen(out_path.c_str(), "w");
  if (f == nullptr) {
    std::fprintf(stderr, "xvert_gen_fc_params: --out '%s': cannot open for writing\n", out_path.c_str());
    return 2;
  }
  const bool ok = std::fputs(text.c_str(), f) >= 0;
  if (std::fclose(f) != 0 || !ok) {
    std::fprintf(stderr, "xvert_gen_fc_params: --out '%s': write failed\n", out_path.c_str());
    return 2;
  }
  std::fprintf(stderr, "xvert_gen_fc_params: wrote %s (%s, preset '%s')\n", out_path.c_str(), ctrl::ToString(kind),
               cfg.gains_path.c_str());
  return 0;
}
