#include "montecarlo/key_path.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>

#include "core/config/reader.hpp"

namespace ppsim {

namespace {

struct Segment {
  std::string key;
  std::vector<std::string> selectors;
};

std::vector<Segment> parsePath(const std::string& path) {
  const KeyPathError bad{
      "a key path like body[payload].mass or line[*].stiffness (keys separated by '.', "
      "selectors in [..])",
      cfg::inQuotes(path)};
  std::vector<Segment> out;
  std::size_t i = 0;
  while (true) {
    Segment s;
    while (i < path.size() && path[i] != '.' && path[i] != '[') {
      if (path[i] == ']' || std::isspace(static_cast<unsigned char>(path[i]))) throw bad;
      s.key += path[i++];
    }
    if (s.key.empty()) throw bad;
    while (i < path.size() && path[i] == '[') {
      const std::size_t close = path.find(']', i);
      if (close == std::string::npos || close == i + 1) throw bad;
      s.selectors.push_back(path.substr(i + 1, close - i - 1));
      i = close + 1;
    }
    out.push_back(std::move(s));
    if (i == path.size()) break;
    if (path[i] != '.') throw bad;
    ++i;
  }
  return out;
}

bool isIndex(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

std::string shown(const std::vector<std::string>& names) { return names.empty() ? "none" : cfg::join(names, ", ", false); }

// A branch of the resolution: where we are, how we got there.
struct Branch {
  const toml::node* node;
  ResolvedKey key;
  std::string at;  // the concrete path so far, for messages
};

}  // namespace

bool globMatch(const std::string& p, const std::string& t) {
  // Iterative matcher with one backtrack point for the last '*'.
  std::size_t i = 0, j = 0, star = std::string::npos, mark = 0;
  while (j < t.size()) {
    if (i < p.size() && (p[i] == '?' || p[i] == t[j])) {
      ++i, ++j;
    } else if (i < p.size() && p[i] == '*') {
      star = i++;
      mark = j;
    } else if (star != std::string::npos) {
      i = star + 1;
      j = ++mark;
    } else {
      return false;
    }
  }
  while (i < p.size() && p[i] == '*') ++i;
  return i == p.size();
}

namespace {

// The branches one selector [sel] leads to from x, which must be at an array: an index, [*] over an
// array of numbers, or a name pattern over an array of tables.
void selectElements(const Branch& x, const std::string& sel, std::vector<Branch>& sub) {
  const toml::array* a = x.node->as_array();
  if (!a) throw KeyPathError{"an array at " + x.at + " for the selector [" + sel + "]", cfg::describe(*x.node)};
  const bool tables = !a->empty() && a->is_array_of_tables();
  if (isIndex(sel)) {
    const std::size_t k = std::stoul(sel);
    if (k >= a->size()) throw KeyPathError{"an index below " + std::to_string(a->size()) + " into " + x.at, "[" + sel + "]"};
    Branch y{a->get(k), x.key, x.at + "[" + sel + "]"};
    y.key.steps.emplace_back(k);
    if (!tables) y.key.component = static_cast<int>(k);
    if (tables && x.key.generic == "virtual_body")
      if (const auto ty = a->get(k)->as_table()->get_as<std::string>("type")) y.key.vgc_type = ty->get();
    sub.push_back(std::move(y));
    return;
  }
  if (!tables && sel == "*") {  // every element
    for (std::size_t k = 0; k < a->size(); ++k) {
      Branch y{a->get(k), x.key, x.at + "[" + std::to_string(k) + "]"};
      y.key.steps.emplace_back(k);
      y.key.component = static_cast<int>(k);
      sub.push_back(std::move(y));
    }
    return;
  }
  if (!tables)
    throw KeyPathError{"an index [0], [1], … or [*] into " + x.at + " (not an array of tables, so no names)", "[" + sel + "]"};
  std::vector<std::string> names;
  std::size_t found = 0;
  for (std::size_t k = 0; k < a->size(); ++k) {
    const toml::table* e = a->get(k)->as_table();
    const auto nm = e->get_as<std::string>("name");
    if (!nm) continue;
    names.push_back(nm->get());
    if (!globMatch(sel, nm->get())) continue;
    ++found;
    Branch y{e, x.key, x.at + "[" + nm->get() + "]"};
    y.key.steps.emplace_back(k);
    if (x.key.generic == "virtual_body")
      if (const auto ty = e->get_as<std::string>("type")) y.key.vgc_type = ty->get();
    sub.push_back(std::move(y));
  }
  if (found == 0)
    throw KeyPathError{"an entry of [[" + x.key.generic + "]] whose name matches \"" + sel + "\" (names: " + shown(names) + ")",
                       "none" + cfg::didYouMean(sel, names)};
}

// The branches one segment (a key, then its selectors) leads to from b, appended to next.
void followSegment(const Branch& b, const Segment& seg, std::vector<Branch>& next) {
  const toml::table* t = b.node->as_table();
  if (!t) throw KeyPathError{"a table at " + b.at + " to look up '" + seg.key + "' in", "a value that is not a table"};
  const toml::node* child = t->get(seg.key);
  if (!child) {
    std::vector<std::string> keys;
    for (auto&& [k, v] : *t) keys.emplace_back(k.str());
    const std::string where = b.at.empty() ? "the top level of the model config" : b.at;
    throw KeyPathError{"a key of " + where + " (" + shown(keys) + ")",
                       "'" + seg.key + "', which is not there" + cfg::didYouMean(seg.key, keys) +
                           " (to disperse a key left at its default, write it in the model config)"};
  }
  Branch nb{child, b.key, b.at.empty() ? seg.key : b.at + "." + seg.key};
  nb.key.steps.emplace_back(seg.key);
  nb.key.generic += (nb.key.generic.empty() ? "" : ".") + seg.key;
  nb.key.component = -1;
  std::vector<Branch> level{nb};
  for (const std::string& sel : seg.selectors) {
    std::vector<Branch> sub;
    for (const Branch& x : level) selectElements(x, sel, sub);
    level = std::move(sub);
  }
  for (Branch& x : level) next.push_back(std::move(x));
}

// The value a fully followed branch ends at, as a ResolvedKey.
ResolvedKey finishKey(Branch& b) {
  b.key.name = b.at;
  if (b.node->is_boolean()) {
    b.key.kind = KeyKind::Boolean;
    b.key.value = *b.node->value<bool>() ? 1.0 : 0.0;
  } else if (b.node->is_string()) {
    b.key.kind = KeyKind::String;
    b.key.text = *b.node->value<std::string>();
  } else if (b.node->is_number()) {
    b.key.value = *b.node->value<double>();
    b.key.integer = b.node->is_integer();
  } else {
    const std::string hint = b.node->is_array() ? " (add an index, e.g. " + b.at + "[0])" : "";
    throw KeyPathError{"a path that ends at a number, a boolean or a string",
                       b.at + ", which holds " + cfg::describe(*b.node) + hint};
  }
  return std::move(b.key);
}

}  // namespace

std::vector<ResolvedKey> resolveKeyPath(const toml::table& root, const std::string& path) {
  std::vector<Branch> cur{{&root, {}, ""}};
  for (const Segment& seg : parsePath(path)) {
    std::vector<Branch> next;
    for (const Branch& b : cur) followSegment(b, seg, next);
    cur = std::move(next);
  }
  std::vector<ResolvedKey> out;
  for (Branch& b : cur) out.push_back(finishKey(b));
  return out;
}

const char* keyKindName(KeyKind k) {
  switch (k) {
    case KeyKind::Number:
      return "number";
    case KeyKind::Boolean:
      return "boolean";
    case KeyKind::String:
      return "string";
  }
  return "?";
}

template <typename T>
void setKeyValue(toml::table& root, const std::vector<KeyStep>& steps, T value) {
  toml::node* n = &root;
  for (std::size_t s = 0; s + 1 < steps.size(); ++s) {
    if (const auto* k = std::get_if<std::string>(&steps[s]))
      n = n->as_table()->get(*k);
    else
      n = n->as_array()->get(std::get<std::size_t>(steps[s]));
  }
  const KeyStep& last = steps.back();
  if (const auto* k = std::get_if<std::string>(&last))
    n->as_table()->insert_or_assign(*k, value);
  else
    n->as_array()->replace(n->as_array()->begin() + static_cast<std::ptrdiff_t>(std::get<std::size_t>(last)), value);
}

template void setKeyValue(toml::table&, const std::vector<KeyStep>&, double);
template void setKeyValue(toml::table&, const std::vector<KeyStep>&, bool);
template void setKeyValue(toml::table&, const std::vector<KeyStep>&, std::string);

}  // namespace ppsim
