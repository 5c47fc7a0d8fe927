// The command-line tool as a user meets it: exit codes, messages naming the file, no partial
// output, identical files for any thread count, and files that other readers accept.
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "broken_scenes.h"
#include "cli_fixture.h"

namespace {

namespace fs = std::filesystem;
using wellspaced::test::Cli;
using wellspaced::test::Outcome;
using wellspaced::test::readFile;

TEST_F(Cli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("generate").code, 2);
  EXPECT_EQ(run("generate " + example("uniform-cube.json")).code, 2);  // no -o
  EXPECT_EQ(run("frobnicate x").code, 2);
  EXPECT_EQ(run("generate " + example("uniform-cube.json") + " -o x.ply --threads -3").code, 2);
}

TEST_F(Cli, HelpAndVersion) {
  const Outcome v = run("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_EQ(v.out, "wellspaced 0.1.0\n");
  const Outcome h = run("--help");
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("generate"), std::string::npos);
  const Outcome gh = run("generate --help");
  EXPECT_EQ(gh.code, 0);
  EXPECT_NE(gh.out.find("--quiet"), std::string::npos);
}

/// The launcher (WELLSPACED_CLI) copied into the test's folder, beside a stand-in for the tool
/// that prints its arguments and GLIBC_TUNABLES, run with these tunables set (or none).
Outcome launchStandIn(const fs::path& dir, const char* tunables, const std::string& args) {
  fs::copy_file(WELLSPACED_CLI, dir / "wellspaced", fs::copy_options::overwrite_existing);
  const fs::path standIn = dir / "wellspaced-cli";
  std::ofstream(standIn) << "#!/bin/sh\nprintf 'args:'\nfor a in \"$@\"; do printf ' [%s]' \"$a\"; done\n"
                            "echo\necho \"tunables: $GLIBC_TUNABLES\"\nexit 3\n";
  fs::permissions(standIn, fs::perms::owner_all);
  const fs::path out = dir / "out.txt", err = dir / "err.txt";
  const std::string env = tunables ? std::string("GLIBC_TUNABLES='") + tunables + "' " : "env -u GLIBC_TUNABLES ";
  const int status =
      std::system((env + (dir / "wellspaced").string() + " " + args + " >" + out.string() + " 2>" + err.string()).c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, readFile(out), readFile(err)};
}

TEST_F(Cli, LauncherStartsTheToolOnHugePagesWithItsArguments) {
  Outcome o = launchStandIn(dir_, nullptr, "generate 'a b' -o x.ply");
  EXPECT_EQ(o.code, 3);  // the tool's
  EXPECT_EQ(o.out, "args: [generate] [a b] [-o] [x.ply]\ntunables: glibc.malloc.hugetlb=1\n");
  o = launchStandIn(dir_, "glibc.malloc.check=0", "--version");
  EXPECT_EQ(o.out, "args: [--version]\ntunables: glibc.malloc.check=0:glibc.malloc.hugetlb=1\n");
  o = launchStandIn(dir_, "glibc.malloc.hugetlb=0", "--version");  // the user's setting wins
  EXPECT_EQ(o.out, "args: [--version]\ntunables: glibc.malloc.hugetlb=0\n");
}

TEST_F(Cli, LauncherWithoutTheToolSaysWhichFileIsMissing) {
  const fs::path alone = dir_ / "alone";
  fs::create_directories(alone);
  fs::copy_file(WELLSPACED_CLI, alone / "wellspaced");
  const fs::path err = dir_ / "err.txt";
  const int status = std::system(((alone / "wellspaced").string() + " --version 2>" + err.string()).c_str());
  EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 1);
  EXPECT_EQ(readFile(err), "wellspaced: cannot run " + (alone / "wellspaced-cli").string() + " (No such file or directory)\n");
}

TEST_F(Cli, BadSceneExitsWithOneNamesTheFileAndWritesNothing) {
  const fs::path scene = write("bad.json", R"({"domain": {"sphere": {"center": [0,0,0], "radius": -1}},
                                               "spacing": {"constant": 0.1}})");
  const fs::path out = dir_ / "seeds.ply";
  const Outcome o = run("generate " + scene.string() + " -o " + out.string() + " --report " + (dir_ / "r.json").string());
  EXPECT_EQ(o.code, 1);
  EXPECT_EQ(o.err, "wellspaced: error: " + scene.string() + ": /domain/sphere/radius: expected a positive number, got -1\n");
  EXPECT_EQ(entries(), std::vector<std::string>{"bad.json"});
}

