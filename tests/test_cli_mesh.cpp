// `wellspaced mesh`, `check` and `poisson` as a user meets them: exit codes 0 / 1 / 2, messages
// naming the file, nothing written on failure, --quiet, and a certificate that passes generated
// seeds and fails sets that break the guarantees, with what failed.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_fixture.h"

namespace {

namespace fs = std::filesystem;
using wellspaced::test::Cli;
using wellspaced::test::Outcome;
using wellspaced::test::readFile;

/// A small graded scene: a box minus a ball, a few thousand seeds.
const char* kScene = R"({"domain": {"difference": [{"box": {"min": [0,0,0], "max": [1,1,0.5]}},
                                                    {"sphere": {"center": [1,1,0.5], "radius": 0.4}}]},
                         "spacing": {"min": [{"constant": 0.08},
                                             {"point": {"at": [0.3,0.3,0.25], "size": 0.02, "grading": 0.3}}]}})";

class MeshCli : public Cli {
 protected:
  void SetUp() override {
    Cli::SetUp();
    scene_ = write("scene.json", kScene).string();
    seeds_ = (dir_ / "seeds.xyz").string();
    ASSERT_EQ(run("generate " + scene_ + " -q -o " + seeds_).code, 0);
  }
  std::vector<std::string> seedLines() {
    std::vector<std::string> lines;
    std::istringstream in(readFile(seeds_));
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    return lines;
  }
  fs::path writeLines(const char* name, const std::vector<std::string>& lines) {
    std::string text;
    for (const auto& l : lines) text += l + "\n";
    return write(name, text);
  }
  std::string scene_, seeds_;
};

TEST_F(MeshCli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(run("mesh").code, 2);
  EXPECT_EQ(run("mesh " + scene_).code, 2);  // no -o
  EXPECT_EQ(run("mesh " + scene_ + " -o m.vtu --keep middle").code, 2);
  EXPECT_EQ(run("check " + scene_).code, 2);  // no seeds
  EXPECT_EQ(run("check " + scene_ + " " + seeds_ + " --coverage nowhere").code, 2);
  EXPECT_EQ(run("poisson " + scene_ + " -o p.ply").code, 2);  // neither -n nor --match
  EXPECT_EQ(run("poisson " + scene_ + " -n 5 --match " + seeds_ + " -o p.ply").code, 2);
  for (const char* sub : {"mesh", "check", "poisson"}) {
    const Outcome h = run(std::string(sub) + " --help");
    EXPECT_EQ(h.code, 0);
    EXPECT_NE(h.out.find("--quiet"), std::string::npos) << sub;
  }
}

