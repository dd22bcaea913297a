// Reading the fields of a YAML mapping with messages that name the field ("geometry.width:
// missing"), shared by the files service/ reads (object files, the service configuration,
// scenarios). Private to service/: yaml-cpp stays out of the public headers.
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <set>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace deformd::service::yaml_fields {

// A field that is wrong: what() is "<field>: <problem>"; a reader that frames its messages its own
// way (scenario files: "scenario <file>: field '<field>': <problem>") takes the two parts.
class FieldError : public std::runtime_error {
 public:
  FieldError(const std::string& field, const std::string& problem)
      : std::runtime_error(field + ": " + problem), field_(field), problem_(problem) {}
  const std::string& field() const { return field_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string field_;
  std::string problem_;
};

// @throws FieldError "<field>: <what>".
[[noreturn]] void Refuse(const std::string& field, const std::string& what);

// "a, b, c" in the set's order.
std::string Join(const std::set<std::string>& names);

// `v` as a message shows it ("0.01", "-2").
std::string Shown(double v);

// One YAML mapping and its dotted name in the file ("" for the root). Its keys are checked against
// the allowed ones on construction, or, without an allowed set, by Done() against the keys the
// reader asked for. Every reader refuses a value of the wrong kind with a message naming the
// field; all throw FieldError.
class Section {
 public:
  // @throws when `node` is not a mapping or holds a key not in `allowed`.
  Section(const YAML::Node& node, std::string name, const std::set<std::string>& allowed);
  // Keys checked by Done(). @throws when `node` is not a mapping.
  Section(const YAML::Node& node, std::string name);

  const std::string& name() const { return name_; }
  std::string Field(const std::string& key) const;
  bool Has(const std::string& key) const;
  // The value at `key`. @throws "<field>: missing".
  YAML::Node Get(const std::string& key) const;
  // The mapping at `key`, its keys checked by its Done(). @throws when missing or not a mapping.
  Section Map(const std::string& key) const;
  // Refuses every key no reader asked for: a misspelt field must not be silently ignored.
  // @throws "<field>: unknown field".
  void Done() const;

  // A non-empty scalar. @throws when missing or not one.
  std::string String(const std::string& key) const;
  // A non-empty scalar, or `fallback` when absent.
  std::string String(const std::string& key, const std::string& fallback) const;
  // A finite number (required). @throws when missing, not a number or not finite.
  double Number(const std::string& key) const;
  // A number, or `fallback` when absent.
  double Number(const std::string& key, double fallback) const;
  // A finite number in [lo, hi], or `fallback` when absent.
  // @throws "<field>: must be between <lo> and <hi>, got <v>" (or "must be a number").
  double Number(const std::string& key, double fallback, double lo, double hi) const;
  // An integer, or `fallback` when absent. @throws "<field>: must be an integer".
  int Integer(const std::string& key, int fallback) const;
  // An integer in [lo, hi], or `fallback` when absent.
  // @throws "<field>: must be an integer between <lo> and <hi>[, got <v>]".
  long long Integer(const std::string& key, long long fallback, long long lo, long long hi) const;
  // true or false, or `fallback` when absent. @throws "<field>: must be true or false".
  bool Bool(const std::string& key, bool fallback) const;
  // A number > 0; `fallback` when absent, which must be > 0 too (give 0 for a required field).
  // @throws "<field>: must be positive, got <v>".
  double Positive(const std::string& key, double fallback) const;
  // A list of finite numbers, of `size` of them unless size < 0.
  // @throws "<field>: expected <size> value(s), got <n>", "<field>[i]: must be a number".
  std::vector<double> Numbers(const std::string& key, int size) const;
  // A point [x, y, z] of finite numbers, in m (required).
  // @throws "<field>: must be a list of 3 numbers [x, y, z] in m", "<field>[i]: must be finite".
  std::array<double, 3> Point(const std::string& key) const;
  // A list of exactly N numbers (T = double) or integers (T = int); `shape` names the list in the
  // message, e.g. "[min, max] in m" or "[n1, n2, n3]".
  template <typename T, std::size_t N>
  std::array<T, N> List(const std::string& key, const std::string& shape) const;

 private:
  YAML::Node node_;
  std::string name_;
  // Keys asked for, when Done() checks them (no allowed set given).
  mutable std::set<std::string> asked_;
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
