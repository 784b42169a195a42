#pragma once
/// Procedural memory: a hierarchical state chart of movement primitives, read from JSON
/// (the paper's §II-B; shipped charts in service/charts/). The executor is in
/// service/execute.h (ExecuteChart).
///
/// File format (JSON object; unknown fields are an error):
///   "format": "motif-state-chart", "version": 1,
///   "name": text, "description": text (optional),
///   "hands": {"L1": hand, "L2": hand}: which hand grasps which linked object (the body-schema
///            plan; hand names of the robot description, e.g. "left", "right"); L1 is required,
///            an L2 entry makes the movement coordinated bimanual (the paper's Fig. 6 b),
///   "initial": the node entered first (required),
///   "nodes": {name: node, ...} (at least one).
/// A node (JSON object):
///   "primitive": what it does (required unless "nodes" makes it composite):
///      "reach"    the preparatory movement of the hands of the node's "objects" through the
///                 via-points "via" (any of "lift": straight up, "pregrasp": back along the
///                 approach axis and up, "grasp": the grasp frame; in that order; default all
///                 three), relative to the objects as they are in the simulation, re-read every
///                 control step. The shipped charts split it into "approach" (lift, pregrasp)
///                 and "reach" (grasp), the paper's approach and pre-grasp phases;
///      "grasp"    closes the hand on each of "objects": body schema Attach and the physical
///                 grasp constraint at the same instant; emits grasp_closed;
///      "imitate"  the learnt primitive's movement (optimised via-points, or the primitive
///                 mean: see ExecuteChart); its optimisation request is sent when the node named
///                 by "optimise_on_entering" is entered (default: the chart's initial leaf);
///      "place"    an L2 held by a hand goes back upright to where it was picked up, L1 kept on it;
///      "release"  opens the hand on each of "objects": Detach under the world, constraint off;
///      "retract"  every hand that grasped goes back along its approach axis, then up;
///      "hold"     holds the commanded posture ("duration" s; the settling before measuring);
///      "final"    the end: the outcome is measured (no transitions);
///      "abort"    the end of a failure path: the run stops and fails, naming the node.
///   "objects":    ["L1"] / ["L2", "L1"]: linked objects the node acts on (reach, grasp,
///                 release; default: every object of "hands");
///   "tasks":      task descriptors the node activates, a subset of its primitive's own
///                 (reach: "hand_position", "hand_orientation"; imitate: "l1_in_l2", "l1_axis",
///                 "l2_height"; place: "hand_position", "hand_orientation", "l1_in_l2";
///                 retract: "hand_position", "hand_orientation"); default: all of them;
///   "duration":   s (reach, place, retract, hold; default the execution options' values; a
///                 reach node's share of reach_time, plus the settling time when it ends on the
///                 grasp frame);
///   "nodes":      [child names]: a composite node; "initial": its first child (required then);
///   "transitions": [{"event": name, "to": node, "tolerance": m or rad (target_reached),
///                    "after": s (timeout), "objects": [a, b] (contact events: the pair, names
///                    or L1/L2; default any robot or carried-object contact)}], tried in order,
///                   the active leaf's first, then its composite parents'.
/// Events: "target_reached" (the node's attractor is at its last via-point and every target
///   component within "tolerance", default 0.01; a node without targets: its duration is over),
///   "timeout" ("after" s in the node), "contact_begun", "contact_ended", "grasp_closed",
///   "released", "prediction_ok", "prediction_critical" (the kinematic rollout of the
///   preparatory nodes and of the primitive mean, made when the request is sent), "answer"
///   (the optimised via-points arrived).
/// Rejected with InputError naming the thing: a missing "initial", an unknown node (in
///   "initial", "to", "nodes", "optimise_on_entering"), an unknown primitive, task or event, a
///   node unreachable from the initial one, a composite without "initial", a node in two
///   composites, a chart without a "final" node, an "imitate" node missing.
#include <nlohmann/json.hpp>

#include <map>
#include <string>
#include <vector>

namespace motif {

struct ChartTransition {
  std::string event;
  std::string to;
  double tolerance = 0.01;
  double after = 0.0;
  std::vector<std::string> objects;  ///< contact pair filter (empty: any)
};

struct ChartNode {
  std::string name;
  std::string primitive;             ///< "" for a composite
  std::vector<std::string> objects;  ///< linked-object names ("L1", "L2")
  std::vector<std::string> tasks;    ///< active task descriptors (validated; default all)
  std::vector<std::string> via;      ///< reach via-points
  double duration = -1.0;            ///< s; < 0: the execution's default
  std::vector<std::string> children; ///< composite
  std::string initial;               ///< composite's first child
  std::string parent;                ///< enclosing composite ("" at the top)
  std::string optimise_on_entering;  ///< imitate: where the request is sent
  std::vector<ChartTransition> transitions;
  bool composite() const { return !children.empty(); }
  bool HasTask(const std::string& t) const;
};

struct StateChart {
  std::string name, description, source;
  std::map<std::string, std::string> hands;  ///< "L1" → hand, "L2" → hand
  std::string initial;
  std::map<std::string, ChartNode> nodes;
  std::vector<std::string> order;            ///< node names in file order

  const ChartNode& node(const std::string& name) const;
  /// The leaf entered when `name` is entered (following composites' "initial").
  std::string Leaf(const std::string& name) const;
  /// The imitate node.
  const ChartNode& Imitation() const;
};

/// Event names the charts may use.
const std::vector<std::string>& ChartEventNames();
/// Primitive names.
const std::vector<std::string>& ChartPrimitiveNames();

StateChart ParseChart(const nlohmann::json& j, const std::string& source);
StateChart LoadChart(const std::string& path);

/// The shipped chart for a hand ("left", "right") or "bimanual": service/charts/NAME.json.
std::string ShippedChartPath(const std::string& name);

}  // namespace motif
