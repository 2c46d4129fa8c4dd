#include "xvert/yaml/strict_yaml.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>

namespace xvert::yaml {

namespace {

// Keeps an error message on one line (a YAML value or key may hold a
// newline or a tab) and the quoted value short.
std::string OneLine(const std::string& s, std::size_t max_len = std::string::npos) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      out += '?';
    } else {
      out += c;
    }
  }
  if (out.size() > max_len) out = out.substr(0, max_len) + "...";
  return out;
}

// (Appended piecewise: GCC 12 warns, wrongly, on "literal" + std::string&&
// here; -Wrestrict, PR 105329.)
std::string Prefix(const std::string& file, int line) {
  std::string out = OneLine(file);
  if (line > 0) {
    out += ':';
    out += std::to_string(line);
  }
  out += ": ";
  return out;
}

std::string FormatValueError(const std::string& file, int line, const std::string& key,
                             const std::optional<std::string>& value, const std::string& reason) {
  std::string msg = Prefix(file, line);
  msg += key.empty() ? std::string("top level") : "key '" + OneLine(key) + "'";
  if (value) msg += " = '" + OneLine(*value, 60) + "'";
  msg += ": " + OneLine(reason);
  return msg;
}

const char* Describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null: return "no value";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a map";
    case YAML::NodeType::Scalar: return n.Tag() == "!" ? "a quoted string" : "a scalar";
    case YAML::NodeType::Undefined: break;
  }
  return "nothing";
}

// Edit distance, for the "did you mean" hint on unknown keys.
std::size_t Levenshtein(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace

ConfigError::ConfigError(const std::string& file, int line, const std::string& key,
                         const std::optional<std::string>& value, const std::string& reason)
    : std::runtime_error(FormatValueError(file, line, key, value, reason)), file_(file), line_(line), key_(key) {}

ConfigError::ConfigError(const std::string& file, int line, const std::string& key, const std::string& message)
    : std::runtime_error(Prefix(file, line) + OneLine(message)), file_(file), line_(line), key_(key) {}

int LineOf(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.is_null() ? 0 : m.line + 1;
}

std::string Num(double x) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), x, std::chars_format::general, 6);
  return std::string(buf.data(), r.ptr);
}

void Value::Fail(const std::string& reason) const {
  std::optional<std::string> text;
  if (node_.IsScalar()) text = node_.Scalar();
  throw ConfigError(*file_, line_, path_, text, reason);
}

double Value::Number() const {
  ExpectPlainScalar("a number");
  double x = 0.0;
  if (!YAML::convert<double>::decode(node_, x)) Fail("expected a number");
  Require(std::isfinite(x), "must be finite");
  return x;
}

float Value::Float() const {
  const double x = Number();
  Require(std::abs(x) <= static_cast<double>(std::numeric_limits<float>::max()), "does not fit in a float");
  return static_cast<float>(x);
}

int Value::Integer() const {
  ExpectPlainScalar("an integer");
  int i = 0;
  if (!YAML::convert<int>::decode(node_, i)) Fail("expected an integer");
  return i;
}

bool Value::Boolean() const {
  ExpectPlainScalar("true or false");
  const std::string& s = node_.Scalar();
  if (s == "true") return true;
  if (s == "false") return false;
  Fail("expected true or false");
}

std::string Value::String() const {
  if (!node_.IsScalar()) Fail(std::string("expected a string, got ") + Describe(node_));
  return node_.Scalar();
}

void Value::ExpectList(std::size_t n, const std::string& what) const {
  if (!node_.IsSequence()) Fail("expected " + what + ", got " + Describe(node_));
  if (node_.size() != n) Fail("expected " + what + ", got " + std::to_string(node_.size()) + " item(s)");
}

Value Value::Item(std::size_t i) const {
  const YAML::Node item = node_[i];
  const int line = LineOf(item);
  return Value(*file_, item, path_ + "[" + std::to_string(i) + "]", line > 0 ? line : line_);
}

std::array<double, 3> Value::Array3() const {
  ExpectList(3, "a list of 3 numbers");
  return {Item(0).Number(), Item(1).Number(), Item(2).Number()};
}

std::array<std::array<double, 3>, 3> Value::Matrix3() const {
  ExpectList(3, "a list of 3 rows");
  std::array<std::array<double, 3>, 3> m{};
  for (std::size_t r = 0; r < 3; ++r) {
    const Value row = Item(r);
    row.ExpectList(3, "a row of 3 numbers");
    for (std::size_t c = 0; c < 3; ++c) m[r][c] = row.Item(c).Number();
  }
  return m;
}

