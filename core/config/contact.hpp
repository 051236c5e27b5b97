// Internal to the config loader: the keys of clusters and slings (paper §III.B-C) — the [[contact]]
// section (Eqs. 24-26) and a line's load-elongation table and breaking strength. Keys in docs/config.md.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "core/config/reader.hpp"
#include "core/model.hpp"

namespace ppsim::cfg {

const std::vector<std::string>& contactKeys();    // [[contact]]
const std::vector<std::string>& lineTableKeys();  // line.table

// A [[line]]'s elastic law: `stiffness`, or a `table` { elongation | strain, force }, and an optional
// `breaking_strength`. Needs line.length and line.tension_only read first.
void readLineElasticity(const std::string& file, const Reader& r, Line& line);

// Every [[contact]] of the file into m.contacts, and the contact spheres into m.bodies. `bodies` maps a
// [[body]] name to its index in m.bodies.
void readContacts(const std::string& file, const Reader& top, const std::map<std::string, int>& bodies, Model& m);

}  // namespace ppsim::cfg
