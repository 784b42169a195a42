#pragma once
// Parts shared by the page-data builders of view_data.cc (solve results) and
// record_view.cc (execution records): reading JSON with messages that name the field, the
// drawn bodies and their shapes, pose tracks, the opening camera. Internal to the viewer.
#include "model/model.h"
#include "service/movement_request.h"

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <vector>

namespace motif::viewer::parts {

using json = nlohmann::json;

/// v rounded to a multiple of 10^-digits (short JSON text), -0 as 0.
double Round(double v, int digits);
/// Appends [x, y, z, qw, qx, qy, qz] (0.1 mm, 1e-5; qw ≥ 0).
void AppendPose(const Iso3& X, json& out);
json PoseJson(const Iso3& X);
/// Fixed-point text of v ("–" if not finite).
std::string FixedText(double v, int digits);
/// Pose from 7 numbers [x, y, z, qw, qx, qy, qz]; InputError (naming `where`) unless finite
/// with a unit quaternion (within 1e-3).
Iso3 PoseFrom(const json& j, const std::string& where);

std::string Where(const std::string& source, const std::string& field);
const json& Field(const json& j, const char* key, const std::string& where);
/// Finite numbers (null allowed as NaN when allow_null).
std::vector<double> Numbers(const json& j, const std::string& where, bool allow_null = false);
/// `rows` (< 0: any) arrays of `cols` (< 0: as the first) finite numbers.
Eigen::MatrixXd Rows(const json& j, int rows, int cols, const std::string& where);
std::vector<std::string> Strings(const json& j, const std::string& where);
std::string Join(const std::vector<std::string>& v, std::size_t limit = 8);
/// Times: at least 2, finite, non-decreasing.
std::vector<double> Times(const json& j, const std::string& where);
/// The first three columns of the given rows, rounded.
json Rows3(const Eigen::MatrixXd& m, const std::vector<int>& rows, int digits = 4);
/// The given entries, rounded; NaN as null.
json Pick(const std::vector<double>& v, const std::vector<int>& rows, int digits);
json ReadJsonFile(const std::string& path);
/// InputError unless `joints` are the model's coordinates in order.
void CheckJoints(const Model& model, const std::vector<std::string>& joints, const std::string& where,
                 const std::string& request_source);

/// The URDF of a request's robot (a description's "urdf", or the URDF itself).
std::string RobotUrdfPath(const MovementRequest& request);

/// The bodies the page draws: every body with visual or collision geometry, and L2.
struct DrawnScene {
  json bodies = json::array();  ///< page "bodies" entries (without "track")
  std::vector<int> body;        ///< model body index of each entry
  int l2_entry = -1;            ///< entry of L2, -1 if L2 is the world
  json meshes = json::array();
  std::vector<std::string> warnings;
};
/// `carried(b)`: whether object body b is carried by the robot (at some time).
DrawnScene DrawScene(const Model& model, const MovementRequest& request, int l1, int l2,
                     const std::function<bool(int)>& carried);

/// Pose tracks from X[entry][frame]: 7 numbers for a body that never moves, else 7 per
/// frame. Sets every entry's "track"; returns frames.poses.
json Tracks(const std::vector<std::vector<Iso3>>& X, json& bodies);

/// The opening view: from the front left, above, framing the robot at the first frame and
/// the objects (not the table's legs) over all frames.
json OpeningCamera(const Model& model, const MovementRequest& request, const DrawnScene& scene,
                   const std::vector<std::vector<Iso3>>& X);

}  // namespace motif::viewer::parts