TEST_F(MeshCli, MeshWritesEachFormatQuietlyAndNothingOnFailure) {
  for (const char* name : {"m.vtu", "m.msh", "m.mesh", "m.node"}) {
    const Outcome o = run("mesh " + scene_ + " -q -i " + seeds_ + " -o " + (dir_ / name).string());
    EXPECT_EQ(o.code, 0) << o.err;
    EXPECT_EQ(o.out + o.err, "");
    EXPECT_GT(fs::file_size(dir_ / name), 1000u) << name;
  }
  EXPECT_TRUE(fs::exists(dir_ / "m.ele") && fs::exists(dir_ / "m.face"));
  // Without -i the same seeds are generated: the same file, for any thread count.
  ASSERT_EQ(run("mesh " + scene_ + " -q --threads 1 -o " + (dir_ / "g.vtu").string()).code, 0);
  EXPECT_TRUE(readFile(dir_ / "g.vtu") == readFile(dir_ / "m.vtu"));
  // The summary names the file, the counts and the rule.
  const Outcome c = run("mesh " + scene_ + " --keep centroid -o " + (dir_ / "c.vtu").string());
  EXPECT_EQ(c.code, 0) << c.err;
  EXPECT_EQ(c.err.rfind((dir_ / "c.vtu").string() + ": ", 0), 0u) << c.err;
  EXPECT_NE(c.err.find("centroid rule"), std::string::npos) << c.err;
  EXPECT_NE(readFile(dir_ / "c.vtu"), readFile(dir_ / "m.vtu"));

  const std::vector<std::string> before = entries();
  const Outcome ext = run("mesh " + scene_ + " -i " + seeds_ + " -o " + (dir_ / "m.stl").string());
  EXPECT_EQ(ext.code, 1);
  EXPECT_EQ(ext.err, "wellspaced: error: " + (dir_ / "m.stl").string() +
                         ": expected a mesh name ending in .vtu, .msh, .mesh or .node, got \".stl\"\n");
  const Outcome missing =
      run("mesh " + scene_ + " -i " + (dir_ / "none.ply").string() + " -o " + (dir_ / "x.vtu").string());
  EXPECT_EQ(missing.code, 1);
  EXPECT_EQ(missing.err, "wellspaced: error: " + (dir_ / "none.ply").string() +
                             ": cannot read the file (No such file or directory)\n");
  const fs::path flat = write("flat.json", R"({"dimension": 2, "domain": {"box": {"min": [0,0], "max": [1,1]}},
                                               "spacing": {"constant": 0.1}})");
  const Outcome twoD = run("mesh " + flat.string() + " -o " + (dir_ / "x.vtu").string());
  EXPECT_EQ(twoD.code, 1);
  EXPECT_EQ(twoD.err,
            "wellspaced: error: " + flat.string() + ": /dimension: meshes exist for dimension 3 only so far\n");
  std::vector<std::string> after = entries();
  after.erase(std::find(after.begin(), after.end(), "flat.json"));
  EXPECT_EQ(after, before);  // the failed runs wrote nothing
}

TEST_F(MeshCli, CheckPassesGeneratedSeedsAndSaysWhereCoverageWasMeasured) {
  const Outcome o = run("check " + scene_ + " " + seeds_);
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(o.err, "");
  for (const char* line :
       {"  spacing      ok    ratio ", "  coverage     ok    delta ",
        "probes everywhere in the domain", "Theorem 4 (maximal sets): 1 / (1 - alpha_g) = ",
        "Lemma 7 (delta-samples): delta / (1 - alpha_g delta) = ", "  radius-edge  ok    median ",
        "  dihedral           smallest ", "slivers (< 5 deg)", "\nverdict: PASS\n"})
    EXPECT_NE(o.out.find(line), std::string::npos) << line << "\n" << o.out;
  const Outcome j = run("check " + scene_ + " " + seeds_ + " --json --coverage everywhere -q");
  ASSERT_EQ(j.code, 0) << j.err;
  const auto c = nlohmann::json::parse(j.out);
  EXPECT_TRUE(c["passed"].get<bool>());
  EXPECT_EQ(c["coverage"]["region"], "everywhere");
  EXPECT_GE(c["spacing"]["ratio"].get<double>(), 1);
  EXPECT_LE(c["delaunay"]["radius_edge"]["max"].get<double>(), c["bounds"]["lemma7"].get<double>());
  EXPECT_EQ(run("check " + scene_ + " " + seeds_ + " -q").out, "");
}

