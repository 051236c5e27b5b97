// The kinds of user-facing error. Developer invariants use assert.
#pragma once
#include <stdexcept>
#include <string>

namespace ppsim {

// Bad input: the message names the file, line, column and key, what was expected and what was found.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A model that cannot be built (Model::finalize, makeInitialState): it names the part of the model, its
// index, the config key of the offending value (and the array element, if one) and what was expected and
// found, in the config's units and words, so that a loader can point at the key in its file without
// reading the text. what() reads "<part>[<index>] '<name>': <key>[<element>]: expected <X>, found <Y>".
class ModelError : public std::invalid_argument {
 public:
  // The parts, named as the config's sections ("virtual_body", "body", …); Model: the model as a whole.
  enum class Part { Model, VirtualBody, Body, Line, Load, Contact, Parachute, Deployment, Event };

  ModelError(Part part_, int index_, const std::string& name_, std::string key_, std::string expected_, std::string found_,
             int element_ = -1)
      : std::invalid_argument(describe(part_, index_, name_, key_, element_) + ": expected " + expected_ + ", found " + found_),
        part(part_),
        index(index_),
        name(name_),
        key(std::move(key_)),
        element(element_),
        expected(std::move(expected_)),
        found(std::move(found_)) {}

  Part part;
  int index;             // in the Model's vector of that part (virtual bodies: the sorted index); -1: none
  std::string name;      // the part's name; empty if it has none
  std::string key;       // the config key, e.g. "mass", "attitude_deg", "q", "aero.axis"; empty: the whole part
  int element;           // >= 0: the element of an array value (q[1], reef[2]); -1: the whole value
  std::string expected;  // "a positive number [kg]"
  std::string found;     // "-2"

  static const char* partName(Part p) {
    switch (p) {
      case Part::Model:
        return "model";
      case Part::VirtualBody:
        return "virtual_body";
      case Part::Body:
        return "body";
      case Part::Line:
        return "line";
      case Part::Load:
        return "load";
      case Part::Contact:
        return "contact";
      case Part::Parachute:
        return "parachute";
      case Part::Deployment:
        return "deployment";
      case Part::Event:
        return "event";
    }
    return "?";
  }

 private:
  static std::string describe(Part p, int index, const std::string& name, const std::string& key, int element) {
    // Appends only: GCC 12 reports false -Warray-bounds on `"[" + std::to_string(i)` inlined (GCC bug 105651).
    std::string s = partName(p);
    const auto indexed = [&s](int i) { s.append(1, '[').append(std::to_string(i)).append(1, ']'); };
    if (index >= 0) indexed(index);
    if (!name.empty()) s.append(" '").append(name).append(1, '\'');
    if (!key.empty()) s.append(": ").append(key);
    if (element >= 0) indexed(element);
    return s;
  }
};

// A run that cannot go on: a coordinate singularity, a mass matrix that is no longer positive definite,
// a non-finite state. The message names the body, the coordinate and the time.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace ppsim
