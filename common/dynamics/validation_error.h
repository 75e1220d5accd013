#pragma once
/// @file
/// The error a parameter rule throws (docs/algorithm.md §5): which key, which value, which rule,
/// as fields, so a reader reports the key it names (config::load_scenario: ConfigError(file,
/// key, "value " + value + ": " + rule)) without taking the message apart. Here, in the lowest
/// layer, so that every layer's validate() can throw it (dynamics, control, sim); header-only
/// and plain C++.
///
/// The message is the one the rules always gave, `<key> = <value>: <rule>`, with the entry's
/// name after an indexed key where there is one: `plant.actuator_limit[3] (phi) = 0: must be > 0
/// (inf = no limit)`; a rule on a key without one value to show (a missing list) reads
/// `<key>: <rule>`. It derives from std::invalid_argument, which every caller catches.

#include <stdexcept>
#include <string>
#include <utility>

namespace skyarm::dynamics {

class ValidationError : public std::invalid_argument {
 public:
  /// `key`: the dotted key ("observer.Tc1", "initial_state.eta[0]", "controller.p/q" for a
  /// ratio); `value`: as printed, or empty when there is none to show; `rule`: what it broke
  /// ("must be > 0"); `label`: the name of an indexed entry ("phi"), or empty.
  ValidationError(std::string key, std::string value, std::string rule, std::string label = "")
      : std::invalid_argument(key + (label.empty() ? "" : " (" + label + ")") +
                              (value.empty() ? "" : " = " + value) + ": " + rule),
        key_(std::move(key)),
        value_(std::move(value)),
        rule_(std::move(rule)),
        label_(std::move(label)) {}

  const std::string& key() const { return key_; }
  const std::string& value() const { return value_; }
  const std::string& rule() const { return rule_; }
  const std::string& label() const { return label_; }

 private:
  std::string key_;
  std::string value_;
  std::string rule_;
  std::string label_;
};

}  // namespace skyarm::dynamics
