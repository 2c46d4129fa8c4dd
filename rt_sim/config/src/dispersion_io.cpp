#include "xvert/sim/dispersion_io.hpp"

#include <Eigen/Dense>

namespace xvert::sim {

namespace {

using yaml::Field;
using yaml::Num;
using yaml::Value;

const char* const kForms =
    "one distribution: normal: SIGMA | uniform: HALF_WIDTH | scale_normal: SIGMA | scale_uniform: [LOW, HIGH]";

// The inertia entries that may be dispersed together: every corner of their
// ranges must still be a rigid body's inertia.
void CheckInertiaCorners(const DispersionSet& set, const VehicleParams& v, const SensorParams& s,
                         const std::vector<Value>& where) {
  std::vector<std::size_t> items;
  for (std::size_t j = 0; j < set.items.size(); ++j) {
    const std::string name = DispersedParameters()[static_cast<std::size_t>(set.items[j].parameter)].name;
    if (name.rfind("geometry.inertia_kgm2.", 0) == 0) items.push_back(j);
  }
  const std::size_t corners = std::size_t{1} << items.size();
  for (std::size_t c = 0; c < corners; ++c) {
    VehicleParams p = v;
    SensorParams q = s;
    for (std::size_t k = 0; k < items.size(); ++k) {
      const Dispersion& d = set.items[items[k]];
      const DispersedParameter& par = DispersedParameters()[static_cast<std::size_t>(d.parameter)];
      double lo = 0.0, hi = 0.0;
      WindParams w;
      DispersionRange(d, par.get(v, s, w), &lo, &hi);
      par.set(&p, &q, &w, (c >> k) & 1 ? hi : lo);
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(p.inertia_kgm2, Eigen::EigenvaluesOnly);
    const Eigen::Vector3d m = eig.eigenvalues();
    if (!(m(0) > 0.0) || m(0) + m(1) < m(2) * (1.0 - 1e-9)) {
      where[items.front()].Fail("with the other inertia dispersions this reaches principal moments " + Num(m(0)) +
                                ", " + Num(m(1)) + ", " + Num(m(2)) +
                                ", not a rigid body's (positive, I1 + I2 >= I3)");
    }
  }
}

}  // namespace

DispersionSet LoadDispersions(const std::string& path, const VehicleParams& vehicle, const SensorParams& sensors,
                             const WindParams& wind) {
  DispersionSet set;
  set.source = path;
  YAML::Node root;
  try {
    root = yaml::LoadDocument(path);
  } catch (const ConfigError& e) {
    // A file of comments only: say what it lacks.
    if (e.line() == 0 && e.key().empty() && std::string(e.what()).ends_with("file is empty"))
      throw ConfigError(path, 1, "parameters", "missing key 'parameters': the file is empty, nothing to disperse");
    throw;
  }
  if (root.IsNull())
    throw ConfigError(path, 1, "parameters", "missing key 'parameters': the file is empty, nothing to disperse");
  std::vector<Value> where;  // each item's entry, to blame later
  try {
    const Value top(path, root, "", yaml::LineOf(root));
    top.Fields({
        {"sampling",
         [&](const Value& v) {
           const std::string s = v.String();
           v.Require(s == "latin_hypercube", "unknown sampling (the one implemented: latin_hypercube)");
         }},
        {"parameters",
         [&](const Value& v) {
           std::vector<Field> fields;
           for (std::size_t i = 0; i < DispersedParameters().size(); ++i) {
             const DispersedParameter& p = DispersedParameters()[i];
             fields.push_back({p.name, [&, i](const Value& entry) {
                                 Dispersion d;
                                 d.parameter = static_cast<int>(i);
                                 const double nominal = p.get(vehicle, sensors, wind);
                                 auto check = [&](const Value& at) {
                                   const std::string why = CheckPhysical(d, nominal);
                                   if (!why.empty()) at.Fail(std::string(ToString(d.kind)) + " " + why);
                                 };
                                 const std::size_t n = entry.SomeFields({
                                     {"normal",
                                      [&](const Value& x) {
                                        d.kind = DistributionKind::kNormal;
                                        d.a = yaml::NonNegative(x);
                                        check(x);
                                      }},
                                     {"uniform",
                                      [&](const Value& x) {
                                        d.kind = DistributionKind::kUniform;
                                        d.a = yaml::NonNegative(x);
                                        check(x);
                                      }},
                                     {"scale_normal",
                                      [&](const Value& x) {
                                        d.kind = DistributionKind::kScaleNormal;
                                        d.a = yaml::NonNegative(x);
                                        check(x);
                                      }},
                                     {"scale_uniform",
                                      [&](const Value& x) {
                                        d.kind = DistributionKind::kScaleUniform;
                                        x.ExpectList(2, "a list [LOW, HIGH]");
                                        d.a = x.Item(0).Number();
                                        d.b = x.Item(1).Number();
                                        x.Require(d.a <= d.b, "LOW must be <= HIGH");
                                        check(x);
                                      }},
                                 });
                                 entry.Require(n == 1, std::string("expected ") + kForms);
                                 set.items.push_back(d);
                                 where.push_back(entry);
                               }});
           }
           const std::size_t n = v.SomeFields(fields);
           v.Require(n > 0, "no parameter to disperse");
         }},
    });
    CheckInertiaCorners(set, vehicle, sensors, where);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, e.mark.is_null() ? 0 : e.mark.line + 1, "", std::string("YAML error: ") + e.what());
  }
  return set;
}

}  // namespace xvert::sim
