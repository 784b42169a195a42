// Issue 9, inputs opened safely and outputs written atomically: a FIFO, a device or a
// directory given as an input is named as such (never blocks, never reads forever); files
// above the size limit are refused; a failed write exits non-zero and leaves no partial file.
#include "model/error.h"
#include "model/safe_io.h"
#include "tests/hardening/hardening_support.h"

#include <sys/stat.h>

namespace motif::hardening {
namespace {

class Files : public HardeningTest {};

std::string Scene() { return std::string(MOTIF_SOURCE_DIR) + "/model/assets/scenes/stack_left.json"; }

TEST_F(Files, FifoAsAnyInputIsNamedAndDoesNotBlock) {
  const std::string fifo = Path("input.fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  MOTIF_EXPECT_INPUT_ERROR(Motif("inspect --scene " + fifo, 20), "scene file", "FIFO");
  MOTIF_EXPECT_INPUT_ERROR(Motif("inspect " + fifo, 20), "URDF file", "FIFO");
  MOTIF_EXPECT_INPUT_ERROR(Motif("learn " + fifo + " --l1 a --l2 b -o " + Path("p.json"), 20), "demonstration file",
                           "FIFO");
  MOTIF_EXPECT_INPUT_ERROR(Motif("solve " + fifo, 20), "request file", "FIFO");
  const std::string request = Write("r.json", "{\"scene\": \"" + Scene() + "\", \"primitive\": \"" + fifo + "\"}");
  MOTIF_EXPECT_INPUT_ERROR(Motif("solve " + request, 20), "primitive file", "FIFO");
}

TEST_F(Files, EndlessDeviceIsRefusedNotRead) {
  const std::string zero = Path("zero.json");
  std::filesystem::create_symlink("/dev/zero", zero);
  const RunResult r = Motif("inspect --scene " + zero, 20);
  MOTIF_EXPECT_INPUT_ERROR(r, "scene file", "character device");
  EXPECT_LT(r.seconds, 10.0);
}

TEST_F(Files, DirectoryIsNamedAsADirectory) {
  std::filesystem::create_directories(Path("d.csv"));
  MOTIF_EXPECT_INPUT_ERROR(Motif("learn " + Path("d.csv") + " --l1 a --l2 b -o " + Path("p.json")), "d.csv",
                           "is a directory");
  std::filesystem::create_directories(Path("d.json"));
  MOTIF_EXPECT_INPUT_ERROR(Motif("inspect --scene " + Path("d.json")), "d.json", "is a directory");
}

TEST_F(Files, FileAboveTheSizeLimitIsRefused) {
  const std::string big = Path("big.json");
  std::ofstream(big) << "{";
  ASSERT_EQ(::truncate(big.c_str(), static_cast<off_t>(limits::kMaxFileBytes) + 1), 0);  // sparse: cheap
  MOTIF_EXPECT_INPUT_ERROR(Motif("inspect --scene " + big), "big.json", "limit of 67108864 bytes");
}

TEST_F(Files, OutputToAFullDeviceFailsNonZero) {
  const std::string demos = "demos --scene " + Scene() + " --l1 cup_red --l2 cup_blue --count 2 --rate 20 -o ";
  MOTIF_EXPECT_INPUT_ERROR(Motif(demos + "/dev/full"), "/dev/full", "No space left");
  ASSERT_EQ(Motif(demos + Path("d.csv")).status, 0);
  MOTIF_EXPECT_INPUT_ERROR(Motif("learn " + Path("d.csv") + " --l1 cup_red --l2 cup_blue --steps 20 -o /dev/full"),
                           "/dev/full", "No space left");
  std::filesystem::create_symlink("/dev/full", Path("full.svg"));
  MOTIF_EXPECT_INPUT_ERROR(
      Motif("learn " + Path("d.csv") + " --l1 cup_red --l2 cup_blue --steps 20 -o " + Path("p.json") +
            " --plot " + Path("full.svg")),
      "plot file", "full.svg", "No space left");
}

TEST_F(Files, SolveOutputToAFullDeviceFailsNonZero) {
  const std::string request = Write("one.json", "{\"scene\": \"" + Scene() + "\", \"primitive\": \"" +
                                                    Source("service/requests/stack.primitive.json") +
                                                    "\", \"solver\": {\"max_iterations\": 1}}");
  const RunResult r = Motif("solve " + request + " -o /dev/full", 120);
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("--output '/dev/full'"), std::string::npos) << r.output;
}

TEST_F(Files, AtomicWriteReplacesWholeFileAndLeavesNoTemporary) {
  const std::string target = Path("out.json");
  WriteFileAtomic(target, "first\n", "test file");
  WriteFileAtomic(target, "second\n", "test file");
  EXPECT_EQ(Read(target), "second\n");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir_)) ++entries;
  EXPECT_EQ(entries, 1);  // no .out.json.tmp… left behind
  try {
    WriteFileAtomic(Path("missing_dir/out.json"), "x", "--output");
    FAIL() << "writing into a missing directory must throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--output"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace motif::hardening
