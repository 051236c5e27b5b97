// Internal to the config loader: a ModelError of the core (Model::finalize, makeInitialState) as a located
// ConfigError, through the Reader of the part's table and the error's key.
#pragma once
#include <string>

#include "core/config/reader.hpp"
#include "core/errors.hpp"

namespace ppsim::cfg {

// Throws the ConfigError "<file>:<line>:<col>: <part>[<i>].<key>[<element>]: expected <X>, found <Y>" for e,
// at the value of e.key in the table of e's part under `top` (the model's root or a stage's merged table):
// [[virtual_body]] tables are found by name (the model's order is sorted parent-first), the others by
// index. A key the table does not hold is located at the table; a part with no table in the file (an
// implicit event) gives "<file>: <e.what()>".
[[noreturn]] void throwLocated(const ModelError& e, const Reader& top, const std::string& file);

}  // namespace ppsim::cfg