TEST_F(MeshCli, CheckFailsBadSetsWithExitOneAndSaysWhat) {
  std::vector<std::string> lines = seedLines();
  double x, y, z;
  ASSERT_EQ(std::sscanf(lines[0].c_str(), "%lf %lf %lf", &x, &y, &z), 3);
  lines.push_back(std::to_string(x + 1e-9) + " " + std::to_string(y) + " " + std::to_string(z));
  const fs::path twin = writeLines("twin.xyz", lines);
  const Outcome t = run("check " + scene_ + " " + twin.string() + " -q");
  EXPECT_EQ(t.code, 1);
  EXPECT_EQ(t.err.rfind("wellspaced: check failed: " + twin.string() + ": spacing: 2 points in conflict (ratio ", 0),
            0u)
      << t.err;
  // A hole of radius 0.2 around the point feature, where g is about 0.02.
  std::vector<std::string> kept;
  for (const auto& l : seedLines()) {
    ASSERT_EQ(std::sscanf(l.c_str(), "%lf %lf %lf", &x, &y, &z), 3);
    if (std::hypot(x - 0.3, y - 0.3, z - 0.25) > 0.2) kept.push_back(l);
  }
  const fs::path hole = writeLines("hole.xyz", kept);
  const Outcome h = run("check " + scene_ + " " + hole.string());
  EXPECT_EQ(h.code, 1);
  EXPECT_NE(h.out.find("  coverage     FAIL  delta "), std::string::npos) << h.out;
  EXPECT_NE(h.out.find("\nverdict: FAIL\n"), std::string::npos) << h.out;
  EXPECT_NE(h.err.find(hole.string() + ": coverage: delta "), std::string::npos) << h.err;
  EXPECT_EQ(h.err.find("spacing:"), std::string::npos) << h.err;
  // A 2D scene has no certificate yet.
  const fs::path flat = write("flat.json", R"({"dimension": 2, "domain": {"box": {"min": [0,0], "max": [1,1]}},
                                               "spacing": {"constant": 0.1}})");
  const Outcome f = run("check " + flat.string() + " " + seeds_);
  EXPECT_EQ(f.code, 1);
  EXPECT_EQ(f.err, "wellspaced: error: " + flat.string() +
                       ": /dimension: the certificate exists for dimension 3 only so far\n");
  // The Poisson baseline of the same count violates the spacing (and more).
  const fs::path poisson = dir_ / "poisson.ply";
  ASSERT_EQ(run("poisson " + scene_ + " -q --match " + seeds_ + " -o " + poisson.string()).code, 0);
  const Outcome p = run("check " + scene_ + " " + poisson.string() + " --json");
  EXPECT_EQ(p.code, 1);
  EXPECT_FALSE(nlohmann::json::parse(p.out)["spacing"]["ok"].get<bool>());
  EXPECT_NE(p.err.find(poisson.string() + ": spacing: "), std::string::npos) << p.err;
}

TEST_F(MeshCli, CheckPlotIsAnSvgWithBothSets) {
  const fs::path plot = dir_ / "quality.svg";
  ASSERT_EQ(run("check " + scene_ + " " + seeds_ + " -q --plot " + plot.string()).code, 0);
  const std::string svg = readFile(plot);
  EXPECT_NE(svg.find("Poisson, same count"), std::string::npos);
  EXPECT_NE(svg.find("Lemma 7"), std::string::npos);
  const std::string cmd =
      "/usr/bin/python3 -c 'import sys, xml.etree.ElementTree as E; r = E.parse(sys.argv[1]).getroot(); "
      "assert r.tag.endswith(\"svg\"), r.tag; print(len(r.findall(\".//{http://www.w3.org/2000/svg}polyline\")))' " +
      plot.string() + " > " + (dir_ / "py.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << readFile(dir_ / "py.txt");
  EXPECT_EQ(readFile(dir_ / "py.txt"), "4\n");  // two histograms per panel
}

TEST_F(MeshCli, PoissonCountsMatchAndSeedsRepeat) {
  const fs::path a = dir_ / "a.xyz", b = dir_ / "b.xyz", c = dir_ / "c.xyz", m = dir_ / "m.ply";
  ASSERT_EQ(run("poisson " + scene_ + " -q -n 1000 -o " + a.string()).code, 0);
  ASSERT_EQ(run("poisson " + scene_ + " -q -n 1000 -o " + b.string()).code, 0);
  ASSERT_EQ(run("poisson " + scene_ + " -q -n 1000 --seed 8 -o " + c.string()).code, 0);
  EXPECT_EQ(readFile(a), readFile(b));
  EXPECT_NE(readFile(a), readFile(c));
  const std::string text = readFile(a);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1000);
  const Outcome match = run("poisson " + scene_ + " --match " + seeds_ + " -o " + m.string());
  ASSERT_EQ(match.code, 0) << match.err;
  EXPECT_NE(match.err.find(std::to_string(seedLines().size()) + " uniform Poisson points"), std::string::npos)
      << match.err;
  const Outcome bad = run("poisson " + scene_ + " -n 10 -o " + (dir_ / "p.csv").string());
  EXPECT_EQ(bad.code, 1);
  EXPECT_FALSE(fs::exists(dir_ / "p.csv"));
}

}  // namespace
