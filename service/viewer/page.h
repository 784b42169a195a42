#pragma once
/// The viewer page: one self-contained HTML file (no network, opened from disk).
///
/// The page inlines three.js r111 and its OrbitControls from Debian's libjs-three
/// (/usr/share/javascript/three), the page data (view_data.h) as a JSON script element, and
/// the viewer script (service/viewer/viewer.js). After it has built the scene and drawn its
/// first frames it sets <body data-state="ready" data-frames="N">; an error sets
/// data-state="error" and shows the message (and the title starts with "motif view: error").
/// Address fragment options (joined by &): t=SECONDS (start paused there), play=0,
/// collision=1 (collision geometry on), robot=0 (robot hidden), focus=task (close up on the
/// task path), camera=x,y,z,tx,ty,tz (eye and target in the world).
#include <nlohmann/json.hpp>

#include <string>

namespace motif::viewer {

/// Folder the three.js files are read from.
std::string ThreeDirectory();

/// The page for `data`. Throws InputError if libjs-three's files cannot be read (naming the
/// package to install).
std::string RenderPage(const nlohmann::json& data);

}  // namespace motif::viewer
