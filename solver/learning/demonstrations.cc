#include "solver/learning/demonstrations.h"

#include "model/error.h"
#include "model/input_limits.h"
#include "model/safe_io.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace motif::learning {
namespace {

constexpr const char* kHeader = "demo,t,object,px,py,pz,qw,qx,qy,qz";

std::string Trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return std::string(s.substr(b, e - b));
}

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(Trim(std::string_view(line).substr(start, comma == std::string::npos ? std::string::npos
                                                                                          : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return fields;
}

std::string Where(const std::string& source, int line) { return source + ":" + std::to_string(line) + ": "; }

// A finite number with |v| <= limit (input_limits.h; `limit_name` goes into the message).
double ParseNumber(const std::string& text, const std::string& column, const std::string& source, int line,
                   double limit, const char* limit_name) {
  double v = 0.0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (!text.empty() && *begin == '+') ++begin;
  const auto res = std::from_chars(begin, end, v);
  if (text.empty() || res.ec != std::errc() || res.ptr != end || !std::isfinite(v))
    throw InputError(Where(source, line) + "column '" + column + "': expected a finite number, got '" +
                     text.substr(0, 40) + "'");
  if (std::abs(v) > limit) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g (%s), got %.6g", limit, limit_name, v);
    throw InputError(Where(source, line) + "column '" + column + "': expected |x| <= " + buf);
  }
  return v;
}

std::string Number(double v) {
  if (v == 0.0) return "0";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace

void Track::Add(double time, const Eigen::Vector3d& position, const Eigen::Quaterniond& orientation, int source_line) {
  t.push_back(time);
  p.push_back(position);
  q.push_back(orientation);
  line.push_back(source_line);
}

Eigen::Isometry3d Track::PoseAt(double time) const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const int n = size();
  if (n == 1 || time <= t.front()) {
    X.linear() = q.front().toRotationMatrix();
    X.translation() = p.front();
    return X;
  }
  if (time >= t.back()) {
    X.linear() = q.back().toRotationMatrix();
    X.translation() = p.back();
    return X;
  }
  const int i = static_cast<int>(std::upper_bound(t.begin(), t.end(), time) - t.begin()) - 1;
  const double a = (time - t[i]) / (t[i + 1] - t[i]);
  X.linear() = q[i].slerp(a, q[i + 1]).toRotationMatrix();
  X.translation() = (1.0 - a) * p[i] + a * p[i + 1];
  return X;
}

double Demonstration::StartTime() const {
  double t0 = 0.0;
  bool first = true;
  for (const auto& [name, track] : objects) {
    if (track.empty()) continue;
    t0 = first ? track.t.front() : std::min(t0, track.t.front());
    first = false;
  }
  return t0;
}

double Demonstration::EndTime() const {
  double t1 = 0.0;
  bool first = true;
  for (const auto& [name, track] : objects) {
    if (track.empty()) continue;
    t1 = first ? track.t.back() : std::max(t1, track.t.back());
    first = false;
  }
  return t1;
}

const Track& Demonstration::Object(const std::string& name, const std::string& source) const {
  const auto it = objects.find(name);
  if (it == objects.end() || it->second.empty()) {
    std::string what = label.empty() ? std::string("the recording") : "demo '" + label + "'";
    throw InputError(Where(source, first_line) + what + " has no samples of object '" + name + "'");
  }
  return it->second;
}

std::vector<std::string> DemonstrationSet::ObjectNames() const {
  std::vector<std::string> names;
  for (const Demonstration& d : demos)
    for (const auto& [name, track] : d.objects)
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
  std::sort(names.begin(), names.end());
  return names;
}

void DemonstrationSet::RequireObject(const std::string& name, const std::string& option) const {
  const std::vector<std::string> names = ObjectNames();
  if (std::find(names.begin(), names.end(), name) != names.end()) return;
  std::string known;
  for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
  throw InputError(option + ": unknown object '" + name + "' (objects in " + source + ": " + known + ")");
}

DemonstrationSet ParseDemonstrations(const std::string& csv_text, const std::string& source) {
  DemonstrationSet set;
  set.source = source;
  // A UTF-8 byte-order mark (spreadsheet exports) would hide the first header column.
  constexpr std::string_view kBom = "\xEF\xBB\xBF";
  std::istringstream in(csv_text.compare(0, kBom.size(), kBom) == 0 ? csv_text.substr(kBom.size()) : csv_text);
  std::string raw;
  int line_no = 0;

  // Header: the first line that is neither blank nor a comment.
  std::vector<std::string> header;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = Trim(raw);
    if (line.empty() || line[0] == '#') continue;
    header = SplitFields(line);
    break;
  }
  if (header.empty())
    throw InputError(source + ": empty file; expected the header line '" + std::string(kHeader) + "'");
  const int header_line = line_no;

  constexpr std::array<const char*, 10> kColumns = {"demo", "t", "object", "px", "py", "pz", "qw", "qx", "qy", "qz"};
  std::array<int, 10> col{};
  for (std::size_t c = 0; c < kColumns.size(); ++c) {
    const auto it = std::find(header.begin(), header.end(), kColumns[c]);
    col[c] = it == header.end() ? -1 : static_cast<int>(it - header.begin());
    if (c > 0 && col[c] < 0)
      throw InputError(Where(source, header_line) + "missing column '" + kColumns[c] + "' in the header (expected '" +
                       kHeader + "')");
  }
  set.has_demo_column = col[0] >= 0;

  std::map<std::string, int> demo_index;
  long rows = 0;
  // Last sample time and line per (demo, object), to check that time moves forward.
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = Trim(raw);
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = SplitFields(line);
    if (f.size() != header.size())
      throw InputError(Where(source, line_no) + "expected " + std::to_string(header.size()) + " fields as in the header, got " +
                       std::to_string(f.size()));
    const std::string label = set.has_demo_column ? f[col[0]] : "";
    if (set.has_demo_column && label.empty())
      throw InputError(Where(source, line_no) + "column 'demo': expected a demonstration label, got an empty field");
    const std::string object = f[col[2]];
    if (object.empty())
      throw InputError(Where(source, line_no) + "column 'object': expected an object name, got an empty field");
    if (++rows > limits::kMaxCsvRows)
      throw InputError(Where(source, line_no) + "more than " + std::to_string(limits::kMaxCsvRows) +
                       " sample rows (limits::kMaxCsvRows)");
    const double t = ParseNumber(f[col[1]], "t", source, line_no, limits::kMaxTime, "limits::kMaxTime, s");
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k)
      p[k] = ParseNumber(f[col[3 + k]], kColumns[3 + k], source, line_no, limits::kMaxCoordinate,
                         "limits::kMaxCoordinate, m");
    Eigen::Vector4d wxyz;
    for (int k = 0; k < 4; ++k)
      wxyz[k] = ParseNumber(f[col[6 + k]], kColumns[6 + k], source, line_no, 2.0, "a quaternion entry");
    const double norm = wxyz.norm();
    if (std::abs(norm - 1.0) > kQuaternionTolerance) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.6g", norm);
      throw InputError(Where(source, line_no) + "quaternion (qw,qx,qy,qz) has norm " + buf +
                       "; expected a unit quaternion");
    }
    wxyz /= norm;
    const Eigen::Quaterniond q(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);

    auto [it, inserted] = demo_index.emplace(label, static_cast<int>(set.demos.size()));
    if (inserted) {
      set.demos.emplace_back();
      set.demos.back().label = label;
      set.demos.back().first_line = line_no;
    }
    Track& track = set.demos[it->second].objects[object];
    if (!track.empty() && !(t > track.t.back())) {
      char now[32], before[32];
      std::snprintf(now, sizeof now, "%.9g", t);
      std::snprintf(before, sizeof before, "%.9g", track.t.back());
      throw InputError(Where(source, line_no) + "time goes backwards: t = " + now + " for object '" + object + "'" +
                       (label.empty() ? std::string() : " in demo '" + label + "'") + " is not after t = " + before +
                       " (line " + std::to_string(track.line.back()) + ")");
    }
    track.Add(t, p, q, line_no);
  }
  if (set.demos.empty())
    throw InputError(Where(source, header_line) + "no samples after the header; expected rows '" + kHeader + "'");
  return set;
}

