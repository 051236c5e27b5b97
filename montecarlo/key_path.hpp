// Key paths into a model config: "simulation.end_time", "body[payload].mass", "line[bridle_*].stiffness",
// "virtual_body[riser].q[1]", "environment.wind.profile[2][1]", "body[0].mass".
//
//   path     := segment ("." segment)*
//   segment  := key ("[" selector "]")*
//   selector := an integer (an array element, from 0; on an array of tables: the entry at that position)
//             | a name pattern (on an array of tables: the entries whose `name` matches; * matches any run of
//               characters, ? any one character)
//
// A path with wildcards stands for every entry it matches; each is a parameter of its own, named by its
// concrete path ("parachute[main1].fill_time").
#pragma once
#include <toml++/toml.h>

#include <string>
#include <variant>
#include <vector>

namespace ppsim {

// One step from a node to a child: a table key or an array index.
using KeyStep = std::variant<std::string, std::size_t>;

// What a key holds in the model config: a number (every distribution), or a boolean or a string (the
// choices: bernoulli, categorical).
enum class KeyKind { Number, Boolean, String };
const char* keyKindName(KeyKind k);  // "number", "boolean", "string"

struct ResolvedKey {
  std::string name;            // concrete path: "line[bridle_fl].stiffness"
  std::vector<KeyStep> steps;  // from the root to the number
  std::string generic;         // the key path without selectors, as configKeys() names it: "line.stiffness"
  int component = -1;          // the last array index after the last key (1 in "q[1]"), or -1
  std::string vgc_type;        // the `type` of the [[virtual_body]] entry the path runs through, if any
  KeyKind kind = KeyKind::Number;
  double value = 0.0;    // the number found there (a boolean: 0 or 1; a string: 0)
  std::string text;      // a string: the string found there
  bool integer = false;  // it was a TOML integer
};

// Thrown with a message saying what was expected and what was found (no file position: the caller adds it).
struct KeyPathError {
  std::string expected, found;
};

bool globMatch(const std::string& pattern, const std::string& text);

// Every value the path names in `root`, in document order. Throws KeyPathError if the path is malformed,
// names a key or an entry that is not there, matches nothing, or ends at something that is not a number, a
// boolean or a string.
std::vector<ResolvedKey> resolveKeyPath(const toml::table& root, const std::string& path);

// Replaces the value at `steps` (from resolveKeyPath on a table of the same shape) by `value` (a number, a
// boolean or a string).
template <typename T>
void setKeyValue(toml::table& root, const std::vector<KeyStep>& steps, T value);
extern template void setKeyValue(toml::table&, const std::vector<KeyStep>&, double);
extern template void setKeyValue(toml::table&, const std::vector<KeyStep>&, bool);
extern template void setKeyValue(toml::table&, const std::vector<KeyStep>&, std::string);

}  // namespace ppsim
