#include "service/viewer/page.h"

#include "model/error.h"

#include <fstream>
#include <sstream>

namespace motif::viewer {

extern const char kPageHtml[];
extern const char kViewerJs[];

namespace {

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError("cannot read '" + path + "': motif view inlines three.js from Debian's libjs-three "
                     "(apt-get install libjs-three, or bash .ci/setup)");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Script text ends at the first "</script" (and "<!--" changes how it is parsed). In JSON a
// '<' only occurs inside strings, where "\u003c" means the same; in our scripts and three.js
// such sequences can only be inside string literals, where "<\/" means the same.
std::string JsonScriptSafe(const std::string& json_text) {
  std::string out;
  out.reserve(json_text.size());
  for (char c : json_text) {
    if (c == '<') out += "\\u003c";
    else out += c;
  }
  return out;
}

std::string JsScriptSafe(std::string text) {
  for (std::size_t at = text.find("</script"); at != std::string::npos; at = text.find("</script", at + 3))
    text.replace(at, 2, "<\\/");
  return text;
}

// Replaces the first `marker` at or after `from`; returns where the inserted text ends, so
// later markers are never looked for inside inserted text.
std::size_t ReplaceAt(std::string& text, std::size_t from, const std::string& marker, const std::string& with) {
  const std::size_t at = text.find(marker, from);
  if (at == std::string::npos) throw std::logic_error("viewer page template lacks " + marker);
  text.replace(at, marker.size(), with);
  return at + with.size();
}

std::string EscapeHtml(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace

std::string ThreeDirectory() { return MOTIF_THREE_DIR; }

std::string RenderPage(const nlohmann::json& data) {
  const std::string three = ReadText(ThreeDirectory() + "/three.min.js");
  const std::string orbit = ReadText(ThreeDirectory() + "/examples/js/controls/OrbitControls.js");
  std::string page = kPageHtml;
  // The markers stand in this order in page.html.
  std::size_t at = ReplaceAt(page, 0, "@TITLE@", EscapeHtml("motif view: " + data.value("name", std::string("movement"))));
  at = ReplaceAt(page, at, "@THREE_JS@", JsScriptSafe(three));
  at = ReplaceAt(page, at, "@ORBIT_JS@", JsScriptSafe(orbit));
  at = ReplaceAt(page, at, "@DATA_JSON@", JsonScriptSafe(data.dump()));
  ReplaceAt(page, at, "@VIEWER_JS@", JsScriptSafe(kViewerJs));
  return page;
}

}  // namespace motif::viewer
