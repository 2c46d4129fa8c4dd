// Strict YAML reading, the engine under every configuration file of the rig
// (config/xvert.yaml, config/gains/*.yaml, config/maneuver_*.yaml,
// config/rig.yaml). The schemas live next to the parts they configure; this
// library knows no schema.
//
// Strict, because a silently defaulted or misspelt parameter produces a run
// that looks valid and is not: every key is required, unknown and duplicate
// keys are rejected, each value must have the expected YAML type (a quoted
// "0.22" is a string, not a number), and each number must lie in the range
// its reader asks for. Any violation throws ConfigError.
//
// Not real-time: these functions allocate and read files. Call them before a
// loop starts, never from its step.
#pragma once

#include <array>
#include <cstddef>
#include <functional>
#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace xvert::yaml {

// One-line description of what is wrong and where, in the form
//
//   <file>[:<line>]: key '<dotted.path[i]>' = '<value>': <reason>
//   <file>[:<line>]: missing key '<dotted.path>'
//   <file>[:<line>]: unknown key '<dotted.path>' (did you mean '<key>'?)
//   <file>: cannot open file
//
// so that an operator can go straight to the offending line. line() is
// 1-based, 0 when the YAML parser gives no position.
class ConfigError : public std::runtime_error {
 public:
  // A problem with the value of key (the value text is quoted when given).
  ConfigError(const std::string& file, int line, const std::string& key,
              const std::optional<std::string>& value, const std::string& reason);
  // A problem that is not about one value (cannot open, malformed YAML,
  // missing or unknown key): message is used as it is after "<file>:<line>: ".
  ConfigError(const std::string& file, int line, const std::string& key, const std::string& message);

  const std::string& file() const noexcept { return file_; }
  int line() const noexcept { return line_; }
  // Dotted key path, e.g. "propulsion.ct[1]"; empty for file-level errors.
  const std::string& key() const noexcept { return key_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
};

class Value;

// One required key of a map and how to read its value.
struct Field {
  const char* key;
  std::function<void(const Value&)> read;
};

// A YAML node together with the file it came from, its dotted key path and
// the line to blame, so that every check can say exactly what and where.
class Value {
 public:
  Value(const std::string& file, YAML::Node node, std::string path, int line)
      : file_(&file), node_(std::move(node)), path_(std::move(path)), line_(line) {}

  const std::string& file() const { return *file_; }
  const std::string& path() const { return path_; }
  const YAML::Node& node() const { return node_; }
  int line() const { return line_; }

  // Blames this value; the value text is quoted when it is a scalar.
  [[noreturn]] void Fail(const std::string& reason) const;
  void Require(bool ok, const std::string& reason) const {
    if (!ok) Fail(reason);
  }

  // A finite number.
  double Number() const;
  // A number that fits in a float (the flight code is float; a double that
  // does not fit is an error, not an infinity).
  float Float() const;
  int Integer() const;
  // Only the YAML 1.2 spellings: yaml-cpp would also take y/n/on/off, which
  // are too easy to write by accident.
  bool Boolean() const;
  std::string String() const;

  // Checks that this is a list of n items of the kind `what` names.
  void ExpectList(std::size_t n, const std::string& what) const;
  Value Item(std::size_t i) const;
  std::array<double, 3> Array3() const;
  // A 3x3 matrix written as a list of 3 rows, row-major.
  std::array<std::array<double, 3>, 3> Matrix3() const;

  // Reads a map whose keys are exactly `fields`, in the order of `fields`
  // (not of the file), so that a reader may check its value against fields
  // read before it. Unknown and duplicate keys are reported before missing
  // ones: a misspelt key then reads "unknown key 'mas_kg' (did you mean
  // 'mass_kg'?)" rather than "missing key 'mass_kg'".
  void Fields(std::initializer_list<Field> fields) const { Fields(fields.begin(), fields.end()); }
  void Fields(const std::vector<Field>& fields) const { Fields(fields.data(), fields.data() + fields.size()); }
  // Reads a map whose keys are some of `fields` (none required; unknown and
  // duplicate keys rejected as by Fields()), in the order of the file, and
  // returns how many were present: for files that list a choice, such as
  // the dispersed parameters of a Monte Carlo campaign.
  std::size_t SomeFields(const std::vector<Field>& fields) const {
    return Fields(fields.data(), fields.data() + fields.size(), false);
  }

 private:
  void Fields(const Field* begin, const Field* end) const { (void)Fields(begin, end, true); }
  std::size_t Fields(const Field* begin, const Field* end, bool all_required) const;
  std::string Join(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  // Numbers and booleans must be written plainly: a quoted "0.22" is a
  // string in YAML, and taking it as a number would hide a typing mistake.
  void ExpectPlainScalar(const char* what) const;

  const std::string* file_;
  YAML::Node node_;
  std::string path_;
  int line_;
};

// The 1-based line of a node, 0 when unknown.
int LineOf(const YAML::Node& n);

// A number in a reason such as "must be in (0, 628.319)": six significant
// digits are enough to act on and keep the message short.
std::string Num(double x);

double Positive(const Value& v);
double NonNegative(const Value& v);
// lo < x < hi, with either end closed on request; the reason prints the
// interval in the usual notation.
double InInterval(const Value& v, double lo, bool lo_closed, double hi, bool hi_closed);
std::string NonEmptyString(const Value& v);

// Reads the single YAML document of a file ("cannot open", "malformed" and
// "more than one document" told apart).
YAML::Node LoadDocument(const std::string& path);

// Parses `path`, hands the root to `read` and turns any YAML exception that
// escapes the checks (there should be none) into a ConfigError.
template <typename Read>
void ReadFile(const std::string& path, Read&& read) {
  const YAML::Node root = LoadDocument(path);
  try {
    read(Value(path, root, "", LineOf(root)));
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, e.mark.is_null() ? 0 : e.mark.line + 1, "", std::string("YAML error: ") + e.what());
  }
}

// For checks made after a section was read (e.g. a portable Validate()
// that names the offending field, which is also its key): throws a
// ConfigError blaming section[field], unless field is nullptr.
void CheckValidate(const std::string& file, const YAML::Node& section, const std::string& section_path,
                   const char* field, const char* who);

// FNV-1a 64-bit hash of the bytes of the files, concatenated in the given
// order, as 16 lower-case hex digits: recorded with each run so that results
// can be traced back to the exact configuration. Throws ConfigError when a
// file cannot be read.
std::string ConfigHash(const std::vector<std::string>& paths);

}  // namespace xvert::yaml
