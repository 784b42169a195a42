// Issue 9: command-line options have upper bounds (input_limits.h), so no option value
// makes a command run for minutes, take gigabytes or overflow a sample count.
#include "tests/hardening/hardening_support.h"

namespace motif::hardening {
namespace {

class Options : public HardeningTest {
 protected:
  std::string Demos(const std::string& options) const {
    return "demos --scene " + Source("model/assets/scenes/stack_left.json") + " --l1 cup_red --l2 cup_blue " +
           options + " -o " + Path("d.csv");
  }
};

TEST_F(Options, DemosRateAndDurationAreBounded) {
  for (const char* rate : {"1e7", "1e12"}) {
    const RunResult r = Motif(Demos(std::string("--rate ") + rate), 30);
    MOTIF_EXPECT_INPUT_ERROR(r, "--rate");
    EXPECT_LT(r.seconds, 10.0);
  }
  MOTIF_EXPECT_INPUT_ERROR(Motif(Demos("--duration 1e9"), 30), "--duration");
  MOTIF_EXPECT_INPUT_ERROR(Motif(Demos("--count 1000 --rate 1000 --duration 600"), 30), "kMaxDemoSamples");
  EXPECT_FALSE(std::filesystem::exists(Path("d.csv")));
}

TEST_F(Options, LearnComponentsAndStepsAreBounded) {
  ASSERT_EQ(Motif(Demos("--count 3 --rate 20")).status, 0);
  const std::string learn = "learn " + Path("d.csv") + " --l1 cup_red --l2 cup_blue -o " + Path("p.json") + " ";
  MOTIF_EXPECT_INPUT_ERROR(Motif(learn + "--max-components 100000 --steps 100000", 30), "--max-components");
  MOTIF_EXPECT_INPUT_ERROR(Motif(learn + "--steps 100000", 30), "--steps");
  MOTIF_EXPECT_INPUT_ERROR(Motif(learn + "--components 51", 30), "--components");
  EXPECT_FALSE(std::filesystem::exists(Path("p.json")));
}

TEST_F(Options, KinRepeatIsBounded) {
  MOTIF_EXPECT_INPUT_ERROR(Motif("kin " + Source("model/assets/humanoid.urdf") + " --links left_grasp --repeat 2000000000"),
                           "--repeat");
}

}  // namespace
}  // namespace motif::hardening
