// [[event]]: named events with one trigger and their actions (docs/config.md, "[[event]]").
#include "core/config/events.hpp"

#include <cmath>
#include <map>

#include "core/events.hpp"

namespace ppsim {

using namespace cfg;

namespace {

const std::vector<std::string> kEventKeys{
    "name",      "trigger", "time",      "after", "delay",           "body",    "altitude", "line",       "force",  "speed",
    "direction", "height",  "parachute", "cut",   "start_inflation", "disreef", "end",      "next_stage", "enabled"};

struct TriggerSpec {
  const char* name;
  TriggerKind kind;
  std::vector<std::string> keys;  // the parameters it takes (all required except "direction", "height")
};
const std::vector<TriggerSpec> kTriggers{
    {"time", TriggerKind::Time, {"time"}},
    {"after", TriggerKind::After, {"after", "delay"}},
    {"altitude", TriggerKind::Altitude, {"body", "altitude"}},
    {"line_stretch", TriggerKind::LineStretch, {"line"}},
    {"line_force", TriggerKind::LineForce, {"line", "force"}},
    {"speed", TriggerKind::Speed, {"body", "speed", "direction"}},
    {"ground_contact", TriggerKind::GroundContact, {"body", "height"}},
    {"inflation_complete", TriggerKind::InflationComplete, {"parachute"}},
};
const std::vector<std::string> kParameterKeys{"time",  "after", "delay",     "body",   "altitude", "line",
                                              "force", "speed", "direction", "height", "parachute"};

int findName(const Reader& r, const std::string& key, const std::string& what, const std::vector<std::string>& names) {
  const std::string v = r.string(key, std::nullopt, "the name of a " + what);
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == v) return static_cast<int>(i);
  r.fail(key, "the name of a " + what + (names.empty() ? std::string(" (there is none)") : " (" + join(names, ", ", true) + ")"),
         inQuotes(v) + didYouMean(v, names));
}

// An array of names of `what` (an action's targets), as indices.
std::vector<int> readNameList(const Reader& r, const std::string& key, const std::string& what,
                              const std::vector<std::string>& names) {
  std::vector<int> out;
  const toml::node* n = r.node(key);
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) r.fail(key, "an array of " + what + " names", describe(*n));
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = *a->get(i);
    const std::string path = r.full(key) + "[" + std::to_string(i) + "]";
    if (!e.is_string()) r.failAt(e.source(), path, "the name of a " + what, describe(e));
    const std::string v = *e.value<std::string>();
    const auto it = std::find(names.begin(), names.end(), v);
    if (it == names.end())
      r.failAt(e.source(), path,
               "the name of a " + what + (names.empty() ? std::string(" (there is none)") : " (" + join(names, ", ", true) + ")"),
               inQuotes(v) + didYouMean(v, names));
    out.push_back(static_cast<int>(it - names.begin()));
  }
  return out;
}

// The names an event may refer to.
struct EventNames {
  std::vector<std::string> events, bodies, lines, parachutes;
};

// The trigger of event k and its parameters.
void readTrigger(const Reader& r, std::size_t k, const EventNames& names, Event& ev) {
  std::vector<std::string> tnames;
  for (const auto& t : kTriggers) tnames.push_back(t.name);
  const std::string tn = r.choice("trigger", std::nullopt, tnames);
  const TriggerSpec& spec = *std::find_if(kTriggers.begin(), kTriggers.end(), [&](const TriggerSpec& t) { return tn == t.name; });
  ev.trigger = spec.kind;
  for (const auto& key : kParameterKeys)
    if (r.has(key) && std::find(spec.keys.begin(), spec.keys.end(), key) == spec.keys.end())
      r.fail(key, "only the keys of trigger " + inQuotes(tn) + " (" + join(spec.keys, ", ", false) + ")",
             "the key '" + key + "', which it does not use");
  switch (ev.trigger) {
    case TriggerKind::Time:
      ev.value = r.nonNegative("time", std::nullopt, "s");
      break;
    case TriggerKind::After:
      ev.event = findName(r, "after", "[[event]]", names.events);
      if (ev.event == static_cast<int>(k))
        r.fail("after", "the name of another [[event]]", inQuotes(names.events[k]) + ", the event itself");
      ev.value = r.nonNegative("delay", 0.0, "s");
      break;
    case TriggerKind::Altitude:
      ev.body = findName(r, "body", "[[body]]", names.bodies);
      ev.value = r.number("altitude", std::nullopt, "the height above the ground its mass centre descends to [m]");
      break;
    case TriggerKind::LineStretch:
      ev.line = findName(r, "line", "[[line]]", names.lines);
      break;
    case TriggerKind::LineForce:
      ev.line = findName(r, "line", "[[line]]", names.lines);
      ev.value = r.positive("force", std::nullopt, "N");
      break;
    case TriggerKind::Speed:
      ev.body = findName(r, "body", "[[body]]", names.bodies);
      ev.value = r.nonNegative("speed", std::nullopt, "m/s");
      ev.below = r.choice("direction", std::nullopt, {"below", "above"}) == "below";
      break;
    case TriggerKind::InflationComplete:
      ev.parachute = findName(r, "parachute", "[[parachute]]", names.parachutes);
      break;
    case TriggerKind::GroundContact:
      ev.body = findName(r, "body", "[[body]]", names.bodies);
      ev.value = r.number("height", 0.0, "the height of the mass centre above the ground at touchdown [m]");
      break;
    case TriggerKind::LineBreak:  // implicit only: not in kTriggers
      break;
  }
}

}  // namespace

