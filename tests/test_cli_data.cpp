// The `plummer` and `field` subcommands as a user meets them: same seed same file, --quiet,
// usage errors, the analysis of the two-galaxy example, and pictures of a spacing formula.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "cli_fixture.h"

namespace {

namespace fs = std::filesystem;
using wellspaced::test::Cli;
using wellspaced::test::Outcome;
using wellspaced::test::readFile;

TEST_F(Cli, PlummerSameSeedSameFileVelocitiesAndQuiet) {
  const std::string a = (dir_ / "a.ply").string(), b = (dir_ / "b.ply").string(), c = (dir_ / "c.ply").string();
  const Outcome first = run("plummer --stars 2000 --scale 0.5 --center 1,2,3 --seed 4 -o " + a);
  EXPECT_EQ(first.code, 0) << first.err;
  EXPECT_NE(first.err.find("2000 stars"), std::string::npos) << first.err;
  const Outcome second = run("plummer --stars 2000 --scale 0.5 --center 1,2,3 --seed 4 -q -o " + b);
  EXPECT_EQ(second.code, 0);
  EXPECT_EQ(second.err, "");
  EXPECT_EQ(readFile(a), readFile(b));
  EXPECT_EQ(run("plummer --stars 2000 --scale 0.5 --center 1,2,3 --seed 5 -q -o " + c).code, 0);
  EXPECT_NE(readFile(a), readFile(c));
  const std::string header = readFile(a).substr(0, 200);
  EXPECT_NE(header.find("element vertex 2000\n"), std::string::npos);
  EXPECT_NE(header.find("property double spacing\n"), std::string::npos);

  const std::string v = (dir_ / "v.ply").string();
  EXPECT_EQ(run("plummer --stars 100 --units virial --velocities -q -o " + v).code, 0);
  EXPECT_NE(readFile(v).find("property double vz\n"), std::string::npos);
  const std::string x = (dir_ / "s.xyz").string();
  EXPECT_EQ(run("plummer --stars 10 -q -o " + x).code, 0);
  const std::string lines = readFile(x);
  EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), 10);
}

TEST_F(Cli, PlummerUsageAndInputErrors) {
  const std::string out = (dir_ / "s.ply").string();
  EXPECT_EQ(run("plummer -o " + out).code, 2);                                   // no --stars
  EXPECT_EQ(run("plummer --stars 10 --units virial --scale 2 -o " + out).code, 2);  // exclusive
  EXPECT_EQ(run("plummer --stars 10 --center 1,2 -o " + out).code, 2);
  EXPECT_EQ(run("plummer --stars 10 --units solar -o " + out).code, 2);
  const Outcome bad = run("plummer --stars 10 -o " + (dir_ / "s.txt").string());
  EXPECT_EQ(bad.code, 1);
  EXPECT_EQ(bad.err, "wellspaced: error: " + (dir_ / "s.txt").string() +
                         ": expected an output name ending in .xyz or .ply, got \".txt\"\n");
  EXPECT_TRUE(entries().empty());
}

TEST_F(Cli, FieldAnalyzePrintsTheRadiiCountsAndWhatTheGeneratorDoes) {
  const Outcome o = run("field " + example("two-galaxies.json") + " --analyze -q");
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(o.err, "");
  for (const char* expected :
       {"plummer /spacing/min/1/plummer: center [-1.5, 0, 0], N 20000, a 0.5\n", "slope 1 = 1 at r_1 = 16.061 ",
        "expected stars beyond r_1: N (1 - M(r/a)) = 29.0396 (N -> infinity: (3/2) (K/s)^3 = 29.0888)",
        "slope beta = 0.4 at r_beta = 4.07735 ", "domain: capped: the domain reaches r = 6.538 beyond",
        "beta 0.4: alpha < beta, g = spacing"})
    EXPECT_NE(o.out.find(expected), std::string::npos) << expected << "\n" << o.out;
}

TEST_F(Cli, FieldSliceWritesPngAndSvgAndRefusesBadPlanes) {
  const std::string png = (dir_ / "f.png").string(), svg = (dir_ / "f.svg").string();
  const Outcome p = run("field " + example("two-galaxies.json") + " --slice z=0 --resolution 64 -o " + png);
  EXPECT_EQ(p.code, 0) << p.err;
  EXPECT_EQ(readFile(png).substr(0, 8), "\x89PNG\r\n\x1a\n");
  EXPECT_EQ(run("field " + example("two-galaxies.json") + " --slice x=-1.5 -q -o " + svg).code, 0);
  const std::string text = readFile(svg);
  EXPECT_EQ(text.substr(0, 4), "<svg");
  EXPECT_NE(text.find("spacing on x=-1.5, log scale"), std::string::npos);
  EXPECT_NE(text.find(">0.15</text>"), std::string::npos);  // the cap is the top of the colour bar

  const Outcome axis = run("field " + example("two-galaxies.json") + " --slice w=0 -o " + png);
  EXPECT_EQ(axis.code, 1);
  EXPECT_EQ(axis.err, "wellspaced: error: --slice: expected AXIS=VALUE with AXIS x, y or z, e.g. z=0.5, got \"w=0\"\n");
  const Outcome missing = run("field " + example("two-galaxies.json") + " --slice z=9 -o " + (dir_ / "g.png").string());
  EXPECT_EQ(missing.code, 1);
  EXPECT_EQ(missing.err, "wellspaced: error: " + example("two-galaxies.json") +
                             ": the plane z=9 misses the domain's box, which spans [-2.5, 2.5] in z\n");
  EXPECT_EQ(run("field " + example("two-galaxies.json") + " -o " + (dir_ / "g.png").string()).code, 1);
  EXPECT_EQ(run("field " + example("two-galaxies.json") + " --slice z=0 -o " + (dir_ / "g.jpg").string()).code, 1);
  EXPECT_EQ(run("field " + example("two-galaxies.json") + " --slice z=0").code, 2);  // no -o
  EXPECT_EQ(run("field " + example("two-galaxies.json")).code, 1);                   // nothing to do
  EXPECT_EQ(entries(), (std::vector<std::string>{"f.png", "f.svg"}));
}

}  // namespace
