#include "solver/learning/segmentation.h"

#include <algorithm>
#include <cmath>

namespace motif::learning {

std::vector<double> MotionSpeed(const Track& track, const SegmentationOptions& options) {
  const int n = track.size();
  std::vector<double> speed(n, 0.0);
  const double half = 0.5 * options.window;
  for (int i = 0; i < n; ++i) {
    int a = i, b = i;
    while (a > 0 && track.t[i] - track.t[a - 1] <= half && track.t[a] - track.t[a - 1] <= options.max_gap) --a;
    while (b + 1 < n && track.t[b + 1] - track.t[i] <= half && track.t[b + 1] - track.t[b] <= options.max_gap) ++b;
    // A window holding one sample (sparse data): use the nearest neighbour not across a gap.
    if (a == b) {
      if (b + 1 < n && track.t[b + 1] - track.t[b] <= options.max_gap) ++b;
      else if (a > 0 && track.t[a] - track.t[a - 1] <= options.max_gap) --a;
      else continue;
    }
    const double dt = track.t[b] - track.t[a];
    const double linear = (track.p[b] - track.p[a]).norm() / dt;
    const double angular = track.q[a].angularDistance(track.q[b]) / dt;
    speed[i] = linear + options.rho * angular;
  }
  return speed;
}

namespace {

using Interval = std::pair<double, double>;

std::vector<Interval> TrackMovements(const Track& track, const SegmentationOptions& o) {
  const std::vector<double> s = MotionSpeed(track, o);
  std::vector<Interval> out;
  bool moving = false;
  int rise = -1;   // last sample where the speed rose above offset_speed (while at rest)
  int start = 0;
  for (int i = 0; i < track.size(); ++i) {
    const bool gap = i > 0 && track.t[i] - track.t[i - 1] > o.max_gap;
    if (gap) {
      if (moving) out.emplace_back(track.t[start], track.t[i - 1]);
      moving = false;
      rise = -1;
    }
    if (!moving) {
      if (s[i] < o.offset_speed) {
        rise = -1;
      } else if (rise < 0) {
        rise = i;
      }
      if (s[i] > o.onset_speed) {
        moving = true;
        start = rise >= 0 ? rise : i;
      }
    } else if (s[i] < o.offset_speed) {
      out.emplace_back(track.t[start], track.t[i]);
      moving = false;
      rise = -1;
    }
  }
  if (moving) out.emplace_back(track.t[start], track.t.back());
  return out;
}

}  // namespace

std::vector<std::pair<double, double>> FindMovements(const Demonstration& recording,
                                                     const std::vector<std::string>& objects,
                                                     const SegmentationOptions& options) {
  std::vector<Interval> all;
  for (const auto& [name, track] : recording.objects) {
    if (!objects.empty() && std::find(objects.begin(), objects.end(), name) == objects.end()) continue;
    const std::vector<Interval> m = TrackMovements(track, options);
    all.insert(all.end(), m.begin(), m.end());
  }
  std::sort(all.begin(), all.end());
  std::vector<Interval> merged;
  for (const Interval& iv : all) {
    if (!merged.empty() && iv.first <= merged.back().second + options.merge_gap)
      merged.back().second = std::max(merged.back().second, iv.second);
    else
      merged.push_back(iv);
  }
  std::vector<Interval> out;
  const double t0 = recording.StartTime(), t1 = recording.EndTime();
  for (const Interval& iv : merged) {
    if (iv.second - iv.first < options.min_duration) continue;
    out.emplace_back(std::max(t0, iv.first - options.padding), std::min(t1, iv.second + options.padding));
  }
  return out;
}

std::vector<Demonstration> SegmentRecording(const Demonstration& recording, const std::vector<std::string>& objects,
                                            const SegmentationOptions& options) {
  std::vector<Demonstration> demos;
  int k = 0;
  for (const auto& [begin, end] : FindMovements(recording, objects, options)) {
    Demonstration d;
    ++k;
    d.label = recording.label.empty() ? std::to_string(k) : recording.label + "." + std::to_string(k);
    d.first_line = 0;
    for (const auto& [name, track] : recording.objects) {
      Track& cut = d.objects[name];
      for (int i = 0; i < track.size(); ++i) {
        if (track.t[i] < begin || track.t[i] > end) continue;
        cut.Add(track.t[i], track.p[i], track.q[i], track.line[i]);
        if (track.line[i] > 0 && (d.first_line == 0 || track.line[i] < d.first_line)) d.first_line = track.line[i];
      }
      // An object seen only outside the movement (e.g. a static one observed once) keeps its
      // pose at the start of the movement.
      if (cut.empty() && !track.empty()) {
        const Eigen::Isometry3d X = track.PoseAt(begin);
        cut.Add(begin, X.translation(), Eigen::Quaterniond(X.linear()), 0);
      }
    }
    demos.push_back(std::move(d));
  }
  return demos;
}

}  // namespace motif::learning
