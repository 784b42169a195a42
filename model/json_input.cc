// JSON input with limits: a SAX handler that builds the DOM, tracks where it is (for the
// messages) and enforces the limits of input_limits.h while parsing.
#include "model/json_input.h"

#include "model/error.h"
#include "model/input_limits.h"
#include "model/safe_io.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>
#include <vector>

namespace motif {
namespace {

using Json = nlohmann::json;

std::string Quote(const std::string& s) { return "\"" + s + "\""; }

std::string Short(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

class LimitedBuilder : public nlohmann::json_sax<Json> {
 public:
  explicit LimitedBuilder(const std::string& text) : text_(text) {}

  const std::string& error() const { return error_; }
  Json& root() { return root_; }

  bool null() override { return Add(Json(nullptr)); }
  bool boolean(bool b) override { return Add(Json(b)); }
  bool number_integer(number_integer_t v) override { return Add(Json(v)); }
  bool number_unsigned(number_unsigned_t v) override {
    if (v > static_cast<number_unsigned_t>(std::numeric_limits<std::int64_t>::max()))
      return Fail("integer " + std::to_string(v) + " is outside the signed 64-bit range");
    return Add(Json(v));
  }
  bool number_float(number_float_t v, const string_t& literal) override {
    if (literal.size() > limits::kMaxNumberLiteral)
      return Fail("number literal of " + std::to_string(literal.size()) + " characters, longer than the limit of " +
                  std::to_string(limits::kMaxNumberLiteral));
    if (!std::isfinite(v) || std::abs(v) > limits::kMaxJsonNumber)
      return Fail("number " + literal.substr(0, 24) + " is outside the limit |x| <= " + Short(limits::kMaxJsonNumber));
    return Add(Json(v));
  }
  bool string(string_t& s) override {
    // Remember the "name" of array entries (objects[i]) for the messages.
    if (frames_.size() >= 2 && !frames_.back().is_array && frames_.back().key == "name" &&
        frames_[frames_.size() - 2].is_array)
      frames_.back().name = s;
    return Add(Json(std::move(s)));
  }
  bool binary(binary_t&) override { return Fail("binary values are not JSON"); }
  bool start_object(std::size_t) override { return Open(Json::object(), false); }
  bool key(string_t& k) override {
    Frame& f = frames_.back();
    f.key = k;
    if (f.value->contains(k)) return Fail("duplicate key (each key may appear once per object)");
    return true;
  }
  bool end_object() override { return Close(); }
  bool start_array(std::size_t) override { return Open(Json::array(), true); }
  bool end_array() override { return Close(); }
  bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception& ex) override {
    if (!error_.empty()) return false;  // our own error stopped the parse
    std::string what = ex.what();
    // nlohmann prefixes "[json.exception.parse_error.101] "; keep the plain sentence.
    if (const auto close = what.find("] "); what.rfind("[json.exception.", 0) == 0 && close != std::string::npos)
      what = what.substr(close + 2);
    int line = 1, column = 1;
    for (std::size_t i = 0; i + 1 < position && i < text_.size(); ++i) {
      if (text_[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    const std::string path = Path();
    error_ = path.empty() ? std::string() : path + ": ";
    // Syntax errors carry nlohmann's own "at line L, column C"; others (number overflow) do not.
    if (what.find(" at line ") != std::string::npos)
      error_ += "malformed JSON: " + what;
    else
      error_ += "malformed JSON near line " + std::to_string(line) + ", column " + std::to_string(column) + ": " + what;
    return false;
  }

 private:
  struct Frame {
    Json* value = nullptr;
    bool is_array = false;
    std::size_t index = 0;  // arrays: index of the element being read
    std::string key;        // objects: the current key
    std::string name;       // objects: their "name", once read
  };

  bool Fail(const std::string& what) {
    const std::string path = Path();
    error_ = (path.empty() ? std::string() : path + ": ") + what;
    return false;
  }

  // Places `v` at the current position; returns where it went.
  Json* Place(Json&& v) {
    if (frames_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    Frame& f = frames_.back();
    if (f.is_array) {
      f.value->push_back(std::move(v));
      return &f.value->back();
    }
    Json& slot = (*f.value)[f.key];
    slot = std::move(v);
    return &slot;
  }

  // A scalar or a closed container completed one element of the enclosing array, or the
  // value of the enclosing object's current key.
  void Completed() {
    if (frames_.empty()) return;
    if (frames_.back().is_array)
      ++frames_.back().index;
    else
      frames_.back().key.clear();
  }

  bool Add(Json&& v) {
    Place(std::move(v));
    Completed();
    return true;
  }

  bool Open(Json&& container, bool is_array) {
    if (static_cast<int>(frames_.size()) >= limits::kMaxJsonDepth)
      return Fail("nesting deeper than the limit of " + std::to_string(limits::kMaxJsonDepth) + " levels");
    Frame f;
    f.value = Place(std::move(container));
    f.is_array = is_array;
    frames_.push_back(std::move(f));
    return true;
  }

  bool Close() {
    frames_.pop_back();
    Completed();
    return true;
  }

  // objects[2] ("tray"): "shapes"[0]: "radius"
  std::string Path() const {
    std::string out;
    for (std::size_t d = 0; d < frames_.size(); ++d) {
      const Frame& f = frames_[d];
      if (f.is_array) {
        out.append("[").append(std::to_string(f.index)).append("]");
      } else {
        if (!f.name.empty()) out.append(" (").append(Quote(f.name)).append(")");
        if (f.key.empty()) continue;
        if (!out.empty()) out.append(": ");
        out.append(d == 0 ? f.key : Quote(f.key));
      }
    }
    return out;
  }

  const std::string& text_;
  Json root_;
  std::vector<Frame> frames_;
  std::string error_;
};

}  // namespace

nlohmann::json ParseJson(const std::string& text, const std::string& source) {
  LimitedBuilder builder(text);
  bool ok = false;
  try {
    ok = Json::sax_parse(text, &builder);
  } catch (const Json::exception& e) {
    throw InputError(source + ": malformed JSON: " + e.what());
  }
  if (!ok) throw InputError(source + ": " + (builder.error().empty() ? "malformed JSON" : builder.error()));
  return std::move(builder.root());
}

nlohmann::json LoadJsonFile(const std::string& path, const std::string& what) {
  return ParseJson(ReadInputFile(path, what), path);
}

int JsonDepth(const nlohmann::json& j) {
  int deepest = 0;
  std::vector<std::pair<const Json*, int>> stack{{&j, 0}};
  while (!stack.empty()) {
    const auto [v, depth] = stack.back();
    stack.pop_back();
    if (!v->is_structured()) {
      deepest = std::max(deepest, depth);
      continue;
    }
    deepest = std::max(deepest, depth + 1);
    for (const Json& child : *v) stack.emplace_back(&child, depth + 1);
  }
  return deepest;
}

}  // namespace motif
