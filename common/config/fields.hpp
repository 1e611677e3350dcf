#pragma once
// One list of fields per configuration struct serves every use of it: reading the scenario's YAML section,
// validating ranges, writing it into the report, and applying command-line overrides. A struct exposes
//
//   template <class Self, class V> static void fields(Self& self, V& v) {
//     v.number("v_max", self.v_max, "m/s", 0.1, 20.0);
//     v.choice("mode", self.mode, {"priority", "plain"});
//   }
//
// so that a field, its unit and its bounds are written exactly once.

#include <cmath>
#include <initializer_list>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace swarm::config {

// A configuration value that is out of range or otherwise invalid. `key` is the dotted path
// ("planner.v_max"), `reason` says why.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string key, std::string reason)
      : std::runtime_error(key + ": " + reason), key_(std::move(key)), reason_(std::move(reason)) {}
  const std::string& key() const { return key_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string key_;
  std::string reason_;
};

// Checks every field against its declared bounds; throws ConfigError naming the first bad one.
class RangeValidator {
 public:
  explicit RangeValidator(std::string prefix) : prefix_(std::move(prefix)) {}

  void number(const char* name, const double& value, const char* unit, double min, double max) {
    if (!std::isfinite(value)) fail(name, "must be a finite number");
    if (value < min || value > max) {
      std::ostringstream os;
      os << value << " " << unit << " is outside [" << min << ", " << max << "]";
      fail(name, os.str());
    }
  }
  void integer(const char* name, const int& value, const char* unit, int min, int max) {
    if (value < min || value > max) {
      std::ostringstream os;
      os << value << " " << unit << " is outside [" << min << ", " << max << "]";
      fail(name, os.str());
    }
  }
  void flag(const char*, const bool&) {}
  void choice(const char* name, const std::string& value, std::initializer_list<const char*> choices) {
    for (const char* c : choices) {
      if (value == c) return;
    }
    std::string list;
    for (const char* c : choices) list += (list.empty() ? "" : ", ") + std::string(c);
    fail(name, "'" + value + "' is not one of: " + list);
  }
  template <class Sub>
  void section(const char* name, const Sub& sub) {
    RangeValidator inner(prefix_ + "." + name);
    Sub::fields(sub, inner);
  }

 private:
  [[noreturn]] void fail(const char* name, const std::string& reason) const {
    throw ConfigError(prefix_ + "." + name, reason);
  }
  std::string prefix_;
};

// Applies the field ranges of a struct; `prefix` names the section in messages ("planner").
template <class Params>
void validateRanges(const Params& params, const std::string& prefix) {
  RangeValidator v(prefix);
  Params::fields(params, v);
}

// Lists the dotted names of every field (for help texts and unknown-key suggestions).
class NameCollector {
 public:
  explicit NameCollector(std::string prefix) : prefix_(std::move(prefix)) {}
  void number(const char* name, const double&, const char*, double, double) { add(name); }
  void integer(const char* name, const int&, const char*, int, int) { add(name); }
  void flag(const char* name, const bool&) { add(name); }
  void choice(const char* name, const std::string&, std::initializer_list<const char*>) { add(name); }
  template <class Sub>
  void section(const char* name, const Sub& sub) {
    NameCollector inner(prefix_.empty() ? name : prefix_ + "." + name);
    Sub::fields(sub, inner);
    names_.insert(names_.end(), inner.names_.begin(), inner.names_.end());
  }
  const std::vector<std::string>& names() const { return names_; }

 private:
  void add(const char* name) { names_.push_back(prefix_.empty() ? name : prefix_ + "." + name); }
  std::string prefix_;
  std::vector<std::string> names_;
};

}  // namespace swarm::config
