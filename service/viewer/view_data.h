#pragma once
/// The data a viewer page shows, built from what `motif view` is given.
///
/// Inputs (told apart by content, not by name):
///   - a `motif solve` result (service/movement_request.h, SolveRequest): a kinematic rollout;
///   - a `motif execute --record` file (service/execute.h, "format": "motif-execution-record"):
///     measured joints and object poses from the Bullet simulation, phases, clearance;
///   - a folder (an experiment's output): its one record, or else its one solve result (*.json);
///     anything else is an error that lists what was found.
/// The scene is rebuilt from the request: `--request`, or else the shipped request of the
/// input's "name" (service/requests/<name>.json).
///
/// Page data (JSON object, "format": "motif-view 1"); lengths m, times s, poses
/// [x, y, z, qw, qx, qy, qz] (unit quaternion) of a body frame in the world:
///   "name", "kind" ("solve" | "record"), "source", "summary": {"lines": [text]},
///   "camera": {"position", "target", "fov" (vertical, degrees)}: the opening view, z up,
///   "bodies": [{"name", "role" ("robot" | "table" | "object" | "obstacle"), "slot" ("L1", "L2"
///      or ""), "carried" (bool: held by the robot), "track" (index into frames.poses),
///      "visual": [shape], "collision": [shape]}],
///      shape: {"type": "box" | "sphere" | "cylinder" | "capsule" | "mesh", "size" (Geometry
///      convention, model/model.h; mesh: scale), "pose" (in the body frame), "color" [r,g,b,a],
///      "mesh": index into "meshes"},
///   "meshes": [{"source", "positions": [9 per triangle, mesh units]}],
///   "frames": {"t": [F], "poses": [track][F × 7 flat] (a static body: 7 numbers)},
///   "task": {"frame": index into bodies of L2 (-1: the world), "rotation": [qw, qx, qy, qz] of
///      L2's task frame F in L2's body frame (a heading turn, solver/movement/task_frames.h),
///      "label", "t": [N], "x": [N × 3] L1's position in F (optimised, or measured), "initial_x" (solve only, with
///      "initial_label"), "mean", "std": [M × 3] μ and √diag Σ of the primitive's position part,
///      "via": {"t": [K], "optimised": [K × 3], "initial": [K × 3]} (empty for a record)}
///      (absent when the primitive has no position part),
///   "clearance": {"t": [N], "values": [N] (null: no pair), "initial" (solve only), "label",
///      "required"},
///   "nodes": [{"name", "t0", "t1"}]: state-chart nodes (a record's phases) over time,
///   "decimation": {"input_frames", "frames", "task_samples"}, "warnings": [text].
/// Frames are decimated to at most `max_frames`, and to at most `max_rate` per second of
/// movement, evenly in time, first and last kept; the page interpolates between them.
#include "service/movement_request.h"

#include <nlohmann/json.hpp>

#include <string>

namespace motif::viewer {

struct ViewOptions {
  std::string request;      ///< request file for a solve result; empty: the shipped one of its name
  int max_frames = 1500;
  double max_rate = 60.0;   ///< frames per second of movement time
  int max_task_samples = 1000;
};

/// Reads INPUT (file or folder) and builds the page data. Throws InputError naming the file
/// and what was expected (not a result, malformed JSON, wrong sizes, NaN, joints that do not
/// match the request's robot, unknown request).
nlohmann::json BuildViewData(const std::string& input, const ViewOptions& options);

/// Page data of a parsed solve result, with the request that produced it. `source` names the
/// result in messages.
nlohmann::json ViewDataFromResult(const nlohmann::json& result, const std::string& source,
                                  const MovementRequest& request, const ViewOptions& options);

/// Page data of a parsed execution record (`motif execute --record`, service/execute.h): the
/// measured joints and object poses over time, L1's executed path in L2's frame in the
/// primitive's μ ± 2σ tube, the measured clearance, the phases as state-chart nodes.
nlohmann::json ViewDataFromRecord(const nlohmann::json& record, const std::string& source,
                                  const MovementRequest& request, const ViewOptions& options);

/// The frame indices kept out of `times` (non-decreasing): evenly in time, at most
/// `max_frames` (≥ 2) and `max_rate` per second, first and last always kept.
std::vector<int> DecimateTimes(const std::vector<double>& times, int max_frames, double max_rate);

}  // namespace motif::viewer
