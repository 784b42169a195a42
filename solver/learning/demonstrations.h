#pragma once
/// Demonstrations: time series of object poses, read from and written to CSV.
///
/// File format (text, comma separated, one header line, then one row per object pose per
/// time sample):
///
///     demo,t,object,px,py,pz,qw,qx,qy,qz
///     0,0.00,cup_red,0.30,0.20,0.76,1,0,0,0
///     0,0.00,cup_blue,0.35,-0.05,0.76,1,0,0,0
///     ...
///
///   demo   label of the demonstration the row belongs to (any text without a comma); the
///          column is optional: without it the whole file is one continuous recording
///   t      time in seconds (finite; strictly increasing per demonstration and object)
///   object name of the observed object
///   px..pz position of the object frame in the world frame W, metres (p_WO)
///   qw..qz orientation of the object frame in W as a unit quaternion, w first (R_WO);
///          the norm must be within kQuaternionTolerance of 1 and is renormalised
///
/// Columns are found by their header names, in any order; extra columns are ignored. Blank
/// lines and lines starting with '#' are skipped. Every problem raises motif::InputError
/// naming the source, the line and what was expected.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <map>
#include <string>
#include <vector>

namespace motif::learning {

/// Accepted deviation of a quaternion's norm from 1 in an input file.
inline constexpr double kQuaternionTolerance = 1e-3;

/// Samples of one object: t[i] (s), p_WO[i] (m), q_WO[i] (unit), line[i] = source line (1-based,
/// 0 if not read from a file). All vectors have the same length; t is strictly increasing.
struct Track {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> p;
  std::vector<Eigen::Quaterniond> q;
  std::vector<int> line;

  int size() const { return static_cast<int>(t.size()); }
  bool empty() const { return t.empty(); }
  void Add(double time, const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation, int source_line = 0);
  /// Pose at time `time` (clamped into [t.front(), t.back()]): positions interpolated
  /// linearly, orientations by slerp between the neighbouring samples. Precondition: !empty().
  Eigen::Isometry3d PoseAt(double time) const;
};

/// One demonstration (or one continuous recording): a track per observed object.
struct Demonstration {
  std::string label;                     ///< the `demo` column's value ("" if absent)
  std::map<std::string, Track> objects;  ///< by object name
  int first_line = 0;                    ///< first source line of the demonstration

  /// Time span over all objects (s); 0 for an empty demonstration.
  double StartTime() const;
  double EndTime() const;
  /// Track of `name`; throws InputError naming the object and the demonstration if absent.
  const Track& Object(const std::string& name, const std::string& source) const;
};

struct DemonstrationSet {
  std::string source;                    ///< file name for messages
  bool has_demo_column = true;           ///< false: the file was one continuous recording
  std::vector<Demonstration> demos;      ///< in order of first appearance in the file

  /// Names of all objects seen in any demonstration, sorted.
  std::vector<std::string> ObjectNames() const;
  /// Throws InputError if `name` was never observed (message lists the known names; `option`
  /// names where the name came from, e.g. "--l1").
  void RequireObject(const std::string& name, const std::string& option) const;
};

/// Parses CSV text; `source` names it in messages. Throws InputError (source:line: ...).
DemonstrationSet ParseDemonstrations(const std::string& csv_text, const std::string& source);
/// Reads a CSV file; throws InputError if it cannot be read or is malformed.
DemonstrationSet LoadDemonstrations(const std::string& path);

/// CSV text of a set (with the demo column unless set.has_demo_column is false; rows ordered
/// by demonstration, then time, then object name; 9 significant digits, enough for µm and
/// 1e-8 quaternion accuracy).
std::string FormatDemonstrations(const DemonstrationSet& set);
/// Writes FormatDemonstrations(set) to `path`; throws InputError if it cannot be written.
void SaveDemonstrations(const DemonstrationSet& set, const std::string& path);

}  // namespace motif::learning
