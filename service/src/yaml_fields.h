// Reading the fields of a YAML mapping with messages that name the field ("geometry.width:
// missing"), shared by the files service/ reads (object files; config.cc and scenario_file.cc
// have their own copies still). Private to service/: yaml-cpp stays out of the public headers.
#pragma once

#include <array>
#include <set>
#include <string>
#include <type_traits>

#include <yaml-cpp/yaml.h>

namespace deformd::service::yaml_fields {

// @throws std::runtime_error "<field>: <what>".
[[noreturn]] void Refuse(const std::string& field, const std::string& what);

// "a, b, c" in the set's order.
std::string Join(const std::set<std::string>& names);

// One YAML mapping and its dotted name in the file ("" for the root), with every key checked
// against the allowed ones on construction. Every reader refuses a value of the wrong kind with
// a message naming the field.
class Section {
 public:
  // @throws std::runtime_error when `node` is not a mapping or holds a key not in `allowed`.
  Section(const YAML::Node& node, std::string name, const std::set<std::string>& allowed);

  const std::string& name() const { return name_; }
  std::string Field(const std::string& key) const;
  bool Has(const std::string& key) const;
  // The value at `key`. @throws std::runtime_error "<field>: missing".
  YAML::Node Get(const std::string& key) const;

  // A non-empty scalar. @throws when missing or not one.
  std::string String(const std::string& key) const;
  // A number (required). @throws when missing or not a number.
  double Number(const std::string& key) const;
  // A number, or `fallback` when absent.
  double Number(const std::string& key, double fallback) const;
  // An integer, or `fallback` when absent. @throws "<field>: must be an integer".
  int Integer(const std::string& key, int fallback) const;
  // A list of exactly N numbers (T = double) or integers (T = int); `shape` names the list in the
  // message, e.g. "[min, max] in m" or "[n1, n2, n3]".
  template <typename T, std::size_t N>
  std::array<T, N> List(const std::string& key, const std::string& shape) const;

 private:
  YAML::Node node_;
  std::string name_;
};

template <typename T, std::size_t N>
std::array<T, N> Section::List(const std::string& key, const std::string& shape) const {
  const YAML::Node n = Get(key);
  if (!n.IsSequence() || n.size() != N) Refuse(Field(key), "must be " + shape);
  std::array<T, N> values{};
  for (std::size_t i = 0; i < N; ++i) {
    try {
      values[i] = n[i].as<T>();
    } catch (const YAML::Exception&) {
      Refuse(Field(key) + "[" + std::to_string(i) + "]",
             std::is_integral_v<T> ? "must be an integer" : "must be a number");
    }
  }
  return values;
}

}  // namespace deformd::service::yaml_fields