TEST_F(Cli, EveryBrokenSceneExitsWithOneAndItsMessageAndLeavesNoFile) {
  for (const auto& c : wellspaced::test::brokenScenes()) {
    SCOPED_TRACE(c.name);
    const fs::path scene = write("bad.json", c.text);
    const Outcome o = run("generate " + scene.string() + " -o " + (dir_ / "seeds.ply").string() + " --report " +
                          (dir_ / "r.json").string());
    EXPECT_EQ(o.code, 1);
    // The library's message names "bad.json"; the tool names the path it was given.
    std::string expected = c.message;
    expected.replace(0, std::string("bad.json").size(), scene.string());
    EXPECT_EQ(o.err, "wellspaced: error: " + expected + "\n");
    EXPECT_EQ(entries(), std::vector<std::string>{"bad.json"});
  }
}

TEST_F(Cli, MissingSceneAndBadOutputName) {
  const Outcome missing = run("generate " + (dir_ / "none.json").string() + " -o " + (dir_ / "s.ply").string());
  EXPECT_EQ(missing.code, 1);
  EXPECT_EQ(missing.err, "wellspaced: error: " + (dir_ / "none.json").string() +
                             ": cannot read the file (No such file or directory)\n");
  const Outcome ext = run("generate " + example("uniform-cube.json") + " -o " + (dir_ / "s.vtk").string());
  EXPECT_EQ(ext.code, 1);
  EXPECT_EQ(ext.err, "wellspaced: error: " + (dir_ / "s.vtk").string() +
                         ": expected an output name ending in .xyz or .ply, got \".vtk\"\n");
  const Outcome dir = run("generate " + example("graded-bracket.json") + " -q -o " + (dir_ / "no/such/dir/s.ply").string());
  EXPECT_EQ(dir.code, 1);
  EXPECT_NE(dir.err.find((dir_ / "no/such/dir/s.ply").string() + ": cannot write the file"), std::string::npos);
  EXPECT_TRUE(entries().empty());
}

TEST_F(Cli, LimitsAreRefusedBeforeWork) {
  const fs::path scene = write("huge.json", R"({"domain": {"box": {"min": [0,0,0], "max": [1,1,1]}},
                                                "spacing": {"constant": 0.0001}})");
  const Outcome o = run("generate " + scene.string() + " -q -o " + (dir_ / "s.ply").string());
  EXPECT_EQ(o.code, 1);
  EXPECT_EQ(o.err, "wellspaced: refused: the spacing needs at least about 1e+10 points, more than the limit "
                   "1e+08; coarsen the spacing or raise the point limit\n");
  // A scene within the estimate but beyond a small limit is refused by the octree's count.
  const Outcome small = run("generate " + example("graded-bracket.json") + " -q --max-points 2000 -o " +
                            (dir_ / "s.ply").string());
  EXPECT_EQ(small.code, 1);
  EXPECT_EQ(small.err.rfind("wellspaced: refused: the spacing needs more than ", 0), 0u) << small.err;
  EXPECT_EQ(entries(), std::vector<std::string>{"huge.json"});
}

TEST_F(Cli, SameSeedSameFilesForAnyThreadCount) {
  const std::string scene = example("graded-bracket.json");
  for (const char* ext : {"ply", "xyz"}) {
    const fs::path a = dir_ / (std::string("one.") + ext), b = dir_ / (std::string("two.") + ext);
    ASSERT_EQ(run("generate " + scene + " -q --threads 1 -o " + a.string()).code, 0);
    ASSERT_EQ(run("generate " + scene + " -q --threads 2 -o " + b.string()).code, 0);
    const std::string fa = readFile(a), fb = readFile(b);
    EXPECT_GT(fa.size(), 10000u);
    EXPECT_TRUE(fa == fb) << ext << " files differ between 1 and 2 threads";
  }
  const fs::path c = dir_ / "other.ply";
  ASSERT_EQ(run("generate " + scene + " -q --seed 99 -o " + c.string()).code, 0);
  EXPECT_FALSE(readFile(c) == readFile(dir_ / "one.ply"));
}

