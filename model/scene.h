#pragma once
/// Scenes: the world around the robot (table, graspable objects, obstacles), read from JSON.
///
/// File format (all lengths in metres, angles in radians):
///   {
///     "name": "stack_left",                       (optional; default: the file's stem)
///     "description": "...",                       (optional)
///     "robot": {"q0": {"joint": value, ...}},      (optional start configuration)
///     "objects": [
///       { "name": "cup_red",
///         "role": "object" | "obstacle" | "table",  (default "object")
///         "shapes": [ {"type": "cylinder", "radius": 0.04, "length": 0.12,
///                      "pose": {"xyz": [0,0,0], "rpy": [0,0,0]}} ],
///                    (at least one; "box": "size": [x,y,z] full extents; "sphere": "radius";
///                     "cylinder"/"capsule": "radius", "length" along local z; all sizes > 0;
///                     "pose" optional, the shape in the object frame)
///         "pose": {"xyz": [x,y,z], "rpy": [r,p,y]}  or {"xyz": [...], "quat": [w,x,y,z]},
///                    (required) pose of the object frame in its parent's frame
///         "parent": "world" | "<another object>",   (default "world")
///         "grasp": {"xyz": [...], "rpy": [...]},     (optional grasp frame in the object frame:
///                    where a hand's <side>_grasp frame goes to hold it; z = approach
///                    direction, y = jaw opening, as in the humanoid)
///         "saliency": 0.0 .. 1.0,                    (default 0)
///         "mass": kg,                                (default 0.2)
///         "symmetry": "none" | "axial" | "spherical" (default "none": shape symmetry about the
///                    object frame, axial = about its z axis; it decides the task frame a
///                    movement relative to this object is learnt in, solver/learning/task_space.h)
///       }, ... ] }
///
/// Poses: "xyz" defaults to 0; "rpy" as in URDF (R = Rz(yaw)·Ry(pitch)·Rx(roll)); "quat" must
/// have norm 1 within 1e-6; neither means no rotation, both is an error. Fields not listed
/// here, duplicate keys, non-finite numbers and duplicate object names are errors; "world" is
/// reserved. The body of an object gets the mass at the centre of its first shape, with that
/// shape's uniform-density inertia, and all shapes as collision geometry.
///
/// Objects are listed parents first or in any order; "parent" may name an object defined
/// later. Every malformed entry raises InputError naming the file, the entry and what was
/// expected (e.g. `scene.json: objects[2] ("tray"): "shapes"[0]: expected "radius" > 0`).
#include <nlohmann/json_fwd.hpp>
#include "model/model.h"

#include <map>
#include <string>
#include <vector>

namespace motif {

/// What an object is for: something to handle, something to keep away from, a support.
/// In the file: "object", "obstacle" or "table".
enum class SceneRole { kObject, kObstacle, kTable };
/// The file's name of a role ("object", "obstacle", "table").
const char* SceneRoleName(SceneRole role);

/// The symmetry an object declares ("symmetry": "none" | "axial" about its z | "spherical").
enum class ObjectSymmetry { kNone, kAxial, kSpherical };

struct SceneObject {
  std::string name;
  SceneRole role = SceneRole::kObject;
  std::vector<Geometry> shapes;       ///< collision shapes in the object frame
  Iso3 X_PO = Iso3::Identity();       ///< pose in the parent's frame
  std::string parent = "world";
  std::optional<Iso3> X_OGrasp;       ///< grasp frame in the object frame
  double saliency = 0.0;
  double mass = 0.2;
  ObjectSymmetry symmetry = ObjectSymmetry::kNone;
};

struct Scene {
  std::string name;
  std::string source;                 ///< file it came from (for messages)
  std::string description;
  std::map<std::string, double> q0;   ///< start configuration by joint name (others: 0)
  std::vector<SceneObject> objects;
};

/// Reads and validates a scene file. Throws InputError (file, entry, expectation).
Scene LoadScene(const std::string& path);
/// Same from JSON text; `source` names it in messages.
Scene ParseScene(const std::string& json_text, const std::string& source);
/// Same from parsed JSON (an inline scene inside a request: no second text round).
Scene ParseScene(const nlohmann::json& root, const std::string& source);

/// Adds every scene object to the model as a body hanging from the world or its parent
/// object through a fixed joint (Body::is_object set, saliency, grasp frame copied).
/// Throws InputError if a name clashes with a robot body or a parent is unknown.
void AddScene(Model& model, const Scene& scene);

/// Start configuration from the scene's q0 (unknown joint names throw InputError); joints
/// not named are 0, clamped into their limits.
Eigen::VectorXd SceneStartConfiguration(const Model& model, const Scene& scene);

/// Directory of the bundled scenes and the path of the default one.
std::string SceneDirectory();
std::string DefaultScenePath();

}  // namespace motif
