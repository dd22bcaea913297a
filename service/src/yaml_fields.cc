#include "yaml_fields.h"

#include <stdexcept>
#include <utility>

namespace deformd::service::yaml_fields {

void Refuse(const std::string& field, const std::string& what) {
  throw std::runtime_error(field + ": " + what);
}

std::string Join(const std::set<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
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

std::string Section::Field(const std::string& key) const {
  return name_.empty() ? key : name_ + "." + key;
}

bool Section::Has(const std::string& key) const { return static_cast<bool>(node_[key]); }

YAML::Node Section::Get(const std::string& key) const {
  if (!node_[key]) Refuse(Field(key), "missing");
  return node_[key];
}

std::string Section::String(const std::string& key) const {
  const YAML::Node n = Get(key);
  if (!n.IsScalar() || n.Scalar().empty()) Refuse(Field(key), "must be a non-empty string");
  return n.Scalar();
}

double Section::Number(const std::string& key) const {
  const YAML::Node n = Get(key);
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    Refuse(Field(key), "must be a number");
  }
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

}  // namespace deformd::service::yaml_fields
