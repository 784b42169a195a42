// The viewer page in a real browser (Debian's chromium, headless, WebGL on SwiftShader).
//
// One chromium run opens a harness page holding five frames side by side: the stack_obstacle
// page paused at two slider positions, the first again with the robot hidden, a page whose
// data is broken on purpose, and the page of the movement's execution record. From the console log and the screenshot the tests check
// that the good pages load without a JavaScript error, that the robot is drawn where the page
// data says it is (inside its projected box the pixels differ from the background and from
// the page without the robot; outside it nothing changes), that the two slider positions
// differ where the hand moved and agree where nothing moved, that a broken page reports its
// error, and that the record's page loads and draws its robot.
#include "tests/viewer/view_support.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace motif::viewer::testing {
namespace {

using json = nlohmann::json;

constexpr int kFrames = 5;  // at t_a, at t_b, at t_a without the robot, broken, the execution record
constexpr int kFrameWidth = 1000, kFrameHeight = 700;
constexpr int kPanelHeight = 150;  // page.html: the slider panel under the 3-D view
constexpr int kViewHeight = kFrameHeight - kPanelHeight;
const Eigen::Vector3i kBackground(0xee, 0xf1, 0xf5);  // viewer.js: scene.background

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  Eigen::Vector3i At(int x, int y) const {
    const std::size_t i = 3 * (static_cast<std::size_t>(y) * width + x);
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

Image ReadPng(const std::string& path) {
  Image img;
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str())) return img;
  png.format = PNG_FORMAT_RGB;
  img.rgb.resize(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, img.rgb.data(), 0, nullptr)) {
    png_image_free(&png);
    return Image{};
  }
  img.width = static_cast<int>(png.width);
  img.height = static_cast<int>(png.height);
  return img;
}

Eigen::Isometry3d PoseAt(const json& track, double frame) {
  const int n = static_cast<int>(track.size() / 7);
  const int i = std::min(static_cast<int>(std::floor(frame)), n - 1), j = std::min(i + 1, n - 1);
  const double a = frame - i;
  auto at = [&](int k) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(track[7 * k], track[7 * k + 1], track[7 * k + 2]);
    X.linear() = Eigen::Quaterniond(track[7 * k + 3], track[7 * k + 4], track[7 * k + 5], track[7 * k + 6])
                     .normalized().toRotationMatrix();
    return X;
  };
  Eigen::Isometry3d X = at(i);
  X.translation() += a * (at(j).translation() - X.translation());  // rotation: nearest is enough here
  return X;
}

double FrameAt(const json& times, double t) {
  for (std::size_t i = 0; i + 1 < times.size(); ++i)
    if (times[i + 1].get<double>() >= t)
      return i + (t - times[i].get<double>()) / (times[i + 1].get<double>() - times[i].get<double>());
  return static_cast<double>(times.size() - 1);
}

// three.js PerspectiveCamera at "position" looking at "target", z up: pixel of a world point
// in a frame whose 3-D view is kFrameWidth × kViewHeight at the frame's top left.
struct Camera {
  Eigen::Vector3d eye, x, y, z;
  double f, aspect;
  explicit Camera(const json& c) {
    eye = Eigen::Vector3d(c["position"][0], c["position"][1], c["position"][2]);
    const Eigen::Vector3d target(c["target"][0], c["target"][1], c["target"][2]);
    z = (eye - target).normalized();
    x = Eigen::Vector3d::UnitZ().cross(z).normalized();
    y = z.cross(x);
    f = 1.0 / std::tan(c["fov"].get<double>() * M_PI / 360.0);
    aspect = static_cast<double>(kFrameWidth) / kViewHeight;
  }
  Eigen::Vector2d Pixel(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - eye;
    const double depth = -d.dot(z);
    const double nx = f / aspect * d.dot(x) / depth, ny = f * d.dot(y) / depth;
    return {(nx + 1) / 2 * kFrameWidth, (1 - ny) / 2 * kViewHeight};
  }
};

struct Box {
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
  void Extend(const Eigen::Vector2d& p) {
    x0 = std::min(x0, static_cast<int>(std::floor(p.x())));
    y0 = std::min(y0, static_cast<int>(std::floor(p.y())));
    x1 = std::max(x1, static_cast<int>(std::ceil(p.x())));
    y1 = std::max(y1, static_cast<int>(std::ceil(p.y())));
  }
  Box Clipped() const {
    Box b = *this;
    b.x0 = std::clamp(b.x0, 0, kFrameWidth - 1);
    b.x1 = std::clamp(b.x1, 0, kFrameWidth - 1);
    b.y0 = std::clamp(b.y0, 0, kViewHeight - 1);
    b.y1 = std::clamp(b.y1, 0, kViewHeight - 1);
    return b;
  }
};

