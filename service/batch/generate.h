#pragma once
/// `motif bench-gen`: seeded request sets for one scene, so that solver variants are compared
/// on many problems rather than one.
///
/// Problem i (0-based) of seed S draws from its own std::mt19937(S·1000003 + i), so problem i is
/// the same whatever the count. Variations, each uniform in the range given (the defaults of
/// GenerateOptions; every range is written to DIR/generation.json):
///   - L1 and L2 (the two most salient objects) and every other non-table object that is not an
///     obstacle: position x, y ± 0.04 m (`object_xy`);
///   - every object of role "obstacle": position x, y ± 0.03 m (`obstacle_xy`), yaw ± 0.35 rad
///     (`obstacle_yaw`, about the vertical through its frame), size × [0.8, 1.2] (`obstacle_scale`;
///     horizontal extents and height drawn separately: a box's "size", a cylinder's or capsule's
///     radius and length, a sphere's radius; the shape's offset in z scales with the height, so
///     it still stands on the table);
///   - start posture: every revolute joint of the robot ± 0.1 rad (`posture`) about the scene's
///     q0 (0 when not named), clipped into its limits; the preparatory reach starts from there.
/// A draw is rejected and redrawn (up to 50 times) when two non-table objects come closer than
/// 1 cm (horizontal bounding circles) or the request cannot be built (e.g. the preparatory reach
/// does not reach); generation.json records the draws used per problem.
///
/// Output: DIR/<request name>_<iii>.json (inline scene, the template's other settings, "seed"
/// = the problem's seed), DIR/<primitive file name> (a copy of the template's primitive, so
/// DIR is self-contained), DIR/generation.json.
#include <nlohmann/json.hpp>

#include <random>
#include <string>
#include <vector>

namespace motif {
class Model;
}

namespace motif::batch {

struct GenerateOptions {
  std::string scene;      ///< scene file
  std::string request;    ///< template request; empty: the shipped request that uses `scene`
  int count = 100;
  long long seed = 1;
  std::string out;        ///< directory (created)
  double object_xy = 0.04, obstacle_xy = 0.03, obstacle_yaw = 0.35;
  double obstacle_scale_lo = 0.8, obstacle_scale_hi = 1.2, posture = 0.1;
  int max_attempts = 50;
};

/// One draw of the variations above from `rng` applied to a scene's JSON (`robot`: the model
/// whose revolute joints get the posture variation); `record` (if not null) receives what was
/// drawn. Used by `motif bench-gen` and `motif experiment --sweep` (service/experiment.h).
nlohmann::json DrawSceneVariation(const nlohmann::json& base_scene, const Model& robot, const GenerateOptions& options,
                                  std::mt19937& rng, nlohmann::json* record = nullptr);
/// Two non-table world objects of a scene's JSON closer than 1 cm (horizontal bounding
/// circles): "a / b", else "".
std::string SceneOverlap(const nlohmann::json& scene);

/// Writes the request set; returns the request files written. Throws InputError for a bad
/// scene or template, a scene without a template, or a problem with no valid draw.
std::vector<std::string> GenerateRequests(const GenerateOptions& options);

}  // namespace motif::batch