const std::vector<std::string>& eventKeys() { return kEventKeys; }

void readEvents(const Reader& top, const std::string& file, Model& m) {
  const auto tabs = top.tables("event");
  EventNames names;
  for (const RealBody& b : m.bodies) names.bodies.push_back(b.name);
  for (const Line& l : m.lines) names.lines.push_back(l.name);
  for (const Parachute& p : m.parachutes) names.parachutes.push_back(p.name);
  std::vector<Reader> readers;
  for (std::size_t k = 0; k < tabs.size(); ++k) {
    readers.emplace_back(file, *tabs[k], top.full("event") + "[" + std::to_string(k) + "]", kEventKeys);
    const std::string n = readers.back().name();
    for (std::size_t j = 0; j < names.events.size(); ++j)
      if (names.events[j] == n)
        readers.back().fail("name", "a name no other event has", inQuotes(n) + ", already event[" + std::to_string(j) + "]");
    // No collision with the implicit "<line>.broke" events: a defined name has no '.' (Reader::name).
    names.events.push_back(n);
  }
  // The implicit "<line>.broke" events come after the file's, in line order (addLineBreakEvents, below):
  // `after` and the phases may name them.
  for (const Line& l : m.lines)
    if (std::isfinite(l.breaking_strength)) names.events.push_back(lineBreakEventName(l));
  for (std::size_t k = 0; k < tabs.size(); ++k) {
    const Reader& r = readers[k];
    Event ev;
    ev.name = names.events[k];
    readTrigger(r, k, names, ev);
    // Actions.
    ev.cut_lines = readNameList(r, "cut", "[[line]]", names.lines);
    ev.start_inflation = readNameList(r, "start_inflation", "[[parachute]]", names.parachutes);
    ev.disreef = readNameList(r, "disreef", "[[parachute]]", names.parachutes);
    for (std::size_t i = 0; i < ev.disreef.size(); ++i)
      if (m.parachutes[static_cast<std::size_t>(ev.disreef[i])].reef.empty())
        r.failAt(r.elementRegion("disreef", i), r.full("disreef") + "[" + std::to_string(i) + "]",
                 "a [[parachute]] with reef stages ([[parachute.reef]])",
                 inQuotes(names.parachutes[static_cast<std::size_t>(ev.disreef[i])]) + ", which has none");
    ev.end = r.boolean("end", false);
    ev.enabled = r.boolean("enabled", true);
    ev.next_stage = r.has("next_stage") ? r.name("next_stage") : "";
    if (!ev.next_stage.empty() && ev.end) r.fail("next_stage", "either end = true or next_stage, not both", "both");
    m.events.push_back(ev);
  }
  // `after` chains must end at an event that does not wait on another: a cycle would never fire.
  for (std::size_t k = 0; k < m.events.size(); ++k) {
    std::vector<std::size_t> chain{k};
    for (int e = m.events[k].trigger == TriggerKind::After ? m.events[k].event : -1;
         e >= 0 && e < static_cast<int>(m.events.size()) && m.events[static_cast<std::size_t>(e)].trigger == TriggerKind::After;
         e = m.events[static_cast<std::size_t>(e)].event) {
      const auto u = static_cast<std::size_t>(e);
      if (u == k) {
        std::vector<std::string> path;
        for (std::size_t c : chain) path.push_back(inQuotes(names.events[c]));
        path.push_back(inQuotes(names.events[k]));
        readers[k].fail("after", "an [[event]] that does not wait on this one (after-chains must not loop)",
                        "a cycle " + join(path, " -> ", false));
      }
      if (std::find(chain.begin(), chain.end(), u) != chain.end()) break;  // a loop further on: reported from there
      chain.push_back(u);
    }
  }
  addLineBreakEvents(m);
}

}  // namespace ppsim