// Share of pixels in `box` of frame `frame` that differ clearly from the background.
double DrawnShare(const Image& img, int frame, const Box& box) {
  long drawn = 0, all = 0;
  for (int y = box.y0; y <= box.y1; ++y)
    for (int x = box.x0; x <= box.x1; ++x, ++all)
      drawn += (img.At(frame * kFrameWidth + x, y) - kBackground).cwiseAbs().maxCoeff() > 24;
  return all ? static_cast<double>(drawn) / all : 0.0;
}

// Mean absolute difference (0..255) between two frames over `box`.
double FrameDifference(const Image& img, int a, int b, const Box& box) {
  double sum = 0;
  long all = 0;
  for (int y = box.y0; y <= box.y1; ++y)
    for (int x = box.x0; x <= box.x1; ++x, ++all)
      sum += (img.At(a * kFrameWidth + x, y) - img.At(b * kFrameWidth + x, y)).cwiseAbs().sum() / 3.0;
  return all ? sum / all : 0.0;
}

class ViewBrowser : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("browser");
    const RunResult view = Motif("view " + StackObstacleResult() + " -q -o " + *dir_ / "page.html");
    ASSERT_EQ(view.status, 0) << view.output;
    const std::string page = Read(*dir_ / "page.html");
    data_ = PageData(page);
    ASSERT_TRUE(data_.is_object());
    // The page of the movement's execution record (motif execute --record).
    if (fs::exists(StackObstacleRecord())) {
      const RunResult record = Motif("view " + StackObstacleRecord() + " -q -o " + *dir_ / "record.html");
      ASSERT_EQ(record.status, 0) << record.output;
      record_data_ = PageData(Read(*dir_ / "record.html"));
    } else {
      Write(*dir_ / "record.html", "<!DOCTYPE html><html><body>no record</body></html>");
    }
    std::string broken = page;
    const std::string format = "\"format\":\"motif-view 1\"";
    broken.replace(broken.find(format), format.size(), "\"format\":\"motif-view 0\"");
    Write(*dir_ / "broken.html", broken);

    const double t0 = data_["frames"]["t"].front(), t1 = data_["frames"]["t"].back();
    times_[0] = t0 + 0.15 * (t1 - t0);
    times_[1] = t0 + 0.85 * (t1 - t0);
    std::string harness = "<!DOCTYPE html><html><body style=\"margin:0;overflow:hidden\">";
    const std::string frames[kFrames] = {"page.html#t=" + std::to_string(times_[0]),
                                         "page.html#t=" + std::to_string(times_[1]),
                                         "page.html#robot=0&t=" + std::to_string(times_[0]), "broken.html",
                                         "record.html#t=" + std::to_string(RecordTime())};
    for (int i = 0; i < kFrames; ++i)
      harness += "<iframe src=\"" + frames[i] + "\" style=\"position:absolute;top:0;left:" +
                 std::to_string(i * kFrameWidth) + "px;width:" + std::to_string(kFrameWidth) +
                 "px;height:" + std::to_string(kFrameHeight) + "px;border:0\"></iframe>";
    harness += "</body></html>";
    Write(*dir_ / "harness.html", harness);

    // ../shared/DEPENDENCIES.md: the flags that give WebGL headless.
    const std::string command = std::string(MOTIF_CHROMIUM) +
                                " --headless --no-sandbox --disable-gpu --use-gl=swiftshader --enable-unsafe-swiftshader"
                                " --force-device-scale-factor=1 --hide-scrollbars --window-size=" +
                                std::to_string(kFrames * kFrameWidth) + "," + std::to_string(kFrameHeight) +
                                " --virtual-time-budget=10000 --enable-logging=stderr --v=0 --user-data-dir=" +
                                Quote(*dir_ / "profile") + " --screenshot=" + Quote(*dir_ / "shot.png") +
                                " " + Quote("file://" + *dir_ / "harness.html");
    const RunResult r = RunCommand("timeout 120 " + command);
    log_ = r.output;
    status_ = r.status;
    shot_ = ReadPng(*dir_ / "shot.png");
  }
  static void TearDownTestSuite() { delete dir_; }

  // Projected box of the robot's visual shapes (the corners of their bounding boxes) at t.
  static Box RobotBox(double t, const json& data = data_) {
    const Camera cam(data["camera"]);
    const double f = FrameAt(data["frames"]["t"], t);
    Box box;
    for (const json& b : data["bodies"]) {
      if (b["role"] != "robot") continue;
      const Eigen::Isometry3d X_WB = PoseAt(data["frames"]["poses"][b["track"].get<int>()], f);
      for (const json& s : b["visual"]) {
        Eigen::Isometry3d X_BS = Eigen::Isometry3d::Identity();
        X_BS.translation() = Eigen::Vector3d(s["pose"][0], s["pose"][1], s["pose"][2]);
        X_BS.linear() = Eigen::Quaterniond(s["pose"][3], s["pose"][4], s["pose"][5], s["pose"][6]).toRotationMatrix();
        const Eigen::Vector3d size(s["size"][0], s["size"][1], s["size"][2]);
        Eigen::Vector3d half = size / 2;  // box: full extents
        if (s["type"] == "sphere") half.setConstant(size.x());
        if (s["type"] == "cylinder" || s["type"] == "capsule") half = Eigen::Vector3d(size.x(), size.x(), size.y() / 2 + size.x());
        for (int corner = 0; corner < 8; ++corner) {
          const Eigen::Vector3d sign(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
          box.Extend(cam.Pixel(X_WB * X_BS * Eigen::Vector3d(sign.cwiseProduct(half))));
        }
      }
    }
    return box;
  }
  // The record page's time: the middle of the recorded execution.
  static double RecordTime() {
    if (!record_data_.is_object()) return 0.0;
    const json& t = record_data_["frames"]["t"];
    return 0.5 * (t.front().get<double>() + t.back().get<double>());
  }
  static Eigen::Vector2d CarriedPixel(double t) {
    for (const json& b : data_["bodies"])
      if (b["slot"] == "L1") {
        const Eigen::Isometry3d X = PoseAt(data_["frames"]["poses"][b["track"].get<int>()], FrameAt(data_["frames"]["t"], t));
        return Camera(data_["camera"]).Pixel(X * Eigen::Vector3d(0, 0, 0.06));
      }
    ADD_FAILURE() << "no L1 body";
    return {0, 0};
  }
  static Box Around(const Eigen::Vector2d& p, int half) {
    Box b;
    b.Extend(p - Eigen::Vector2d(half, half));
    b.Extend(p + Eigen::Vector2d(half, half));
    return b.Clipped();
  }

  static TempDir* dir_;
  static json data_, record_data_;
  static std::string log_;
  static int status_;
  static Image shot_;
  static double times_[2];
};
TempDir* ViewBrowser::dir_ = nullptr;
json ViewBrowser::data_, ViewBrowser::record_data_;
std::string ViewBrowser::log_;
int ViewBrowser::status_ = -1;
Image ViewBrowser::shot_;
double ViewBrowser::times_[2] = {0, 0};

