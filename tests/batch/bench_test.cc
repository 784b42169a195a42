// motif bench-gen and motif bench, run as a user runs them: generated request sets, the
// results table against `motif solve` on the same inputs, worker processes (a killed worker's
// run is recorded, --jobs changes no result), the OMPL log through the real
// ompl_benchmark_statistics, and exit status 2 for bad input.
#include "model/error.h"
#include "service/batch/report.h"
#include "service/batch/variant.h"
#include "solver/optim/backend.h"
#include "support/dds_isolation.h"
#include "support/time_scale.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

namespace motif::batch {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct RunResult {
  int status = -1;
  std::string output;  // stdout (and stderr when asked)
};

RunResult Shell(const std::string& command) {
  RunResult r;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), pipe)) r.output += buf.data();
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

RunResult Motif(const std::string& args, bool with_stderr = true) {
  return Shell(std::string(MOTIF_EXE) + " " + args + (with_stderr ? " 2>&1" : " 2>/dev/null"));
}

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

json ReadJson(const fs::path& p) { return json::parse(Read(p)); }

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') cur += '"', ++i;
      else if (c == '"') quoted = false;
      else cur += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

// results.csv as rows of column → text.
std::vector<std::map<std::string, std::string>> ReadCsv(const fs::path& p, std::vector<std::string>* header = nullptr) {
  std::istringstream in(Read(p));
  std::string line;
  std::getline(in, line);
  const auto cols = SplitCsvLine(line);
  if (header) *header = cols;
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const auto cells = SplitCsvLine(line);
    EXPECT_EQ(cells.size(), cols.size()) << line;
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < cols.size() && i < cells.size(); ++i) row[cols[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

class BenchCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("motif_bench_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string Source(const std::string& rel) { return std::string(MOTIF_SOURCE_DIR) + "/" + rel; }

  // The stack_obstacle request with a small iteration budget, as a bench-gen template.
  std::string Template(int max_iterations) {
    json t = ReadJson(Source("service/requests/stack_obstacle.json"));
    t["scene"] = Source("model/assets/scenes/stack_obstacle.json");
    t["primitive"] = Source("service/requests/stack.primitive.json");
    t["solver"]["max_iterations"] = max_iterations;
    t["solver"]["time_limit"] = test::Scaled(t["solver"].value("time_limit", 30.0));  // support/time_scale.h
    const std::string path = Path("template.json");
    std::ofstream(path) << t.dump(1);
    return path;
  }
  std::string Generate(int count, long long seed, const std::string& out, int max_iterations = 15) {
    const RunResult r = Motif("bench-gen --scene " + Source("model/assets/scenes/stack_obstacle.json") +
                              " --request " + Template(max_iterations) + " --count " + std::to_string(count) +
                              " --seed " + std::to_string(seed) + " --out " + out);
    EXPECT_EQ(r.status, 0) << r.output;
    return out;
  }
  fs::path dir_;
};

TEST(Variants, SpecsNamesAndAll) {
  const Variant v = ParseVariant("slsqp/fd/starts=3/iterations=50/xtol_rel=1e-4");
  EXPECT_EQ(v.backend, "slsqp");
  ASSERT_TRUE(v.gradient.has_value());
  EXPECT_EQ(*v.gradient, opt::GradientMode::kFiniteDifference);
  EXPECT_EQ(v.starts, 3);
  EXPECT_EQ(v.max_iterations.value_or(0), 50);
  EXPECT_EQ(v.options.at("xtol_rel"), "1e-4");
  EXPECT_EQ(ParseVariant("LD_MMA").backend, "mma");
  EXPECT_THROW(ParseVariant("newton"), InputError);
  EXPECT_THROW(ParseVariant("ipopt/starts=0"), InputError);
  EXPECT_THROW(ParseVariant("ipopt/bogus"), InputError);

  // `all` is every registered backend, then every entry of the shipped variants file.
  const auto named = LoadVariantFile(DefaultVariantFile());
  const auto all = ExpandVariants({"all"}, named);
  ASSERT_EQ(all.size(), opt::BackendNames().size() + named.size());
  for (std::size_t i = 0; i < opt::BackendNames().size(); ++i) EXPECT_EQ(all[i].name, opt::BackendNames()[i]);
  EXPECT_THROW(ExpandVariants({"ipopt", "ipopt"}, named), InputError);
  EXPECT_THROW(ExpandVariants({}, named), InputError);

  // Derivative-free baselines get at least 400 evaluations unless the spec says otherwise.
  MovementRequest r;
  r.solver.max_iterations = 100;
  EXPECT_EQ(ApplyVariant(r, ParseVariant("bobyqa"), 0).solver.max_iterations, 400);
  EXPECT_EQ(ApplyVariant(r, ParseVariant("bobyqa/iterations=30"), 0).solver.max_iterations, 30);
  EXPECT_EQ(ApplyVariant(r, ParseVariant("slsqp"), 7.5).solver.time_limit, 7.5);
}

TEST(Variants, PerturbedStartsAreSeededAndInsideTheBounds) {
  Eigen::VectorXd x0(4), lo(4), hi(4);
  x0 << 0, 1, 2, 3;
  lo = x0.array() - 1.0;
  hi = x0.array() + 0.5;
  const Eigen::VectorXd a = PerturbedStart(x0, lo, hi, 0.5, 7, 1);
  EXPECT_EQ(a, PerturbedStart(x0, lo, hi, 0.5, 7, 1));
  EXPECT_NE(a, PerturbedStart(x0, lo, hi, 0.5, 7, 2));
  EXPECT_NE(a, PerturbedStart(x0, lo, hi, 0.5, 8, 1));
  for (int i = 0; i < 4; ++i) {
    EXPECT_GE(a[i], lo[i]);
    EXPECT_LE(a[i], hi[i]);
    EXPECT_LE(std::abs(a[i] - x0[i]), 0.5 * 0.75 + 1e-12);
  }
}

TEST(Report, QuantilesAndSummary) {
  EXPECT_DOUBLE_EQ(Quantile({3, 1, 2, 4}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Quantile({3, 1, 2, 4}, 0.25), 1.75);
  EXPECT_TRUE(std::isnan(Quantile({}, 0.5)));
  std::vector<json> recs{
      {{"request", "a"}, {"variant", "x"}, {"success", true}, {"wall_time_s", 1.0}, {"cost", {{"total", 10.0}}}},
      {{"request", "a"}, {"variant", "y"}, {"success", true}, {"wall_time_s", 2.0}, {"cost", {{"total", 12.0}}}},
      {{"request", "b"}, {"variant", "x"}, {"success", false}, {"wall_time_s", 3.0}, {"cost", {{"total", 1.0}}}},
      {{"request", "b"}, {"variant", "y"}, {"success", true}, {"wall_time_s", 4.0}, {"cost", {{"total", 5.0}}}}};
  const auto s = Summarise(recs, {ParseVariant("ipopt"), ParseVariant("slsqp")});
  ASSERT_EQ(s.size(), 2u);  // names "ipopt", "slsqp" match no record: zero runs
  EXPECT_EQ(s[0].runs, 0);
  Variant x = ParseVariant("ipopt"), y = ParseVariant("slsqp");
  x.name = "x";
  y.name = "y";
  const auto t = Summarise(recs, {x, y});
  EXPECT_EQ(t[0].runs, 2);
  EXPECT_DOUBLE_EQ(t[0].success_fraction, 0.5);
  EXPECT_DOUBLE_EQ(t[0].best_fraction, 0.5);  // best on a; on b it failed (its lower cost does not count)
  EXPECT_DOUBLE_EQ(t[1].best_fraction, 0.5);  // best on b only
  EXPECT_DOUBLE_EQ(t[1].median_time, 3.0);
  EXPECT_NE(SummaryMarkdown(t).find("| x | 2 | 50 % (1) |"), std::string::npos) << SummaryMarkdown(t);
}

TEST_F(BenchCli, GeneratesSeededVariationsWithinTheDocumentedRanges) {
  Generate(3, 5, Path("a"));
  Generate(3, 5, Path("b"));
  Generate(2, 6, Path("c"));
  const json gen = ReadJson(Path("a") + "/generation.json");
  ASSERT_EQ(gen["problems"].size(), 3u);
  EXPECT_DOUBLE_EQ(gen["ranges"]["obstacle_yaw_rad"].get<double>(), 0.35);
  const json base = ReadJson(Source("model/assets/scenes/stack_obstacle.json"));
  for (int i = 0; i < 3; ++i) {
    const std::string name = "stack_obstacle_00" + std::to_string(i) + ".json";
    const std::string a = Read(Path("a") + "/" + name);
    EXPECT_EQ(a, Read(Path("b") + "/" + name)) << "same seed, same request";
    const json r = json::parse(a);
    EXPECT_EQ(r["seed"].get<long long>(), 5LL * 1000003 + i);
    std::map<std::string, json> objects;
    for (const json& o : r["scene"]["objects"]) objects[o["name"]] = o;
    for (const json& o : base["objects"]) {
      const json& g = objects.at(o["name"]);
      const double range = o.value("role", "object") == "obstacle" ? 0.03 : o.value("role", "object") == "table" ? 0 : 0.04;
      for (int k = 0; k < 2; ++k)
        EXPECT_LE(std::abs(g["pose"]["xyz"][k].get<double>() - o["pose"]["xyz"][k].get<double>()), range + 1e-12)
            << o["name"];
      if (o.value("role", "") == "obstacle") {
        const double yaw = g["pose"]["rpy"][2].get<double>();
        EXPECT_LE(std::abs(yaw), 0.35);
        const double sx = g["shapes"][0]["size"][0].get<double>() / o["shapes"][0]["size"][0].get<double>();
        EXPECT_GE(sx, 0.8 - 1e-12);
        EXPECT_LE(sx, 1.2 + 1e-12);
      }
    }
    EXPECT_TRUE(r["scene"]["robot"]["q0"].contains("left_elbow"));
  }
  EXPECT_NE(Read(Path("a") + "/stack_obstacle_000.json"), Read(Path("c") + "/stack_obstacle_000.json"));
  EXPECT_NE(Read(Path("a") + "/stack_obstacle_000.json"), Read(Path("a") + "/stack_obstacle_001.json"));
  // The set is self-contained: the primitive sits beside the requests.
  EXPECT_TRUE(fs::exists(Path("a") + "/stack.primitive.json"));
}

// 2 requests × 3 variants × 2 repeats in 2 worker processes.
TEST_F(BenchCli, SmallBenchmarkAgreesWithSolveAndConvertsToOmplDatabase) {
  const std::string set = Generate(2, 11, Path("set"));
  const RunResult bench = Motif("bench --requests " + set + " --solvers ipopt,slsqp,lbfgs/starts=2 --repeat 2 --jobs 2 --out " +
                                    Path("out"),
                                false);
  ASSERT_EQ(bench.status, 0) << bench.output;
  // The summary table on stdout is the one in summary.md.
  const std::string md = Read(Path("out") + "/summary.md");
  const auto table_start = bench.output.find("| variant |");
  ASSERT_NE(table_start, std::string::npos) << bench.output;
  const std::string table = bench.output.substr(table_start, bench.output.find("\n\n", table_start) - table_start);
  EXPECT_NE(md.find(table), std::string::npos) << table;
  for (const char* v : {"| ipopt | 4 |", "| slsqp | 4 |", "| lbfgs/starts=2 | 4 |"}) EXPECT_NE(table.find(v), std::string::npos) << v;
  EXPECT_NE(md.find("Multi-start"), std::string::npos);

  std::vector<std::string> header;
  const auto rows = ReadCsv(Path("out") + "/results.csv", &header);
  ASSERT_EQ(rows.size(), 12u);
  for (const char* c : {"request", "variant", "repeat", "status", "success", "cost_total", "cost_imitation",
                        "cost_collision", "cost_joint_limits", "cost_final_target", "cost_smoothness", "min_clearance",
                        "joint_limit_margin", "iterations", "evaluations", "gradient_evaluations", "wall_time_s"})
    EXPECT_NE(std::find(header.begin(), header.end(), c), header.end()) << c;

  // Every row agrees with `motif solve` on the same request and backend (the multi-start
  // variant's first start is that solve; its kept result is no worse).
  std::map<std::string, json> solved;
  const auto runs = [&] {
    std::vector<json> out;
    std::istringstream in(Read(Path("out") + "/runs.jsonl"));
    for (std::string line; std::getline(in, line);) out.push_back(json::parse(line));
    return out;
  }();
  ASSERT_EQ(runs.size(), 12u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& row = rows[i];
    const std::string backend = row.at("variant").substr(0, row.at("variant").find('/'));
    const std::string key = row.at("request") + "|" + backend;
    if (!solved.count(key)) {
      const RunResult s = Motif("solve " + set + "/" + row.at("request") + ".json --solver " + backend + " --json", false);
      ASSERT_TRUE(s.status == 0 || s.status == 1) << s.output;
      solved[key] = json::parse(s.output);
    }
    const json& ref = solved[key];
    const double total = std::stod(row.at("cost_total"));
    const double ref_total = ref["cost"]["total"].get<double>();
    if (row.at("variant") == "lbfgs/starts=2") {
      ASSERT_EQ(runs[i]["starts"].size(), 2u);
      EXPECT_NEAR(runs[i]["starts"][0]["total"].get<double>(), ref_total, 1e-9 * std::abs(ref_total)) << key;
      EXPECT_EQ(runs[i]["starts"][0]["status"], ref["status"]) << key;
      if (row.at("success") == "1" && runs[i]["starts"][0]["success"].get<bool>()) {
        EXPECT_LE(total, ref_total + 1e-9);
      }
    } else {
      EXPECT_EQ(row.at("status"), ref["status"].get<std::string>()) << key;
      EXPECT_NEAR(total, ref_total, 1e-9 * std::abs(ref_total)) << key;
      EXPECT_EQ(std::stoi(row.at("iterations")), ref["stats"]["iterations"].get<int>()) << key;
      EXPECT_EQ(std::stoi(row.at("evaluations")), ref["stats"]["evaluations"].get<int>()) << key;
      EXPECT_NEAR(std::stod(row.at("cost_imitation")), ref["cost"]["imitation"].get<double>(),
                  1e-9 * std::abs(ref["cost"]["imitation"].get<double>()) + 1e-12);
      if (ref["min_clearance"].is_number()) {
        EXPECT_NEAR(std::stod(row.at("min_clearance")), ref["min_clearance"].get<double>(), 1e-9) << key;
      }
    }
    // Success re-checked: converged, clearance kept, limits held.
    if (row.at("success") == "1") {
      EXPECT_EQ(row.at("status"), "converged");
      EXPECT_GE(std::stod(row.at("min_clearance")), std::stod(row.at("clearance")));
      EXPECT_GE(std::stod(row.at("joint_limit_margin")), 0.0);
    } else {
      EXPECT_NE(row.at("check"), "ok");
    }
  }
  // The two repeats give the same results (only times differ).
  for (std::size_t i = 0; i + 1 < rows.size(); i += 2) {
    EXPECT_EQ(rows[i].at("repeat"), "0");
    EXPECT_EQ(rows[i + 1].at("repeat"), "1");
    EXPECT_EQ(rows[i].at("cost_total"), rows[i + 1].at("cost_total"));
    EXPECT_EQ(rows[i].at("status"), rows[i + 1].at("status"));
  }
  for (const char* svg : {"variants.svg", "convergence.svg"}) {
    const std::string s = Read(Path("out") + "/" + svg);
    EXPECT_NE(s.find("<svg"), std::string::npos) << svg;
    EXPECT_NE(s.find("lbfgs/starts=2"), std::string::npos) << svg;
  }

  // The OMPL log through the real tool, and the database it makes.
  const RunResult conv = Shell("cd " + Path("out") + " && ompl_benchmark_statistics benchmark.log -d bench.db 2>&1");
  ASSERT_EQ(conv.status, 0) << "ompl_benchmark_statistics (Debian package ompl-demos, installed by .ci/setup): "
                            << conv.output;
  const RunResult q = Shell(
      "python3 -c \"import sqlite3,sys; c=sqlite3.connect(sys.argv[1]); "
      "[print(n, k, s, m) for n, k, s, m in c.execute('SELECT p.name, COUNT(*), SUM(r.solved), COUNT(DISTINCT r.request) "
      "FROM runs r JOIN plannerConfigs p ON r.plannerid = p.id GROUP BY p.name ORDER BY p.name')]; "
      "print('progress', c.execute('SELECT COUNT(*) FROM progress').fetchone()[0]); "
      "print('experiments', c.execute('SELECT COUNT(*) FROM experiments').fetchone()[0])\" " +
      Path("out") + "/bench.db 2>&1");
  ASSERT_EQ(q.status, 0) << q.output;
  std::map<std::string, int> successes;
  for (const auto& row : rows) successes[row.at("variant")] += row.at("success") == "1";
  for (const char* v : {"ipopt", "lbfgs/starts=2", "slsqp"}) {
    const std::string line = std::string(v) + " 4 " + std::to_string(successes[v]) + " 2\n";
    EXPECT_NE(q.output.find(line), std::string::npos) << line << " in\n" << q.output;
  }
  EXPECT_NE(q.output.find("experiments 1"), std::string::npos) << q.output;
  EXPECT_EQ(q.output.find("progress 0\n"), std::string::npos) << q.output;
}

TEST_F(BenchCli, JobsChangeNoResult) {
  const std::string set = Generate(1, 3, Path("set"), 10);
  std::vector<std::vector<std::map<std::string, std::string>>> tables;
  for (int jobs : {1, 3}) {
    const std::string out = Path("out" + std::to_string(jobs));
    const RunResult r = Motif("bench --requests " + set + " --solvers ipopt,mma,slsqp/fd --jobs " + std::to_string(jobs) +
                              " --out " + out);
    ASSERT_EQ(r.status, 0) << r.output;
    tables.push_back(ReadCsv(out + "/results.csv"));
  }
  ASSERT_EQ(tables[0].size(), 3u);
  ASSERT_EQ(tables[1].size(), 3u);
  for (std::size_t i = 0; i < 3; ++i)
    for (const auto& [col, value] : tables[0][i])
      if (col != "wall_time_s" && col != "worker_time_s" && col != "cpu_time_s") {
        EXPECT_EQ(value, tables[1][i].at(col)) << col;
      }
}

// A worker killed from outside: its run is a "failed" row saying so; the others still run.
TEST_F(BenchCli, KilledWorkerIsRecordedAsFailed) {
  const std::string set = Generate(1, 4, Path("set"), 40);
  const std::string out = Path("out");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl(MOTIF_EXE, MOTIF_EXE, "bench", "--requests", set.c_str(), "--solvers", "ipopt,lbfgs", "--jobs", "1", "--out",
          out.c_str(), nullptr);
    _exit(127);
  }
  // Find the first worker (a child of the bench process) and kill it.
  pid_t worker = -1;
  const std::string children = "/proc/" + std::to_string(pid) + "/task/" + std::to_string(pid) + "/children";
  for (int i = 0; i < 2000 && worker < 0; ++i) {
    std::ifstream in(children);
    if (in >> worker) break;
    worker = -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_GT(worker, 0) << "no worker process appeared";
  kill(worker, SIGKILL);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const auto rows = ReadCsv(out + "/results.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].at("variant"), "ipopt");
  EXPECT_EQ(rows[0].at("status"), "failed");
  EXPECT_EQ(rows[0].at("success"), "0");
  EXPECT_NE(rows[0].at("message").find("worker died: signal 9"), std::string::npos) << rows[0].at("message");
  EXPECT_EQ(rows[1].at("variant"), "lbfgs");
  EXPECT_NE(rows[1].at("status"), "failed");
  EXPECT_FALSE(rows[1].at("cost_total").empty());
}

// --via-dds: the same runs through a real `motif serve` on this test's own loopback domain give
// the same rows as local workers.
TEST_F(BenchCli, ViaDdsAgreesWithLocalWorkers) {
  test::IsolateDds(Source("service/dds/cyclonedds-loopback.xml"));  // support/dds_isolation.h: only our server answers
  const int domain = 220 + static_cast<int>(getpid() % 10);
  const std::string set = Generate(1, 8, Path("set"), 10);
  const pid_t server = fork();
  ASSERT_GE(server, 0);
  if (server == 0) {
    const std::string d = std::to_string(domain);
    execl(MOTIF_EXE, MOTIF_EXE, "serve", "--domain", d.c_str(), "--workers", "2", nullptr);
    _exit(127);
  }
  const RunResult remote = Motif("bench --requests " + set + " --solvers ipopt,slsqp --via-dds --domain " +
                                 std::to_string(domain) + " --jobs 2 --out " + Path("remote"));
  const RunResult local = Motif("bench --requests " + set + " --solvers ipopt,slsqp --out " + Path("local"));
  const RunResult multi = Motif("bench --requests " + set + " --solvers ipopt/starts=2 --via-dds --domain " +
                                std::to_string(domain) + " --out " + Path("multi"));
  kill(server, SIGTERM);
  int st = 0;
  for (int i = 0; i < 500 && waitpid(server, &st, WNOHANG) == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (waitpid(server, &st, WNOHANG) == 0) {
    kill(server, SIGKILL);
    waitpid(server, &st, 0);
  }
  ASSERT_EQ(remote.status, 0) << remote.output;
  ASSERT_EQ(local.status, 0) << local.output;
  EXPECT_EQ(multi.status, 2);
  EXPECT_NE(multi.output.find("starts"), std::string::npos) << multi.output;
  const auto r = ReadCsv(Path("remote") + "/results.csv");
  const auto l = ReadCsv(Path("local") + "/results.csv");
  ASSERT_EQ(r.size(), 2u);
  ASSERT_EQ(l.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i)
    for (const char* c : {"request", "variant", "status", "success", "cost_total", "iterations", "evaluations",
                          "min_clearance", "check"})
      EXPECT_EQ(r[i].at(c), l[i].at(c)) << c;
}

// Rows reach runs.partial.jsonl as they finish: a benchmark killed after its first row keeps
// that row, and --resume runs only the rest (the kept row is not solved again) and gives the
// table an uninterrupted run gives. A resume of another benchmark is refused.
TEST_F(BenchCli, KilledBenchmarkResumesFromItsFinishedRows) {
  const std::string set = Generate(1, 5, Path("set"), 10);
  const std::string out = Path("out");
  const fs::path partial = fs::path(out) / "runs.partial.jsonl";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    // lbfgs first (fast), then a slow finite-difference run that is killed.
    execl(MOTIF_EXE, MOTIF_EXE, "bench", "--requests", set.c_str(), "--solvers", "lbfgs,slsqp/fd,mma", "--jobs", "1",
          "--time-limit", "30", "--out", out.c_str(), nullptr);
    _exit(127);
  }
  auto lines = [&] {
    std::ifstream in(partial);
    std::vector<std::string> v;
    for (std::string l; std::getline(in, l);) v.push_back(l);
    return v;
  };
  for (int i = 0; i < 6000 && lines().size() < 2; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::vector<pid_t> workers;
  {
    std::ifstream in("/proc/" + std::to_string(pid) + "/task/" + std::to_string(pid) + "/children");
    for (pid_t w; in >> w;) workers.push_back(w);
  }
  kill(pid, SIGKILL);
  for (pid_t w : workers) kill(w, SIGKILL);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  const auto kept = lines();
  ASSERT_GE(kept.size(), 2u) << "no row was written before the kill";
  const json header = json::parse(kept[0]);
  EXPECT_TRUE(header.contains("motif_bench")) << kept[0];
  const json first = json::parse(kept[1]);
  EXPECT_EQ(first.at("variant"), "lbfgs");
  EXPECT_FALSE(fs::exists(fs::path(out) / "results.csv"));

  // Another benchmark in the same directory is refused, naming the file.
  RunResult r = Motif("bench --requests " + set + " --solvers lbfgs,mma --resume --out " + out);
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("runs.partial.jsonl"), std::string::npos) << r.output;

  r = Motif("bench --requests " + set + " --solvers lbfgs,slsqp/fd,mma --time-limit 30 --resume --out " + out);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(Read(fs::path(out) / "summary.md").find("resumed: " + std::to_string(kept.size() - 1) + " runs"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(partial));
  const auto rows = ReadCsv(out + "/results.csv");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].at("variant"), "lbfgs");
  EXPECT_EQ(rows[1].at("variant"), "slsqp/fd");
  EXPECT_EQ(rows[2].at("variant"), "mma");
  // The kept row is the one the killed run wrote, not a new solve.
  std::ifstream jl(fs::path(out) / "runs.jsonl");
  std::string line;
  ASSERT_TRUE(std::getline(jl, line));
  EXPECT_EQ(json::parse(line), first);
  for (const auto& row : rows) EXPECT_NE(row.at("status"), "failed") << row.at("variant");
}

TEST_F(BenchCli, BadInputExitsWithStatusTwoNamingIt) {
  const std::string req = Source("service/requests/stack_left.json");
  RunResult r = Motif("bench --requests " + req + " --solvers ipopt,newton --out " + Path("o"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("newton"), std::string::npos) << r.output;
  r = Motif("bench --requests " + Path("missing.json") + " --solvers ipopt --out " + Path("o"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("missing.json"), std::string::npos) << r.output;
  r = Motif("bench --requests " + req + " --solvers ipopt --repeat 0 --out " + Path("o"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--repeat"), std::string::npos) << r.output;
  r = Motif("bench-gen --scene " + Path("none.json") + " --count 2 --seed 1 --out " + Path("g"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("none.json"), std::string::npos) << r.output;
  r = Motif("bench-gen --scene " + Source("model/assets/scenes/stack_obstacle.json") + " --count 0 --seed 1 --out " +
            Path("g"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--count"), std::string::npos) << r.output;
  std::ofstream(Path("bad_variants.json")) << R"({"x": {"spec": "ipopt/starts=many"}})";
  r = Motif("bench --requests " + req + " --variants " + Path("bad_variants.json") + " --solvers x --out " + Path("o"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("starts"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace motif::batch
