#include "service/chart.h"

#include "model/error.h"
#include "model/json_input.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <set>

namespace motif {
namespace {

using nlohmann::json;

std::string List(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

bool Contains(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

// Task descriptors each primitive may activate (its own, all on by default).
const std::map<std::string, std::vector<std::string>>& PrimitiveTasks() {
  static const std::map<std::string, std::vector<std::string>> t{
      {"reach", {"hand_position", "hand_orientation"}},
      {"grasp", {}},
      {"imitate", {"l1_in_l2", "l1_axis", "l2_height"}},
      {"place", {"hand_position", "hand_orientation", "l1_in_l2"}},
      {"release", {}},
      {"retract", {"hand_position", "hand_orientation"}},
      {"hold", {}},
      {"final", {}},
      {"abort", {}}};
  return t;
}

void CheckKeys(const json& j, const std::vector<std::string>& allowed, const std::string& where) {
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!Contains(allowed, it.key()))
      throw InputError(where + ": unknown field \"" + it.key() + "\" (expected one of " + List(allowed) + ")");
}

std::string Text(const json& j, const std::string& key, const std::string& where, bool required) {
  if (!j.contains(key)) {
    if (required) throw InputError(where + ": missing \"" + key + "\"");
    return "";
  }
  if (!j[key].is_string() || j[key].get<std::string>().empty())
    throw InputError(where + ": \"" + key + "\": expected a non-empty string");
  return j[key].get<std::string>();
}

std::vector<std::string> Texts(const json& j, const std::string& key, const std::string& where) {
  std::vector<std::string> out;
  if (!j.contains(key)) return out;
  if (!j[key].is_array()) throw InputError(where + ": \"" + key + "\": expected an array of strings");
  for (const json& x : j[key]) {
    if (!x.is_string() || x.get<std::string>().empty())
      throw InputError(where + ": \"" + key + "\": expected an array of non-empty strings");
    out.push_back(x.get<std::string>());
  }
  return out;
}

double Number(const json& j, const std::string& key, const std::string& where, double fallback, double lo, double hi) {
  if (!j.contains(key)) return fallback;
  if (!j[key].is_number() || !std::isfinite(j[key].get<double>()) || j[key].get<double>() < lo ||
      j[key].get<double>() > hi)
    throw InputError(where + ": \"" + key + "\": expected a number in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  return j[key].get<double>();
}

}  // namespace

bool ChartNode::HasTask(const std::string& t) const { return Contains(tasks, t); }

const std::vector<std::string>& ChartEventNames() {
  static const std::vector<std::string> e{"target_reached", "timeout",  "contact_begun", "contact_ended",
                                          "grasp_closed",   "released", "prediction_ok", "prediction_critical",
                                          "answer"};
  return e;
}

const std::vector<std::string>& ChartPrimitiveNames() {
  static const std::vector<std::string> p{"reach", "grasp", "imitate", "place", "release", "retract", "hold", "final", "abort"};
  return p;
}

const ChartNode& StateChart::node(const std::string& n) const {
  auto it = nodes.find(n);
  if (it == nodes.end()) throw InputError(source + ": unknown node \"" + n + "\"");
  return it->second;
}

std::string StateChart::Leaf(const std::string& n) const {
  std::string cur = n;
  for (int guard = 0; node(cur).composite(); ++guard) {
    if (guard > static_cast<int>(nodes.size())) throw InputError(source + ": composite nodes form a cycle at \"" + n + "\"");
    cur = node(cur).initial;
  }
  return cur;
}

const ChartNode& StateChart::Imitation() const {
  for (const auto& [name, n] : nodes)
    if (n.primitive == "imitate") return n;
  throw InputError(source + ": no node with \"primitive\": \"imitate\"");
}

StateChart ParseChart(const json& j, const std::string& source) {
  StateChart c;
  c.source = source;
  if (!j.is_object()) throw InputError(source + ": expected a JSON object (a motif-state-chart)");
  CheckKeys(j, {"format", "version", "name", "description", "hands", "initial", "nodes"}, source);
  if (j.value("format", "") != "motif-state-chart")
    throw InputError(source + ": \"format\": expected \"motif-state-chart\"");
  if (!j.contains("version") || j["version"] != 1) throw InputError(source + ": \"version\": expected 1");
  c.name = j.contains("name") ? Text(j, "name", source, true) : source;
  c.description = j.contains("description") ? Text(j, "description", source, true) : "";
  if (!j.contains("hands") || !j["hands"].is_object())
    throw InputError(source + ": \"hands\": expected an object {\"L1\": hand, \"L2\": hand}");
  for (auto it = j["hands"].begin(); it != j["hands"].end(); ++it) {
    if (it.key() != "L1" && it.key() != "L2")
      throw InputError(source + ": \"hands\": unknown linked object \"" + it.key() + "\" (expected L1 or L2)");
    if (!it->is_string() || it->get<std::string>().empty())
      throw InputError(source + ": \"hands\": \"" + it.key() + "\": expected a hand name");
    c.hands[it.key()] = it->get<std::string>();
  }
  if (!c.hands.count("L1")) throw InputError(source + ": \"hands\": missing \"L1\"");
  if (!j.contains("initial")) throw InputError(source + ": missing initial node (\"initial\")");
  c.initial = Text(j, "initial", source, true);
  if (!j.contains("nodes") || !j["nodes"].is_object() || j["nodes"].empty())
    throw InputError(source + ": \"nodes\": expected a non-empty object {name: node}");

  std::vector<std::string> objects_all;
  for (const auto& [k, v] : c.hands) objects_all.push_back(k);
  std::sort(objects_all.begin(), objects_all.end(), [](const std::string& a, const std::string& b) { return a > b; });

  const std::vector<std::string> node_keys{"primitive", "objects", "tasks",       "via",
                                           "duration",  "nodes",   "initial",     "transitions",
                                           "optimise_on_entering", "description"};
  for (auto it = j["nodes"].begin(); it != j["nodes"].end(); ++it) {
    const std::string where = source + ": node \"" + it.key() + "\"";
    const json& nj = *it;
    if (!nj.is_object()) throw InputError(where + ": expected an object");
    CheckKeys(nj, node_keys, where);
    ChartNode n;
    n.name = it.key();
    n.children = Texts(nj, "nodes", where);
    if (nj.contains("nodes") && n.children.empty()) throw InputError(where + ": \"nodes\": expected child node names");
    if (n.composite()) {
      if (nj.contains("primitive")) throw InputError(where + ": a composite node (\"nodes\") has no \"primitive\"");
      if (!nj.contains("initial")) throw InputError(where + ": composite node without \"initial\"");
      n.initial = Text(nj, "initial", where, true);
      if (!Contains(n.children, n.initial))
        throw InputError(where + ": \"initial\": \"" + n.initial + "\" is not one of its \"nodes\"");
    } else {
      n.primitive = Text(nj, "primitive", where, true);
      if (!Contains(ChartPrimitiveNames(), n.primitive))
        throw InputError(where + ": unknown primitive \"" + n.primitive + "\" (expected one of " +
                         List(ChartPrimitiveNames()) + ")");
      if (nj.contains("initial")) throw InputError(where + ": \"initial\" belongs to composite nodes (\"nodes\")");
    }
    const std::vector<std::string>& own = n.composite() ? std::vector<std::string>{} : PrimitiveTasks().at(n.primitive);
    if (nj.contains("tasks")) {
      n.tasks = Texts(nj, "tasks", where);
      for (const std::string& t : n.tasks)
        if (!Contains(own, t))
          throw InputError(where + ": unknown task \"" + t + "\" for primitive \"" + n.primitive + "\" (expected " +
                           (own.empty() ? std::string("none") : List(own)) + ")");
    } else {
      n.tasks = own;
    }
    n.objects = nj.contains("objects") ? Texts(nj, "objects", where) : objects_all;
    for (const std::string& o : n.objects)
      if (!c.hands.count(o))
        throw InputError(where + ": \"objects\": \"" + o + "\" has no hand in the chart's \"hands\"");
    n.via = nj.contains("via") ? Texts(nj, "via", where) : std::vector<std::string>{"lift", "pregrasp", "grasp"};
    if (nj.contains("via") && n.primitive != "reach") throw InputError(where + ": \"via\" belongs to reach nodes");
    {
      const std::vector<std::string> order{"lift", "pregrasp", "grasp"};
      int last = -1;
      for (const std::string& v : n.via) {
        const auto p = std::find(order.begin(), order.end(), v);
        if (p == order.end()) throw InputError(where + ": \"via\": unknown via-point \"" + v + "\" (expected lift, pregrasp, grasp)");
        if (p - order.begin() <= last) throw InputError(where + ": \"via\": expected lift, pregrasp, grasp in this order");
        last = static_cast<int>(p - order.begin());
      }
      if (n.via.empty()) throw InputError(where + ": \"via\": expected at least one via-point");
    }
    n.duration = Number(nj, "duration", where, -1.0, 0.0, 600.0);
    if (nj.contains("optimise_on_entering")) {
      if (n.primitive != "imitate") throw InputError(where + ": \"optimise_on_entering\" belongs to the imitate node");
      n.optimise_on_entering = Text(nj, "optimise_on_entering", where, true);
    }
    if (nj.contains("transitions")) {
      if (!nj["transitions"].is_array()) throw InputError(where + ": \"transitions\": expected an array");
      int k = 0;
      for (const json& tj : nj["transitions"]) {
        const std::string tw = where + ": transition " + std::to_string(++k);
        if (!tj.is_object()) throw InputError(tw + ": expected an object {\"event\", \"to\", ...}");
        CheckKeys(tj, {"event", "to", "tolerance", "after", "objects"}, tw);
        ChartTransition t;
        t.event = Text(tj, "event", tw, true);
        if (!Contains(ChartEventNames(), t.event))
          throw InputError(tw + ": unknown event \"" + t.event + "\" (expected one of " + List(ChartEventNames()) + ")");
        t.to = Text(tj, "to", tw, true);
        t.tolerance = Number(tj, "tolerance", tw, 0.01, 0.0, 10.0);
        t.after = Number(tj, "after", tw, 0.0, 0.0, 600.0);
        if (t.event == "timeout" && !tj.contains("after")) throw InputError(tw + ": a timeout needs \"after\" (s)");
        t.objects = Texts(tj, "objects", tw);
        if (!t.objects.empty() && t.objects.size() != 2)
          throw InputError(tw + ": \"objects\": expected a pair of names");
        n.transitions.push_back(t);
      }
    }
    if ((n.primitive == "final" || n.primitive == "abort") && !n.transitions.empty())
      throw InputError(where + ": a " + n.primitive + " node has no transitions");
    c.order.push_back(n.name);
    c.nodes.emplace(n.name, std::move(n));
  }

  // References.
  if (!c.nodes.count(c.initial)) throw InputError(source + ": unknown node \"" + c.initial + "\" (in \"initial\")");
  for (auto& [name, n] : c.nodes) {
    for (const std::string& ch : n.children) {
      auto it = c.nodes.find(ch);
      if (it == c.nodes.end())
        throw InputError(source + ": node \"" + name + "\": unknown node \"" + ch + "\" (in \"nodes\")");
      if (!it->second.parent.empty())
        throw InputError(source + ": node \"" + ch + "\" is in two composite nodes (\"" + it->second.parent + "\", \"" +
                         name + "\")");
      if (ch == name) throw InputError(source + ": node \"" + name + "\" contains itself");
      it->second.parent = name;
    }
    for (const ChartTransition& t : n.transitions)
      if (!c.nodes.count(t.to))
        throw InputError(source + ": node \"" + name + "\": transition on " + t.event + ": unknown node \"" + t.to + "\"");
    if (!n.optimise_on_entering.empty() && !c.nodes.count(n.optimise_on_entering))
      throw InputError(source + ": node \"" + name + "\": unknown node \"" + n.optimise_on_entering +
                       "\" (in \"optimise_on_entering\")");
  }
  // Composite cycles and leaves.
  for (const auto& [name, n] : c.nodes) (void)c.Leaf(name);

  // Reachability: from the initial node, through transitions (of a node and its enclosing
  // composites) and composites' initial children.
  std::set<std::string> seen;
  std::deque<std::string> todo{c.initial};
  while (!todo.empty()) {
    const std::string cur = todo.front();
    todo.pop_front();
    if (!seen.insert(cur).second) continue;
    const ChartNode& n = c.nodes.at(cur);
    if (n.composite()) todo.push_back(n.initial);
    for (const ChartTransition& t : n.transitions) todo.push_back(t.to);
    // A child's ancestors are active with it: their transitions count as well (already queued
    // when the ancestor was reached, since a child is only reached through it or a transition).
    for (std::string p = n.parent; !p.empty(); p = c.nodes.at(p).parent) todo.push_back(p);
  }
  for (const std::string& name : c.order)
    if (!seen.count(name))
      throw InputError(source + ": node \"" + name + "\" is unreachable from the initial node \"" + c.initial + "\"");
  bool final_node = false;
  int imitate = 0;
  for (const auto& [name, n] : c.nodes) {
    final_node |= n.primitive == "final";
    imitate += n.primitive == "imitate";
  }
  if (!final_node) throw InputError(source + ": no node with \"primitive\": \"final\" (the chart never ends)");
  if (imitate != 1) throw InputError(source + ": expected exactly one node with \"primitive\": \"imitate\", got " + std::to_string(imitate));
  ChartNode& im = c.nodes.at(c.Imitation().name);
  if (im.optimise_on_entering.empty()) im.optimise_on_entering = c.Leaf(c.initial);
  return c;
}

StateChart LoadChart(const std::string& path) { return ParseChart(LoadJsonFile(path, "state chart file"), path); }

std::string ShippedChartPath(const std::string& name) { return std::string(MOTIF_SERVICE_DIR) + "/charts/" + name + ".json"; }

}  // namespace motif