std::vector<std::string> ConsoleLines(const std::string& log, const std::string& page) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < log.size()) {
    std::size_t end = log.find('\n', start);
    if (end == std::string::npos) end = log.size();
    const std::string line = log.substr(start, end - start);
    if (line.find(":CONSOLE") != std::string::npos && line.find(page) != std::string::npos) out.push_back(line);
    start = end + 1;
  }
  return out;
}

TEST_F(ViewBrowser, PagesLoadWithoutJavaScriptErrors) {
  ASSERT_EQ(status_, 0) << log_;
  const std::vector<std::string> lines = ConsoleLines(log_, "page.html");
  int ready = 0;
  for (const std::string& l : lines) {
    if (l.find("motif-view ready") != std::string::npos) ++ready;
    // Nothing that reports a failure: uncaught exceptions, our error handler, three.js
    // complaints (shader errors, warnings). The GL driver's performance notes are fine.
    if (l.find("GL Driver Message") != std::string::npos && l.find("Performance") != std::string::npos) continue;
    EXPECT_EQ(l.find("Uncaught"), std::string::npos) << l;
    EXPECT_EQ(l.find("motif-view error"), std::string::npos) << l;
    EXPECT_EQ(l.find("THREE."), std::string::npos) << l;
    EXPECT_EQ(l.find("rror"), std::string::npos) << l;
  }
  EXPECT_EQ(ready, 3) << log_;
}

TEST_F(ViewBrowser, RecordPageLoadsAndDrawsTheRobot) {
  if (!record_data_.is_object()) GTEST_SKIP() << "motif execute wrote no record (motif execute ... --record failed)";
  ASSERT_EQ(status_, 0) << log_;
  int ready = 0;
  for (const std::string& l : ConsoleLines(log_, "record.html")) {
    ready += l.find("motif-view ready") != std::string::npos;
    EXPECT_EQ(l.find("Uncaught"), std::string::npos) << l;
    EXPECT_EQ(l.find("motif-view error"), std::string::npos) << l;
  }
  EXPECT_EQ(ready, 1) << log_;
  ASSERT_EQ(shot_.width, kFrames * kFrameWidth) << log_;
  EXPECT_GT(DrawnShare(shot_, 4, RobotBox(RecordTime(), record_data_).Clipped()), 0.25);
}