// --stream writes what generate writes in memory, byte for byte, with the same report but its
// times, for any thread count; limits are refused as in memory and leave no file.
TEST_F(Cli, StreamWritesTheSameFilesAndReport) {
  const std::string scene = example("graded-bracket.json");
  const Outcome help = run("generate --help");
  EXPECT_NE(help.out.find("--stream"), std::string::npos);
  auto untimed = [&](const fs::path& report) {
    nlohmann::json j = nlohmann::json::parse(readFile(report));
    j.erase("seconds");
    j.erase("threads");
    j["boundary"].erase("seconds");
    j["filter"].erase("cpu_seconds");
    return j;
  };
  for (const char* ext : {"ply", "xyz"}) {
    SCOPED_TRACE(ext);
    const fs::path memory = dir_ / (std::string("memory.") + ext), memoryReport = dir_ / "memory.json";
    ASSERT_EQ(run("generate " + scene + " -q -o " + memory.string() + " --report " + memoryReport.string()).code, 0);
    for (const char* threads : {"1", "2"}) {
      SCOPED_TRACE(std::string("threads ") + threads);
      const fs::path streamed = dir_ / (std::string("streamed.") + ext), streamedReport = dir_ / "streamed.json";
      ASSERT_EQ(run("generate " + scene + " -q --stream --threads " + threads + " -o " + streamed.string() +
                    " --report " + streamedReport.string())
                    .code,
                0);
      const std::string a = readFile(memory), b = readFile(streamed);
      EXPECT_GT(a.size(), 10000u);
      EXPECT_TRUE(a == b) << "the streamed file differs";
      EXPECT_EQ(untimed(memoryReport), untimed(streamedReport));
    }
  }
  EXPECT_NE(readFile(dir_ / "memory.ply").find("\nelement vertex 0000000000000"), std::string::npos);
  const fs::path limited = dir_ / "limited.ply";
  const Outcome small = run("generate " + scene + " -q --stream --max-points 2000 -o " + limited.string());
  EXPECT_EQ(small.code, 1);
  EXPECT_EQ(small.err.rfind("wellspaced: refused: the spacing needs more than ", 0), 0u) << small.err;
  EXPECT_FALSE(fs::exists(limited));
}

TEST_F(Cli, ReportHasTheSpecKeysAndQuietIsSilent) {
  const fs::path out = dir_ / "s.xyz", report = dir_ / "r.json";
  const Outcome o = run("generate " + example("graded-bracket.json") + " --quiet -o " + out.string() + " --report " +
                        report.string());
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(o.err, "");
  EXPECT_EQ(o.out, "");
  const auto r = nlohmann::json::parse(readFile(report));
  for (const char* key : {"points", "lipschitz", "beta", "scale", "delta", "voxel_size", "octree_leaves", "candidates", "seconds"})
    EXPECT_TRUE(r.contains(key)) << key;
  // The scene's formula: grading 0.4 is the largest, beta 0.35: scaled by 0.35 / 0.4.
  EXPECT_DOUBLE_EQ(r["lipschitz"].get<double>(), 0.4);
  EXPECT_NEAR(r["scale"].get<double>(), 0.875, 1e-12);
  EXPECT_NEAR(r["delta"].get<double>(), 2.35, 1e-12);
  std::size_t lines = 0;
  std::ifstream in(out);
  for (std::string line; std::getline(in, line);) {
    double x, y, z;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf %lf %lf", &x, &y, &z), 3) << line;
    ++lines;
  }
  EXPECT_EQ(lines, r["points"].get<std::size_t>());
  EXPECT_GT(r["candidates"].get<double>(), r["points"].get<double>());
  // The filter's split: the lattice tiles' candidates among all, and the workers' thread seconds.
  const auto& filter = r["filter"];
  EXPECT_LE(filter["lattice_candidates"].get<double>(), r["candidates"].get<double>());
  EXPECT_LE(filter["lattice_tiles"].get<double>(), filter["tiles"].get<double>());
  double threadSeconds = 0;
  for (const char* part : {"candidates", "halo", "select"}) {
    EXPECT_GE(filter["cpu_seconds"][part].get<double>(), 0) << part;
    threadSeconds += filter["cpu_seconds"][part].get<double>();
  }
  EXPECT_GT(threadSeconds, 0);
}

TEST_F(Cli, ReportCountsTheLatticeTilesOfAUniformCube) {
  // One g everywhere: every tile whose leaves share a level goes through its lattice.
  const fs::path report = dir_ / "r.json";
  ASSERT_EQ(run("generate " + example("uniform-cube.json") + " -q -o " + (dir_ / "s.ply").string() + " --report " +
                report.string())
                .code,
            0);
  const auto r = nlohmann::json::parse(readFile(report));
  EXPECT_GT(r["filter"]["lattice_tiles"].get<double>(), 0.9 * r["filter"]["tiles"].get<double>());
  EXPECT_GT(r["filter"]["lattice_candidates"].get<double>(), 0.9 * r["candidates"].get<double>());
  EXPECT_EQ(r["filter"]["gap_filling"], "two_blockers");  // the default
}

