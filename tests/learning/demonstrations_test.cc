// Demonstration CSV: parsing, validation (every defect names its line), round trip.
#include "model/error.h"
#include "solver/learning/demonstrations.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace motif::learning {
namespace {

const std::string kData = std::string(MOTIF_TEST_DATA_DIR) + "/learning/";

// Runs `f`, expects an InputError and returns its message.
template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return "";
}

TEST(Demonstrations, ParsesColumnsInAnyOrderAndGroupsByDemoAndObject) {
  const std::string csv =
      "# comment\n"
      "object,t,demo,qw,qx,qy,qz,px,py,pz,extra\n"
      "a,0.0,d1,1,0,0,0,1,2,3,x\n"
      "b,0.0,d1,0,0,0,1,4,5,6,x\n"
      "\n"
      "a,0.5,d1,0.7071068,0.7071068,0,0,1.5,2,3,x\n"
      "a,0.0,d2,1,0,0,0,0,0,0,x\n";
  const DemonstrationSet set = ParseDemonstrations(csv, "mem.csv");
  EXPECT_TRUE(set.has_demo_column);
  ASSERT_EQ(set.demos.size(), 2u);
  EXPECT_EQ(set.demos[0].label, "d1");
  EXPECT_EQ(set.demos[0].first_line, 3);
  const Track& a = set.demos[0].objects.at("a");
  ASSERT_EQ(a.size(), 2);
  EXPECT_DOUBLE_EQ(a.t[1], 0.5);
  EXPECT_DOUBLE_EQ(a.p[1].x(), 1.5);
  EXPECT_EQ(a.line[1], 6);
  EXPECT_NEAR(a.q[1].x(), std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(a.q[1].norm(), 1.0, 1e-12);
  EXPECT_EQ(set.demos[0].objects.at("b").size(), 1);
  EXPECT_EQ(set.ObjectNames(), (std::vector<std::string>{"a", "b"}));
  // Interpolation halfway: position linear, orientation slerp (45° about x).
  const Eigen::Isometry3d X = a.PoseAt(0.25);
  EXPECT_NEAR(X.translation().x(), 1.25, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(X.linear()).angle(), M_PI / 4, 1e-6);
}

TEST(Demonstrations, WithoutDemoColumnTheFileIsOneRecording) {
  const DemonstrationSet set =
      ParseDemonstrations("t,object,px,py,pz,qw,qx,qy,qz\n0,a,0,0,0,1,0,0,0\n0.1,a,0,0,0,1,0,0,0\n", "rec.csv");
  EXPECT_FALSE(set.has_demo_column);
  ASSERT_EQ(set.demos.size(), 1u);
  EXPECT_EQ(set.demos[0].objects.at("a").size(), 2);
}

TEST(Demonstrations, FormatAndParseRoundTrip) {
  DemonstrationSet set;
  set.source = "x";
  for (int d = 0; d < 2; ++d) {
    Demonstration demo;
    demo.label = std::to_string(d + 7);
    for (int i = 0; i < 5; ++i) {
      const Eigen::Quaterniond q(Eigen::AngleAxisd(0.1 * i + d, Eigen::Vector3d(1, 2, 3).normalized()));
      demo.objects["cup"].Add(0.01 * i, Eigen::Vector3d(0.123456789 * i, -0.5, 0.75 + d), q);
      demo.objects["box"].Add(0.01 * i, Eigen::Vector3d(1, 2, 3), Eigen::Quaterniond::Identity());
    }
    set.demos.push_back(demo);
  }
  const DemonstrationSet back = ParseDemonstrations(FormatDemonstrations(set), "round.csv");
  ASSERT_EQ(back.demos.size(), 2u);
  for (int d = 0; d < 2; ++d) {
    EXPECT_EQ(back.demos[d].label, set.demos[d].label);
    const Track& a = set.demos[d].objects.at("cup");
    const Track& b = back.demos[d].objects.at("cup");
    ASSERT_EQ(a.size(), b.size());
    for (int i = 0; i < a.size(); ++i) {
      EXPECT_NEAR(a.t[i], b.t[i], 1e-12);
      EXPECT_LT((a.p[i] - b.p[i]).norm(), 1e-8);
      EXPECT_LT(a.q[i].angularDistance(b.q[i]), 1e-7);
    }
  }
}

TEST(Demonstrations, MissingColumnNamesTheColumnAndLine) {
  const std::string msg = ErrorOf([&] { LoadDemonstrations(kData + "missing_column.csv"); });
  EXPECT_NE(msg.find("missing_column.csv:1:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'qw'"), std::string::npos) << msg;
}

TEST(Demonstrations, NanNamesTheLineAndColumn) {
  const std::string msg = ErrorOf([&] { LoadDemonstrations(kData + "nan.csv"); });
  EXPECT_NE(msg.find("nan.csv:4:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'px'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("finite number"), std::string::npos) << msg;
}

TEST(Demonstrations, NonUnitQuaternionNamesTheLineAndNorm) {
  const std::string msg = ErrorOf([&] { LoadDemonstrations(kData + "non_unit_quaternion.csv"); });
  EXPECT_NE(msg.find("non_unit_quaternion.csv:5:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("0.948683"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unit quaternion"), std::string::npos) << msg;
}

TEST(Demonstrations, TimeGoingBackwardsNamesBothLines) {
  const std::string msg = ErrorOf([&] { LoadDemonstrations(kData + "time_backwards.csv"); });
  EXPECT_NE(msg.find("time_backwards.csv:6:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cup_red"), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 4"), std::string::npos) << msg;
}

TEST(Demonstrations, OtherDefectsNameTheirLine) {
  const std::string header = "demo,t,object,px,py,pz,qw,qx,qy,qz\n";
  EXPECT_NE(ErrorOf([&] { ParseDemonstrations("", "e.csv"); }).find("empty file"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { ParseDemonstrations(header, "e.csv"); }).find("no samples"), std::string::npos);
  const std::string few = ErrorOf([&] { ParseDemonstrations(header + "1,0,a,0,0,0,1,0,0\n", "e.csv"); });
  EXPECT_NE(few.find("e.csv:2:"), std::string::npos) << few;
  EXPECT_NE(few.find("expected 10 fields"), std::string::npos) << few;
  const std::string text = ErrorOf([&] { ParseDemonstrations(header + "1,0,a,0,zero,0,1,0,0,0\n", "e.csv"); });
  EXPECT_NE(text.find("'py'"), std::string::npos) << text;
  const std::string inf = ErrorOf([&] { ParseDemonstrations(header + "1,inf,a,0,0,0,1,0,0,0\n", "e.csv"); });
  EXPECT_NE(inf.find("column 't'"), std::string::npos) << inf;
  const std::string same = ErrorOf([&] { ParseDemonstrations(header + "1,0,a,0,0,0,1,0,0,0\n1,0,a,0,0,0,1,0,0,0\n", "e.csv"); });
  EXPECT_NE(same.find("e.csv:3:"), std::string::npos) << same;
  const std::string noname = ErrorOf([&] { ParseDemonstrations(header + "1,0,,0,0,0,1,0,0,0\n", "e.csv"); });
  EXPECT_NE(noname.find("'object'"), std::string::npos) << noname;
  EXPECT_NE(ErrorOf([&] { LoadDemonstrations(kData + "does_not_exist.csv"); }).find("cannot open"), std::string::npos);
}

TEST(Demonstrations, UnknownObjectNamesItAndListsTheKnownOnes) {
  const DemonstrationSet set = ParseDemonstrations(
      "demo,t,object,px,py,pz,qw,qx,qy,qz\n1,0,cup_red,0,0,0,1,0,0,0\n1,0,cup_blue,0,0,0,1,0,0,0\n", "d.csv");
  EXPECT_NO_THROW(set.RequireObject("cup_red", "--l1"));
  const std::string msg = ErrorOf([&] { set.RequireObject("cup_green", "--l1"); });
  EXPECT_NE(msg.find("--l1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'cup_green'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cup_blue, cup_red"), std::string::npos) << msg;
  const std::string absent = ErrorOf([&] { set.demos[0].Object("box", "d.csv"); });
  EXPECT_NE(absent.find("d.csv:2:"), std::string::npos) << absent;
  EXPECT_NE(absent.find("'box'"), std::string::npos) << absent;
}

}  // namespace
}  // namespace motif::learning