std::size_t Value::Fields(const Field* begin, const Field* end, bool all_required) const {
  if (!node_.IsMap()) Fail(std::string("expected a map, got ") + Describe(node_));

  struct Entry {
    std::string key;
    YAML::Node key_node;
    YAML::Node value;
  };
  std::vector<Entry> entries;
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const YAML::Node k = it->first;
    if (!k.IsScalar()) {
      throw ConfigError(*file_, LineOf(k), path_, std::nullopt, "keys must be plain names");
    }
    entries.push_back({k.Scalar(), k, it->second});
  }
  auto is_field = [&](const std::string& k) {
    return std::any_of(begin, end, [&](const Field& f) { return k == f.key; });
  };
  auto present = [&](const std::string& k) {
    return std::any_of(entries.begin(), entries.end(), [&](const Entry& e) { return e.key == k; });
  };
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const Entry& e = entries[i];
    for (std::size_t j = 0; j < i; ++j) {
      if (entries[j].key == e.key) {
        throw ConfigError(*file_, LineOf(e.key_node), Join(e.key),
                          "duplicate key '" + OneLine(Join(e.key)) + "' (first on line " +
                              std::to_string(LineOf(entries[j].key_node)) + ")");
      }
    }
    if (!is_field(e.key)) {
      std::string hint;
      std::size_t best = 3;  // suggest only near misses
      for (const Field* f = begin; f != end; ++f) {
        const std::size_t d = Levenshtein(e.key, f->key);
        if (d < best && !present(f->key)) {
          best = d;
          hint = std::string(" (did you mean '") + f->key + "'?)";
        }
      }
      throw ConfigError(*file_, LineOf(e.key_node), Join(e.key),
                        "unknown key '" + OneLine(Join(e.key)) + "'" + hint);
    }
  }
  if (!all_required) {
    for (const Entry& e : entries) {
      const Field* f = std::find_if(begin, end, [&](const Field& x) { return e.key == x.key; });
      f->read(Value(*file_, e.value, Join(e.key), LineOf(e.key_node)));
    }
    return entries.size();
  }
  for (const Field* f = begin; f != end; ++f) {
    const auto it = std::find_if(entries.begin(), entries.end(), [&](const Entry& e) { return e.key == f->key; });
    if (it == entries.end()) {
      throw ConfigError(*file_, line_, Join(f->key), "missing key '" + Join(f->key) + "'");
    }
    f->read(Value(*file_, it->value, Join(f->key), LineOf(it->key_node)));
  }
  return entries.size();
}

void Value::ExpectPlainScalar(const char* what) const {
  if (!node_.IsScalar()) Fail(std::string("expected ") + what + ", got " + Describe(node_));
  const std::string& tag = node_.Tag();
  if (tag != "?" && tag != "tag:yaml.org,2002:float" && tag != "tag:yaml.org,2002:int" &&
      tag != "tag:yaml.org,2002:bool") {
    Fail(std::string("expected ") + what + ", got " + (tag == "!" ? "a quoted string" : "a value tagged " + tag));
  }
}

double Positive(const Value& v) {
  const double x = v.Number();
  v.Require(x > 0.0, "must be > 0");
  return x;
}

double NonNegative(const Value& v) {
  const double x = v.Number();
  v.Require(x >= 0.0, "must be >= 0");
  return x;
}

double InInterval(const Value& v, double lo, bool lo_closed, double hi, bool hi_closed) {
  const double x = v.Number();
  const bool ok = (lo_closed ? x >= lo : x > lo) && (hi_closed ? x <= hi : x < hi);
  v.Require(ok, std::string("must be in ") + (lo_closed ? "[" : "(") + Num(lo) + ", " + Num(hi) +
                    (hi_closed ? "]" : ")"));
  return x;
}

std::string NonEmptyString(const Value& v) {
  std::string s = v.String();
  v.Require(!s.empty(), "must not be empty");
  return s;
}

YAML::Node LoadDocument(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ConfigError(path, 0, "", "cannot open file (a directory)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path, 0, "", "cannot open file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw ConfigError(path, 0, "", "cannot read file");

  std::vector<YAML::Node> docs;
  try {
    docs = YAML::LoadAll(text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path, e.mark.is_null() ? 0 : e.mark.line + 1, "", "malformed YAML: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, 0, "", std::string("malformed YAML: ") + e.what());
  }
  if (docs.empty()) throw ConfigError(path, 0, "", "file is empty");
  if (docs.size() > 1) {
    throw ConfigError(path, LineOf(docs[1]), "", "more than one YAML document (one file, one configuration)");
  }
  return docs.front();
}

void CheckValidate(const std::string& file, const YAML::Node& section, const std::string& section_path,
                   const char* field, const char* who) {
  if (field == nullptr) return;
  const std::string key = section_path.empty() ? field : section_path + "." + field;
  const YAML::Node n = section[field];
  std::optional<std::string> text;
  if (n && n.IsScalar()) text = n.Scalar();
  throw ConfigError(file, n ? LineOf(n) : LineOf(section), key, text, std::string("rejected by ") + who);
}

std::string ConfigHash(const std::vector<std::string>& paths) {
  constexpr std::uint64_t kOffsetBasis = 14695981039346656037ULL;
  constexpr std::uint64_t kPrime = 1099511628211ULL;
  std::uint64_t h = kOffsetBasis;
  for (const std::string& path : paths) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) throw ConfigError(path, 0, "", "cannot open file (a directory)");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw ConfigError(path, 0, "", "cannot open file");
    for (std::istreambuf_iterator<char> it(in), end; it != end; ++it) {
      h ^= static_cast<std::uint64_t>(static_cast<unsigned char>(*it));
      h *= kPrime;
    }
    if (in.bad()) throw ConfigError(path, 0, "", "cannot read file");
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out(16, '0');
  for (int i = 15; i >= 0; --i) {
    out[static_cast<std::size_t>(i)] = kHex[h & 0xfU];
    h >>= 4U;
  }
  return out;
}

}  // namespace xvert::yaml