TEST_F(Cli, TwoBlockerGapFillingIsReportedAndAddsGapSeeds) {
  // A graded scene: its gaps filled with one blocker, then two.
  auto gapSeeds = [&](const std::string& generator, const char* expectedMode) {
    const fs::path scene = write("graded.json", R"({"domain": {"box": {"min": [0,0,0], "max": [1,1,1]}},
        "spacing": {"point": {"at": [0.5, 0.5, 0.5], "size": 0.01, "grading": 0.3}}, "generator": )" +
                                                       generator + "}");
    const fs::path report = dir_ / "r.json";
    EXPECT_EQ(run("generate " + scene.string() + " -q -o " + (dir_ / "s.ply").string() + " --report " +
                  report.string())
                  .code,
              0);
    const auto r = nlohmann::json::parse(readFile(report));
    EXPECT_EQ(r["filter"]["gap_filling"], expectedMode);
    return r["filter"]["gap_seeds"].get<double>();
  };
  const double one = gapSeeds(R"({"gap_filling": "one_blocker"})", "one_blocker");
  const double two = gapSeeds(R"({"gap_filling": "two_blockers"})", "two_blockers");
  EXPECT_GT(one, 0);
  EXPECT_GT(two, one);
  EXPECT_EQ(gapSeeds(R"({"gap_filling": "off"})", "off"), 0);
  // The option overrides the scene's key.
  const fs::path report = dir_ / "r.json";
  ASSERT_EQ(run("generate " + (dir_ / "graded.json").string() + " -q --gap-filling two_blockers -o " +
                (dir_ / "s.ply").string() + " --report " + report.string())
                .code,
            0);
  const auto r = nlohmann::json::parse(readFile(report));
  EXPECT_EQ(r["filter"]["gap_filling"], "two_blockers");
  EXPECT_EQ(r["filter"]["gap_seeds"].get<double>(), two);
  const auto bad = run("generate " + (dir_ / "graded.json").string() + " -q --gap-filling three -o " +
                       (dir_ / "s.ply").string());
  EXPECT_NE(bad.code, 0);
  EXPECT_NE(bad.err.find("--gap-filling"), std::string::npos) << bad.err;
}

TEST_F(Cli, PlyIsReadByAnIndependentReader) {
  const char* python = "/usr/bin/python3";
  if (std::system((std::string(python) + " -c 'import meshio' 2>/dev/null").c_str()) != 0)
    GTEST_SKIP() << "Debian's python3-meshio is not installed";
  const fs::path ply = dir_ / "s.ply", xyz = dir_ / "s.xyz";
  ASSERT_EQ(run("generate " + example("graded-bracket.json") + " -q -o " + ply.string()).code, 0);
  ASSERT_EQ(run("generate " + example("graded-bracket.json") + " -q -o " + xyz.string()).code, 0);
  const fs::path script = write("read.py",
                                "import sys, meshio, numpy\n"
                                "from scipy.spatial import cKDTree\n"
                                "m = meshio.read(sys.argv[1])\n"
                                "x = numpy.loadtxt(sys.argv[2])\n"
                                "assert m.points.shape == x.shape, (m.points.shape, x.shape)\n"
                                "assert (m.points == x).all()\n"
                                "g = m.point_data['spacing']\n"
                                "assert (g > 0).all()\n"
                                "# spacing, independently: every pair closer than g(p) is examined\n"
                                "t = cKDTree(x)\n"
                                "worst = numpy.inf\n"
                                "for i, nbrs in enumerate(t.query_ball_point(x, g)):\n"
                                "    for j in nbrs:\n"
                                "        if j != i:\n"
                                "            worst = min(worst, numpy.linalg.norm(x[i] - x[j]) / min(g[i], g[j]))\n"
                                "assert worst >= 1.0, worst\n"
                                "print(len(x))\n");
  const std::string cmd = std::string(python) + " " + script.string() + " " + ply.string() + " " + xyz.string() +
                          " > " + (dir_ / "py.txt").string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << readFile(dir_ / "py.txt");
  EXPECT_GT(std::stoul(readFile(dir_ / "py.txt")), 10000u);
}

}  // namespace
