#pragma once
/// JSON input with the limits of input_limits.h, for every JSON motif reads (requests,
/// scenes, primitives, DDS payloads).
///
/// One pass of nlohmann's SAX parser builds the document and checks, as it goes: nesting
/// depth ≤ limits::kMaxJsonDepth, every number finite with |x| ≤ limits::kMaxJsonNumber
/// (integers: the signed 64-bit range), number literals ≤ limits::kMaxNumberLiteral
/// characters, each key at most once per object. Every error is an InputError that starts with
/// `source` and the path of the value, e.g.
///   `scene.json: objects[1] ("cup"): "pose": "xyz"[2]: malformed JSON near line 3, column 40: number overflow ...`
///   `request.json: "solver": "options": nesting deeper than the limit of 64 levels`
/// The parser keeps no recursion of its own, so depth is bounded by the limit alone, and the
/// resulting document is shallow enough for nlohmann's recursive dump and destructor.
#include <nlohmann/json.hpp>

#include <string>

namespace motif {

/// Parses `text`; throws InputError("<source>: <path>: <what>").
nlohmann::json ParseJson(const std::string& text, const std::string& source);

/// ReadInputFile (safe_io.h) + ParseJson; `what` names the file in messages ("scene file").
nlohmann::json LoadJsonFile(const std::string& path, const std::string& what);

/// Nesting depth of a document (a scalar: 0, [] or {}: 1), computed without recursion: for
/// documents that did not come through ParseJson (e.g. built by a DDS front end).
int JsonDepth(const nlohmann::json& j);

}  // namespace motif
