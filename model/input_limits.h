#pragma once
/// The input limits of motif: one table, enforced while parsing.
///
/// Every input — request, scene, URDF, demonstration CSV, primitive, command-line option —
/// is checked against these limits as it is read. A breach is an InputError that names the
/// file (or option), the field and the limit (exit status 2 on the command line; an "invalid
/// input" reply on a server). The limits are far above anything a real robot, scene or
/// demonstration needs; they exist so that no input crashes, hangs or exhausts memory.
///
/// | what                                   | limit                                       | where checked |
/// |----------------------------------------|---------------------------------------------|---------------|
/// | input file                             | regular file (no FIFO, device, directory), ≤ kMaxFileBytes = 64 MiB | ReadInputFile (safe_io.h) |
/// | JSON nesting (request, scene, primitive)| ≤ kMaxJsonDepth = 64 levels                | ParseJson (json_input.h) |
/// | JSON number                            | finite, |x| ≤ kMaxJsonNumber = 1e15; integers in the signed 64-bit range; literal ≤ 64 characters | ParseJson |
/// | JSON keys                              | each key once per object                    | ParseJson |
/// | coordinates (positions, translations, rpy angles; scene, URDF, CSV, primitive means) | |x| ≤ kMaxCoordinate = 1e3 (m or rad) | each parser |
/// | shape sizes (box extents, radius, length; scene and URDF) | kMinShapeSize = 1e-6 m ≤ size ≤ kMaxShapeSize = 1e3 m | scene.cc, urdf.cc |
/// | mesh scale (URDF)                      | 3 numbers in [1e-6, 1e3]                    | urdf.cc |
/// | mass (URDF: ≥ 0; scene: > 0)           | ≤ kMaxMass = 1e6 kg                         | scene.cc, urdf.cc |
/// | inertia (URDF)                         | symmetric positive semi-definite, |I_ij| ≤ kMaxInertia = 1e6 kg m² | urdf.cc |
/// | joint limits (URDF)                    | lower ≤ upper, |limit| ≤ kMaxJointRange = 1e3; velocity, effort in [0, kMaxJointRate = 1e9] | urdf.cc |
/// | joints per URDF                        | ≤ kMaxJoints = 1000 (links ≤ 1001)          | urdf.cc |
/// | scene objects; shapes per object       | ≤ kMaxSceneObjects = 1000; ≤ kMaxShapesPerObject = 64 | scene.cc |
/// | demonstration CSV                      | ≤ kMaxCsvRows = 2 000 000 rows; |t| ≤ kMaxTime = 1e6 s | demonstrations.cc |
/// | primitive                              | steps ≤ kMaxPrimitiveSteps = 10 000; GMM components ≤ kMaxComponents = 50; duration in [kMinDuration, kMaxDuration] = [1e-3, 600] s; covariance entries ≤ kMaxVariance = 1e6 | primitive.cc |
/// | `motif demos`                          | --rate ≤ kMaxSampleRate = 1000 Hz, --duration ≤ kMaxDuration, --count ≤ kMaxDemonstrations = 1000, count·rate·duration ≤ kMaxDemoSamples = 2 000 000 samples | demos.cc |
/// | `motif learn`                          | --steps ≤ kMaxLearnSteps = 1000; --components, --max-components ≤ kMaxComponents | learn.cc |
/// | `motif kin`                            | --repeat ≤ kMaxRepeat = 1 000 000           | kin.cc |
/// | request: via-points, steps (duration/dt), iterations, time limit | see service/movement_request.h | movement_request.cc |
/// | backend options (Ipopt, NLopt)         | the allow-list of solver/optim/backend.h    | backends |
#include <cstddef>
#include <cstdint>

namespace motif::limits {

// Files and JSON.
inline constexpr std::size_t kMaxFileBytes = std::size_t{64} << 20;
inline constexpr int kMaxJsonDepth = 64;
inline constexpr double kMaxJsonNumber = 1e15;
inline constexpr std::size_t kMaxNumberLiteral = 64;

// Geometry and physics (scenes, URDFs, demonstrations, primitives).
inline constexpr double kMaxCoordinate = 1e3;
inline constexpr double kMinShapeSize = 1e-6;
inline constexpr double kMaxShapeSize = 1e3;
inline constexpr double kMaxMass = 1e6;
inline constexpr double kMaxInertia = 1e6;
inline constexpr double kMaxJointRange = 1e3;
inline constexpr double kMaxJointRate = 1e9;

// Counts.
inline constexpr int kMaxJoints = 1000;
inline constexpr int kMaxSceneObjects = 1000;
inline constexpr int kMaxShapesPerObject = 64;
inline constexpr long kMaxCsvRows = 2'000'000;
inline constexpr double kMaxTime = 1e6;

// Learning and primitives.
inline constexpr int kMaxPrimitiveSteps = 10'000;
inline constexpr int kMaxComponents = 50;
inline constexpr double kMinDuration = 1e-3;
inline constexpr double kMaxDuration = 600.0;
inline constexpr double kMaxVariance = 1e6;
inline constexpr int kMaxLearnSteps = 1000;

// Command-line options.
inline constexpr double kMaxSampleRate = 1000.0;
inline constexpr int kMaxDemonstrations = 1000;
inline constexpr double kMaxDemoSamples = 2e6;
inline constexpr long kMaxRepeat = 1'000'000;

}  // namespace motif::limits
