#include "yaml_fields.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace deformd::service::yaml_fields {

void Refuse(const std::string& field, const std::string& what) { throw FieldError(field, what); }

std::string Join(const std::set<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string Shown(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

Section::Section(const YAML::Node& node, std::string name, const std::set<std::string>& allowed)
    : node_(node), name_(std::move(name)) {
  if (!node_.IsMap()) Refuse(name_.empty() ? "file" : name_, "must be a mapping");
  for (const auto& entry : node_) {
    const std::string key = entry.first.as<std::string>();
    if (allowed.count(key) == 0) {
      Refuse(Field(key), "unknown field (expected one of " + Join(allowed) + ")");
    }
  }
}

Section::Section(const YAML::Node& node, std::string name) : node_(node), name_(std::move(name)) {
  if (!node_.IsMap()) Refuse(name_.empty() ? "file" : name_, "must be a mapping");
}

Section Section::Map(const std::string& key) const { return Section(Get(key), Field(key)); }

void Section::Done() const {
  for (const auto& entry : node_) {
    const std::string key = entry.first.as<std::string>();
    if (asked_.count(key) == 0) Refuse(Field(key), "unknown field");
  }
}

std::string Section::Field(const std::string& key) const {
  return name_.empty() ? key : name_ + "." + key;
}

bool Section::Has(const std::string& key) const {
  asked_.insert(key);
  return static_cast<bool>(node_[key]);
}

YAML::Node Section::Get(const std::string& key) const {
  if (!Has(key)) Refuse(Field(key), "missing");
  return node_[key];
}

std::string Section::String(const std::string& key) const {
  const YAML::Node n = Get(key);
  if (!n.IsScalar() || n.Scalar().empty()) Refuse(Field(key), "must be a non-empty string");
  return n.Scalar();
}

std::string Section::String(const std::string& key, const std::string& fallback) const {
  return Has(key) ? String(key) : fallback;
}

namespace {

double AsNumber(const YAML::Node& n, const std::string& field) {
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    Refuse(field, "must be a number");
  }
  if (!std::isfinite(v)) Refuse(field, "must be finite, got " + Shown(v));
  return v;
}

}  // namespace

double Section::Number(const std::string& key) const { return AsNumber(Get(key), Field(key)); }

double Section::Positive(const std::string& key, double fallback) const {
  const double v = Has(key) ? Number(key) : fallback;
  if (!(v > 0.0)) Refuse(Field(key), "must be positive, got " + Shown(v));
  return v;
}

std::vector<double> Section::Numbers(const std::string& key, int size) const {
  const YAML::Node n = Get(key);
  if (!n.IsSequence()) Refuse(Field(key), "expected a list of numbers");
  if (size >= 0 && static_cast<int>(n.size()) != size) {
    Refuse(Field(key),
           "expected " + std::to_string(size) + " value(s), got " + std::to_string(n.size()));
  }
  std::vector<double> values(n.size());
  for (std::size_t i = 0; i < n.size(); ++i) {
    values[i] = AsNumber(n[i], Field(key) + "[" + std::to_string(i) + "]");
  }
  return values;
}

double Section::Number(const std::string& key, double fallback) const {
  return Has(key) ? Number(key) : fallback;
}

int Section::Integer(const std::string& key, int fallback) const {
  if (!Has(key)) return fallback;
  try {
    return node_[key].as<int>();
  } catch (const YAML::Exception&) {
    Refuse(Field(key), "must be an integer");
  }
}

double Section::Number(const std::string& key, double fallback, double lo, double hi) const {
  if (!Has(key)) return fallback;
  const double v = Number(key);
  if (v < lo || v > hi) {
    Refuse(Field(key), "must be between " + Shown(lo) + " and " + Shown(hi) + ", got " + Shown(v));
  }
  return v;
}

long long Section::Integer(const std::string& key, long long fallback, long long lo,
                           long long hi) const {
  if (!Has(key)) return fallback;
  const std::string range =
      "must be an integer between " + std::to_string(lo) + " and " + std::to_string(hi);
  long long v = 0;
  try {
    v = node_[key].as<long long>();
  } catch (const YAML::Exception&) {
    Refuse(Field(key), range);
  }
  if (v < lo || v > hi) Refuse(Field(key), range + ", got " + std::to_string(v));
  return v;
}

bool Section::Bool(const std::string& key, bool fallback) const {
  if (!Has(key)) return fallback;
  try {
    return node_[key].as<bool>();
  } catch (const YAML::Exception&) {
    Refuse(Field(key), "must be true or false");
  }
}

std::array<double, 3> Section::Point(const std::string& key) const {
  const std::array<double, 3> p = List<double, 3>(key, "a list of 3 numbers [x, y, z] in m");
  for (std::size_t i = 0; i < 3; ++i) {
    if (!std::isfinite(p[i])) Refuse(Field(key) + "[" + std::to_string(i) + "]", "must be finite");
  }
  return p;
}

}  // namespace deformd::service::yaml_fields