DemonstrationSet LoadDemonstrations(const std::string& path) {
  return ParseDemonstrations(ReadInputFile(path, "demonstration file"), path);
}

std::string FormatDemonstrations(const DemonstrationSet& set) {
  std::string out = set.has_demo_column ? "demo,t,object,px,py,pz,qw,qx,qy,qz\n" : "t,object,px,py,pz,qw,qx,qy,qz\n";
  struct Row {
    double t;
    const std::string* object;
    int index;
  };
  for (const Demonstration& d : set.demos) {
    std::vector<Row> rows;
    for (const auto& [name, track] : d.objects)
      for (int i = 0; i < track.size(); ++i) rows.push_back({track.t[i], &name, i});
    std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
      return a.t != b.t ? a.t < b.t : *a.object < *b.object;
    });
    for (const Row& r : rows) {
      const Track& tr = d.objects.at(*r.object);
      const Eigen::Vector3d& p = tr.p[r.index];
      const Eigen::Quaterniond& q = tr.q[r.index];
      if (set.has_demo_column) out += d.label + ",";
      out += Number(r.t) + "," + *r.object + "," + Number(p.x()) + "," + Number(p.y()) + "," + Number(p.z()) + "," +
             Number(q.w()) + "," + Number(q.x()) + "," + Number(q.y()) + "," + Number(q.z()) + "\n";
    }
  }
  return out;
}

void SaveDemonstrations(const DemonstrationSet& set, const std::string& path) {
  WriteFileAtomic(path, FormatDemonstrations(set), "demonstration file");
}

}  // namespace motif::learning
