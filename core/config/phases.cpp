// The [[phase]] tables of a model file (core/phases.hpp): names, start and end events, which firing counts.
#include "core/config/reader.hpp"
#include "core/config/table.hpp"

namespace ppsim {

using namespace cfg;

namespace {

const std::vector<std::string> kPhaseKeys{"name", "start", "end", "start_pick", "end_pick"};

std::vector<std::string> eventList(const Reader& r, const std::string& key, const std::vector<std::string>& events) {
  const std::string expected = "an event name, or an array of event names (" + join(events, ", ", true) + ")";
  const toml::node* n = r.node(key);
  if (!n) r.missing(key, expected);
  std::vector<std::string> out;
  auto check = [&](const toml::node& e, const std::string& path) {
    if (!e.is_string()) r.failAt(e.source(), path, expected, describe(e));
    const std::string s = *e.value<std::string>();
    bool known = false;
    for (const auto& ev : events) known |= (ev == s);
    if (!known)
      r.failAt(e.source(), path, "the name of an [[event]] of the model (" + join(events, ", ", true) + ")",
               inQuotes(s) + didYouMean(s, events));
    out.push_back(s);
  };
  if (const toml::array* a = n->as_array()) {
    if (a->empty()) r.fail(key, expected, "an empty array");
    for (std::size_t i = 0; i < a->size(); ++i) check(*a->get(i), r.full(key) + "[" + std::to_string(i) + "]");
  } else {
    check(*n, r.full(key));
  }
  return out;
}

}  // namespace

std::vector<Phase> loadPhases(const toml::table& root, const std::string& file, const std::vector<std::string>& events) {
  std::vector<Phase> out;
  const toml::node* n = root.get("phase");
  if (!n) return out;
  const auto tabs = [&] {
    std::vector<const toml::table*> t;
    const toml::array* a = n->as_array();
    if (!a)
      throw ConfigError(where(file, n->source()) + ": phase: expected an array of tables ([[phase]]), found " + describe(*n));
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (!a->get(i)->is_table())
        throw ConfigError(where(file, a->get(i)->source()) + ": phase[" + std::to_string(i) + "]: expected a table, found " +
                          describe(*a->get(i)));
      t.push_back(a->get(i)->as_table());
    }
    return t;
  }();
  for (std::size_t k = 0; k < tabs.size(); ++k) {
    const Reader r(file, *tabs[k], "phase[" + std::to_string(k) + "]", kPhaseKeys);
    Phase p;
    p.name = r.name();
    for (const Phase& q : out)
      if (q.name == p.name) r.fail("name", "a name no other [[phase]] has", inQuotes(p.name) + ", used twice");
    p.start = eventList(r, "start", events);
    p.end = eventList(r, "end", events);
    p.start_last = r.choice("start_pick", "first", {"first", "last"}) == "last";
    p.end_last = r.choice("end_pick", "first", {"first", "last"}) == "last";
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace ppsim
