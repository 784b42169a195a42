#pragma once
/// Robot description: what the movement layer needs to know about a robot beyond its URDF,
/// as data (one file per robot; the bundled humanoid's is model/assets/robots/humanoid.json).
///
/// File format (JSON object; unknown fields are an error; paths relative to the file):
///   "format":        "motif.robot/1"                                     (required)
///   "name":          text                                                 (default: file stem)
///   "urdf":          path of the URDF (required); "${MOTIF_SHARED_DIR}/…" is the shared folder
///                    beside the checkout (environment variable MOTIF_SHARED_DIR, else the build's)
///   "hands":         [{"name": "left", "grasp_frame": "<body>", "reach": "pose"}, …] (at least
///                    one; the first is the default hand; "grasp_frame" is the body whose frame
///                    goes onto an object's grasp frame: z = approach direction, y = jaw opening;
///                    "reach" says how the preparatory reach does that: "pose" (default: position
///                    and orientation, 6-D) or "position_axis" (position and the approach axis z
///                    onto the object grasp frame's z, 4-D: the turn about z is left free, for
///                    arms with fewer than six joints, such as Unitree H1's 4-DOF arms)
///   "frames":        [{"name": "<new body>", "parent": "<body>", "xyz": [x, y, z],
///                    "rpy": [r, p, y]}, …]  fixed frames added to the URDF's tree (no mass, no
///                    shapes), e.g. a grasp point at the end of an arm that has no hand link;
///                    hands, the head camera and ignored pairs may name them
///   "head_camera":   "<body>"   the camera frame the gaze task points at L1 (optional)
///   "base_joints":   ["<joint>", …] the joints of a mobile or floating base (optional; for
///                    reports and requests that lock the base)
///   "joint_weights": {"<joint>": w > 0}  IK metric W (joints not named: 1)
///   "locked_joints": ["<joint>", …]  never move (held at their start value), e.g. legs
///   "ignored_pairs": [["<body>", "<body or *>"], …]  collision pairs never checked
///   "rest_posture":  {"<joint>": value}  start posture below the scene's "robot": "q0"
///   "joint_groups":  {"<group>": ["<joint>", …]}  for the joint-limit margins of a result
///                    (joints in no group: group "other")
///
/// The description is checked against its URDF when the robot is loaded (LoadRobot): every
/// body and joint it names must exist (InputError naming the file, field and name).
#include "model/model.h"

#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace motif::movement {

/// How the preparatory reach puts a hand's grasp frame onto an object's grasp frame.
enum class HandReach {
  kPose,          ///< position and orientation (6-D)
  kPositionAxis,  ///< position and the approach axis z (4-D: the turn about z is free)
};
/// "pose", "position_axis"; and back (InputError naming the valid ones and `where`).
const char* HandReachName(HandReach reach);
HandReach ParseHandReach(const std::string& name, const std::string& where);

struct HandDescription {
  std::string name;         ///< what requests call it ("left", "right", …)
  std::string grasp_frame;  ///< body of the URDF (or of "frames")
  HandReach reach = HandReach::kPose;
};

/// A fixed frame added to the URDF's tree: body `name` hanging from `parent` at X_PF.
struct FrameDescription {
  std::string name, parent;
  Iso3 X_PF = Iso3::Identity();
};

struct RobotDescription {
  std::string name;
  std::string source;                                  ///< file it came from (for messages)
  std::string urdf;                                    ///< URDF path (resolved)
  std::vector<HandDescription> hands;                  ///< first: the default hand
  std::vector<FrameDescription> frames;                ///< added to the URDF model at load
  std::string head_camera;                             ///< empty: no gaze task
  std::vector<std::string> base_joints;
  std::map<std::string, double> joint_weights;
  std::vector<std::string> locked_joints;
  std::vector<std::pair<std::string, std::string>> ignored_pairs;
  std::map<std::string, double> rest_posture;
  std::vector<std::pair<std::string, std::vector<std::string>>> joint_groups;

  /// The hand named `name`, or nullptr.
  const HandDescription* FindHand(const std::string& name) const;
};

/// Parses a description; `base_dir` resolves "urdf". Throws InputError naming `source` and the field.
RobotDescription ParseRobotDescription(const std::string& json_text, const std::string& source,
                                       const std::string& base_dir);
/// Reads a description file. Throws InputError if it cannot be read or is invalid.
RobotDescription LoadRobotDescription(const std::string& path);
/// A description of a bare URDF: no hands, no camera (requests then name hands by body).
RobotDescription BareDescription(const std::string& urdf_path);
/// The bundled humanoid's description (model/assets/robots/humanoid.json).
std::string DefaultRobotDescriptionPath();

/// A robot loaded once and shared read-only by every movement built on it: the URDF model
/// (without any scene) and its description, checked against each other.
struct Robot {
  RobotDescription description;
  Model model;
  Eigen::VectorXd joint_weights;  ///< IK metric W diagonal (nq), locked joints excluded
  std::vector<int> locked;        ///< coordinates of the locked joints
  std::vector<std::string> group_names;  ///< joint groups (the description's, then "other")
  std::vector<int> group_of;      ///< nq: index into group_names

  /// Grasp-frame body of a hand name of the description or, failing that, of a body of the
  /// URDF; throws InputError naming the hands and the robot.
  int HandBody(const std::string& hand_or_body) const;
  /// Coordinate index of a joint; throws InputError naming `what` and the robot.
  int Joint(const std::string& name, const std::string& what) const;
};

/// Loads the URDF of `description`, adds its frames and checks the description's names against it.
std::shared_ptr<const Robot> LoadRobot(RobotDescription description);
/// From a description file (.json) or a bare URDF (anything else).
std::shared_ptr<const Robot> LoadRobot(const std::string& path);

}  // namespace motif::movement