TEST_F(ViewBrowser, BrokenPageReportsItsError) {
  ASSERT_EQ(status_, 0) << log_;
  bool reported = false;
  for (const std::string& l : ConsoleLines(log_, "broken.html"))
    reported |= l.find("motif-view error") != std::string::npos && l.find("unknown page data format") != std::string::npos;
  EXPECT_TRUE(reported) << log_;
}

// Share of pixels in `box` that differ clearly between frames a and b.
double ChangedShare(const Image& img, int a, int b, const Box& box) {
  long changed = 0, all = 0;
  for (int y = box.y0; y <= box.y1; ++y)
    for (int x = box.x0; x <= box.x1; ++x, ++all)
      changed += (img.At(a * kFrameWidth + x, y) - img.At(b * kFrameWidth + x, y)).cwiseAbs().maxCoeff() > 24;
  return all ? static_cast<double>(changed) / all : 0.0;
}

TEST_F(ViewBrowser, RobotIsDrawnWhereTheDataPutsIt) {
  ASSERT_EQ(shot_.width, kFrames * kFrameWidth) << log_;
  ASSERT_EQ(shot_.height, kFrameHeight);
  const Box robot = RobotBox(times_[0]).Clipped();
  ASSERT_GT(robot.x1 - robot.x0, 50) << "robot box too small to test";
  ASSERT_GT(robot.y1 - robot.y0, 100);
  EXPECT_GT(DrawnShare(shot_, 0, robot), 0.25);
  EXPECT_GT(DrawnShare(shot_, 1, RobotBox(times_[1]).Clipped()), 0.25);
  // Hiding the robot changes a good part of its box ...
  EXPECT_GT(ChangedShare(shot_, 0, 2, robot), 0.2);
  // ... and nothing far outside it (the info panel's robot checkbox aside).
  Box near = robot;
  near.x0 -= 10, near.y0 -= 10, near.x1 += 10, near.y1 += 10;
  Box view;
  view.x0 = 0, view.y0 = 0, view.x1 = kFrameWidth - 1, view.y1 = kViewHeight - 1;
  double outside = 0;
  {
    long changed = 0, all = 0;
    for (int y = view.y0; y <= view.y1; ++y)
      for (int x = view.x0; x <= view.x1; ++x) {
        if ((x >= near.x0 && x <= near.x1 && y >= near.y0 && y <= near.y1) || (x < 340 && y < 300)) continue;
        ++all;
        changed += (shot_.At(x, y) - shot_.At(2 * kFrameWidth + x, y)).cwiseAbs().maxCoeff() > 24;
      }
    outside = static_cast<double>(changed) / all;
  }
  EXPECT_LT(outside, 0.002);
}

TEST_F(ViewBrowser, FramesDifferWhereTheHandMoved) {
  ASSERT_EQ(shot_.width, kFrames * kFrameWidth) << log_;
  const Eigen::Vector2d a = CarriedPixel(times_[0]), b = CarriedPixel(times_[1]);
  ASSERT_GT((a - b).norm(), 40) << "the cup moves too little on screen to test";
  EXPECT_GT(FrameDifference(shot_, 0, 1, Around(a, 12)), 15.0);
  EXPECT_GT(FrameDifference(shot_, 0, 1, Around(b, 12)), 15.0);
  // The cup is drawn where the data puts it: red-dominant pixels around it in each frame.
  for (int frame = 0; frame < 2; ++frame) {
    const Box around = Around(frame == 0 ? a : b, 10);
    int red = 0;
    for (int y = around.y0; y <= around.y1; ++y)
      for (int x = around.x0; x <= around.x1; ++x) {
        const Eigen::Vector3i c = shot_.At(frame * kFrameWidth + x, y);
        red += c[0] > 110 && c[1] < 100 && c[2] < 100;  // the cup's red, not the path's magenta
      }
    EXPECT_GT(red, 100) << "frame " << frame;
  }
  // The bottom right corner of the view, where nothing moves, looks the same in both.
  Box corner;
  corner.x0 = kFrameWidth - 120;
  corner.x1 = kFrameWidth - 20;
  corner.y0 = kViewHeight - 80;
  corner.y1 = kViewHeight - 20;
  EXPECT_LT(FrameDifference(shot_, 0, 1, corner), 1.0);
}

}  // namespace
}  // namespace motif::viewer::testing
