#pragma once
/// Segmentation of a continuous recording into demonstrations by the objects' motion.
///
/// Motion speed of one object at sample i, over a window of ±window/2 seconds (the window is
/// cut at recording gaps):
///
///     s_i = |p(t_b) − p(t_a)| / (t_b − t_a)  +  rho · angle(q(t_a)⁻¹ q(t_b)) / (t_b − t_a)
///
/// with a, b the first and last samples in [t_i − window/2, t_i + window/2]: linear speed
/// (m/s) plus the angular speed (rad/s) scaled by the radius `rho` (m), so that a pure
/// rotation of the object counts as motion. The differencing window is what keeps sensor
/// noise (σ ≈ 1 mm per sample) from looking like motion: noise speed ≈ √2 σ / window.
///
/// Per object, a movement starts when s rises above `onset_speed` and ends when it falls
/// below `offset_speed` (< onset_speed: the hysteresis keeps a noisy speed near a single
/// threshold from chopping a movement into pieces); its start is then moved back to where s
/// last rose above `offset_speed`, so the slow first part of a bell-shaped speed profile is
/// kept. A gap of more than `max_gap` seconds between consecutive samples ends a movement
/// (the object was not seen). Movements of all segmented objects are merged where they
/// overlap or are less than `merge_gap` apart; a merged movement shorter than
/// `min_duration` is dropped. Each remaining interval, widened by `padding` on both sides
/// (within the recording's time span), becomes one demonstration holding the samples of
/// every object inside it.
#include "solver/learning/demonstrations.h"

#include <string>
#include <utility>
#include <vector>

namespace motif::learning {

struct SegmentationOptions {
  double onset_speed = 0.05;   ///< m/s: a movement starts above this speed
  double offset_speed = 0.02;  ///< m/s: and ends below this one (hysteresis)
  double min_duration = 0.3;   ///< s: shorter movements are dropped (bumps, sensor glitches)
  double window = 0.1;         ///< s: differencing window of the speed estimate
  double rho = 0.05;           ///< m: radius that converts angular speed to m/s
  double max_gap = 0.25;       ///< s: a larger time step between samples ends a movement
  double merge_gap = 0.1;      ///< s: movements of different objects closer than this are one
  double padding = 0.0;        ///< s: widen each segment by this on both sides
};

/// Speed s_i (see above) of a track at each of its samples, m/s. Size = track.size();
/// 0 for a single-sample track.
std::vector<double> MotionSpeed(const Track& track, const SegmentationOptions& options = {});

/// Time intervals [t_begin, t_end] of the movements of the named objects (all objects if
/// `objects` is empty) in a recording, in time order.
std::vector<std::pair<double, double>> FindMovements(const Demonstration& recording,
                                                     const std::vector<std::string>& objects,
                                                     const SegmentationOptions& options = {});

/// Cuts a recording into demonstrations labelled "<label>.1", "<label>.2", ... (or "1", "2",
/// ... for an unlabelled recording), one per movement found by FindMovements; each keeps the
/// source lines of its samples and its first line.
std::vector<Demonstration> SegmentRecording(const Demonstration& recording, const std::vector<std::string>& objects,
                                            const SegmentationOptions& options = {});

}  // namespace motif::learning
