// Scene files: valid ones parse to what they say; every broken one is refused with its exact
// message (file, JSON path, what was expected, what came).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "broken_scenes.h"
#include "wellspaced/errors.h"
#include "wellspaced/fields/data_fields.h"
#include "temp_dir.h"
#include "wellspaced/scene.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced {
namespace {

using test::brokenScenes;
namespace fs = std::filesystem;

/// Each scene must be refused with exactly its message.
void expectRefused(const std::vector<test::BrokenScene>& cases) {
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    try {
      parseScene(c.text, "bad.json");
      ADD_FAILURE() << "accepted a broken scene";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), c.message);
    }
  }
}

TEST(Scene, BrokenScenesAreRefusedWithExactMessages) { expectRefused(brokenScenes()); }

TEST(Scene, ValidSceneParsesWithDefaultsAndComments) {
  const Scene s = parseScene(R"(// a scene
    { "domain": { "difference": [ { "box": { "center": [0.5, 0.5, 0.5], "size": [1, 1, 1] } },
                                  { "sphere": { "center": [0.5, 0.5, 1], "radius": 0.25 } } ] },
      /* two terms */
      "spacing": { "scale": { "by": 0.5, "field": { "min": [ { "constant": 0.1 },
                  { "point": { "at": [0.1, 0.1, 0.1], "size": 0.01, "grading": 0.5 } } ] } } } })",
                             "ok.json");
  EXPECT_EQ(s.dimension, 3);
  EXPECT_EQ(s.generator.seed, 1u);
  EXPECT_DOUBLE_EQ(s.generator.beta, 0.4);
  EXPECT_EQ(s.generator.lipschitz, LipschitzMode::Scale);
  EXPECT_EQ(s.generator.oversampling, 2);
  EXPECT_TRUE(s.generator.conform);
  EXPECT_EQ(s.generator.boundaryRatio, 1);
  EXPECT_FALSE(s.grid.voxelSize.has_value());
  ASSERT_TRUE(s.geometry3.domain);
  EXPECT_EQ(s.geometry3.domain->primitives().size(), 2u);
  EXPECT_TRUE(s.geometry3.domain->contains(Vec<3>{{0.5, 0.5, 0.2}}));
  EXPECT_FALSE(s.geometry3.domain->contains(Vec<3>{{0.5, 0.5, 0.9}}));
  EXPECT_DOUBLE_EQ(s.geometry3.spacing->value(Vec<3>{{0.9, 0.9, 0.9}}), 0.05);
  EXPECT_DOUBLE_EQ(s.geometry3.spacing->value(Vec<3>{{0.1, 0.1, 0.1}}), 0.005);
}

TEST(Scene, TwoDimensionalScene) {
  const Scene s = parseScene(R"({"dimension": 2, "domain": {"sphere": {"center": [0, 0], "radius": 1}},
                                  "spacing": {"segment": {"from": [0, 0], "to": [1, 0], "size": 0.01}},
                                  "generator": {"seed": 18446744073709551615, "oversampling": 3}})",
                             "two.json");
  EXPECT_EQ(s.dimension, 2);
  EXPECT_EQ(s.generator.seed, 18446744073709551615ull);
  EXPECT_EQ(s.generator.oversampling, 3);
  ASSERT_TRUE(s.geometry2.domain);
  EXPECT_DOUBLE_EQ(s.geometry2.spacing->value(Vec<2>{{0.5, 0.5}}), 0.5);
}

TEST(Scene, UnreadableFileIsNamed) {
  try {
    loadScene("/nonexistent/scene.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/scene.json: cannot read the file (No such file or directory)");
  }
}

TEST(Scene, ExamplesParse) {
  for (const char* name : {"block-with-hole.json", "uniform-cube.json", "graded-bracket.json", "thin-slab.json"}) {
    SCOPED_TRACE(name);
    EXPECT_NO_THROW(loadScene(std::string(WELLSPACED_SOURCE_DIR) + "/examples/" + name));
  }
}

// ---------------------------------------------------------------------------------------------
// The data nodes (hessian, samples) and the plummer terms the parser collects.

/// A scratch folder for scenes that name data files, removed at the end.
class SceneFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("wellspaced-scene-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_ / "data");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  std::filesystem::path dir_;
};

TEST_F(SceneFiles, HessianAndSamplesNodesReadTheirFilesRelativeToTheScene) {
  write("data/errors.csv", "# an error estimator's output\nspacing, z, y, x\n0.05, 0.5, 0.5, 0.5\n\n0.2, 0, 0, 0\n");
  std::string ply = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                    "property double spacing\nproperty uchar label\nend_header\n0.5 0.5 0.5 0.04 1\n1 1 1 0.3 2\n";
  write("data/errors.ply", ply);
  writeVdbScalarGrid(sampleExpression<3>("x^2 + 100*y^2", AABB<3>{Vec<3>::filled(0), Vec<3>::filled(1)}, 10),
                     (dir_ / "u.vdb").string(), "u");
  const std::string scene = write("scene.json", R"({
    "domain": {"box": {"min": [0,0,0], "max": [1,1,1]}},
    "spacing": {"min": [
      {"samples": {"file": "data/errors.csv", "grading": 0.5}},
      {"samples": {"file": "data/errors.ply"}},
      {"hessian": {"file": "u.vdb", "grid": "u", "c": 2, "h_min": 0.001, "h_max": 1, "grading": 0.2}},
      {"hessian": {"u": "x^2 + 100*y^2", "h_min": 0.001, "h_max": 1, "resolution": 8}} ]}})");
  const Scene s = loadScene(scene);
  const auto& f = *s.geometry3.spacing;
  // min(csv: 0.05 + 0.5 r, ply: 0.04 + r, vdb: 2/sqrt(200), expression: 1/sqrt(200) = 0.0707)
  EXPECT_DOUBLE_EQ(f.value(Vec<3>{{0.5, 0.5, 0.5}}), 0.04);
  EXPECT_NEAR(f.value(Vec<3>{{0, 0, 0.1}}), 1 / std::sqrt(200.0), 1e-9);
  EXPECT_EQ(f.describe(),
            "min(samples(file \"data/errors.csv\", 2 samples, grading 0.5), samples(file \"data/errors.ply\", 2 samples, "
            "grading 1), hessian(file \"u.vdb\", grid \"u\", c 2, h_min 0.001, h_max 1, grading 0.2, lattice 11x11x11 "
            "from [0, 0, 0] step 0.1), hessian(u \"x^2 + 100*y^2\", c 1, h_min 0.001, h_max 1, grading 1, lattice "
            "9x9x9 from [0, 0, 0] step 0.125))");
}

TEST_F(SceneFiles, BrokenDataFilesAreRefusedWithExactMessages) {
  const std::string box = R"("domain": {"box": {"min": [0,0,0], "max": [1,1,1]}})";
  auto sceneWith = [&](const std::string& csv) {
    write("s.csv", csv);
    return write("scene.json", "{" + box + R"(, "spacing": {"samples": {"file": "s.csv"}}})");
  };
  const std::string where = (dir_ / "scene.json").string() + ": /spacing/samples/file: " + (dir_ / "s.csv").string() + ": ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"x,y,z,spacing\n0,0,0,0.1\n0,0,abc,0.1\n", "line 3: expected a number for z, got \"abc\""},
      {"0,0,0,-1\n", "line 1: expected a positive finite spacing, got -1"},
      {"0,0,0\n", "line 1: expected at least 4 comma-separated numbers, got 3"},
      {"x,y,h\n", "line 1: the header has no column \"z\""},
      {"# nothing\n", "expected at least one sample, got none"},
  };
  for (const auto& [csv, message] : cases) {
    SCOPED_TRACE(csv);
    try {
      loadScene(sceneWith(csv));
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), where + message);
    }
  }
  write("n.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                 "end_header\n0 0 0\n");
  try {
    loadScene(write("scene.json", "{" + box + R"(, "spacing": {"samples": {"file": "n.ply"}}})"));
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (dir_ / "scene.json").string() + ": /spacing/samples/file: " +
                                         (dir_ / "n.ply").string() +
                                         ": expected a PLY vertex property \"spacing\", the file has none");
  }
}

TEST(SceneDataNodes, BrokenScenesAreRefusedWithExactMessages) {
  const std::string box = R"("domain": {"box": {"min": [0,0,0], "max": [1,1,1]}})";
  auto spacing = [&](const std::string& node) { return "{" + box + R"(, "spacing": )" + node + "}"; };
  const std::vector<test::BrokenScene> cases = {
      {"hessian with u and file", spacing(R"({"hessian": {"u": "x", "file": "u.vdb", "h_min": 0.1, "h_max": 1}})"),
       "bad.json: /spacing/hessian: expected either u (an expression in x, y, z) or file (a .vdb grid), got both"},
      {"hessian without u", spacing(R"({"hessian": {"h_min": 0.1, "h_max": 1}})"),
       "bad.json: /spacing/hessian: expected either u (an expression in x, y, z) or file (a .vdb grid), got neither"},
      {"hessian without h_min", spacing(R"({"hessian": {"u": "x", "h_max": 1}})"),
       "bad.json: /spacing/hessian/h_min: required key is missing"},
      {"hessian h_max below h_min", spacing(R"({"hessian": {"u": "x", "h_min": 0.1, "h_max": 0.05}})"),
       "bad.json: /spacing/hessian/h_max: expected a number >= h_min (0.1), got 0.05"},
      {"hessian u not a string", spacing(R"({"hessian": {"u": 3, "h_min": 0.1, "h_max": 1}})"),
       "bad.json: /spacing/hessian/u: expected an expression in x, y, z (a string), got 3"},
      {"hessian bad expression", spacing(R"({"hessian": {"u": "x^", "h_min": 0.1, "h_max": 1}})"),
       "bad.json: /spacing/hessian/u: expected an expression in x, y, z, got \"x^\" (Unexpected end of expression at "
       "position 3)"},
      {"hessian u not finite", spacing(R"j({"hessian": {"u": "log(x)", "h_min": 0.1, "h_max": 1, "resolution": 2}})j"),
       "bad.json: /spacing/hessian/u: u is not finite at [-0.5, -0.5, -0.5]: got NaN"},
      {"hessian resolution", spacing(R"({"hessian": {"u": "x", "h_min": 0.1, "h_max": 1, "resolution": 1}})"),
       "bad.json: /spacing/hessian/resolution: expected an integer in [2, 1024], got 1"},
      {"hessian lattice too large", spacing(R"({"hessian": {"u": "x", "h_min": 0.1, "h_max": 1, "resolution": 1024}})"),
       "bad.json: /spacing/hessian/u: the lattice would have 1083206683 points, more than the limit 67108864"},
      {"hessian resolution with file",
       spacing(R"({"hessian": {"file": "u.vdb", "h_min": 0.1, "h_max": 1, "resolution": 8}})"),
       "bad.json: /spacing/hessian/resolution: resolution applies to u; a .vdb file brings its own voxels"},
      {"hessian grid with u", spacing(R"({"hessian": {"u": "x", "grid": "u", "h_min": 0.1, "h_max": 1}})"),
       "bad.json: /spacing/hessian/grid: grid names a grid of a .vdb file; this node gives u, not file"},
      {"hessian unknown key", spacing(R"({"hessian": {"u": "x", "h_min": 0.1, "h_max": 1, "h": 2}})"),
       "bad.json: /spacing/hessian/h: unknown key (expected one of: u, file, grid, c, h_min, h_max, grading, "
       "resolution)"},
      {"hessian file in 2D",
       R"({"dimension": 2, "domain": {"box": {"min": [0,0], "max": [1,1]}},
           "spacing": {"hessian": {"file": "u.vdb", "h_min": 0.1, "h_max": 1}}})",
       "bad.json: /spacing/hessian/file: a .vdb grid is 3D; this scene has dimension 2"},
      {"hessian file missing", spacing(R"({"hessian": {"file": "none.vdb", "h_min": 0.1, "h_max": 1}})"),
       "bad.json: /spacing/hessian/file: none.vdb: cannot read the OpenVDB file (IoError: could not get size of "
       "file none.vdb (No such file or directory))"},
      {"samples without file", spacing(R"({"samples": {"grading": 0.3}})"),
       "bad.json: /spacing/samples/file: required key is missing"},
      {"samples file name", spacing(R"({"samples": {"file": 3}})"),
       "bad.json: /spacing/samples/file: expected a file name, got 3"},
      {"samples file missing", spacing(R"({"samples": {"file": "missing.csv"}})"),
       "bad.json: /spacing/samples/file: missing.csv: cannot read the file (No such file or directory)"},
      {"samples extension", spacing(R"({"samples": {"file": "s.txt"}})"),
       "bad.json: /spacing/samples/file: s.txt: expected a samples file ending in .csv or .ply, got \".txt\""},
      {"samples negative grading", spacing(R"({"samples": {"file": "s.csv", "grading": -1}})"),
       "bad.json: /spacing/samples/grading: expected a number >= 0, got -1"},
  };
  expectRefused(cases);
}

// ---------------------------------------------------------------------------------------------
// The feature_size node and the boundary pass's generator keys.

TEST(SceneFeatureSize, NodeAndGeneratorKeysParse) {
  const Scene s = parseScene(R"({"domain": {"box": {"min": [0,0,0], "max": [1,1,0.1]}},
      "spacing": {"min": [{"constant": 0.5}, {"scale": {"by": 2, "field":
                          {"feature_size": {"size": 0.004, "grading": 0.3}}}}]},
      "generator": {"conform": false, "boundary_ratio": 2.5, "gap_filling": "one_blocker"}})",
                             "fs.json");
  EXPECT_FALSE(s.generator.conform);
  EXPECT_EQ(s.generator.boundaryRatio, 2.5);
  EXPECT_EQ(s.generator.gapFilling, GapFilling::OneBlocker);
  const auto& f = *s.geometry3.spacing;
  EXPECT_TRUE(f.usesFeatureSize());
  EXPECT_FALSE(f.usesBoundary());
  EXPECT_DOUBLE_EQ(f.featureSizeFloor(), 0.008);  // size / the default fraction 0.5
  EXPECT_EQ(f.describe(), "min(constant 0.5, scale(by 2, feature_size(size 0.004, fraction 0.5, grading 0.3)))");
  const Scene t = parseScene(R"({"domain": {"box": {"min": [0,0,0], "max": [1,1,1]}},
      "spacing": {"feature_size": {"size": 0.01, "fraction": 1}}, "generator": {"conform": true}})",
                             "fs.json");
  EXPECT_TRUE(t.generator.conform);
  EXPECT_EQ(t.generator.gapFilling, GapFilling::TwoBlockers);  // the default
  EXPECT_EQ(t.geometry3.spacing->describe(), "feature_size(size 0.01, fraction 1, grading 1)");
}

TEST(SceneFeatureSize, BrokenScenesAreRefusedWithExactMessages) {
  const std::string box = R"("domain": {"box": {"min": [0,0,0], "max": [1,1,1]}})";
  auto spacing = [&](const std::string& node) { return "{" + box + R"(, "spacing": )" + node + "}"; };
  auto generator = [&](const std::string& g) { return "{" + box + R"(, "spacing": {"constant": 0.1}, "generator": )" + g + "}"; };
  const std::vector<test::BrokenScene> cases = {
      {"conform not a boolean", generator(R"({"conform": 3})"), "bad.json: /generator/conform: expected true or false, got 3"},
      {"conform a string", generator(R"({"conform": "yes"})"),
       "bad.json: /generator/conform: expected true or false, got the string \"yes\""},
      {"boundary ratio below 1", generator(R"({"boundary_ratio": 0.5})"),
       "bad.json: /generator/boundary_ratio: expected a number >= 1, got 0.5"},
      {"boundary ratio not a number", generator(R"({"boundary_ratio": true})"),
       "bad.json: /generator/boundary_ratio: expected a number, got true"},
      {"gap filling unknown", generator(R"({"gap_filling": "three_blockers"})"),
       "bad.json: /generator/gap_filling: expected \"one_blocker\", \"two_blockers\" or \"off\", got the string "
       "\"three_blockers\""},
      {"feature_size without size", spacing(R"({"feature_size": {"fraction": 0.5}})"),
       "bad.json: /spacing/feature_size/size: required key is missing"},
      {"feature_size size zero", spacing(R"({"feature_size": {"size": 0}})"),
       "bad.json: /spacing/feature_size/size: expected a positive number, got 0"},
      {"feature_size fraction above 1", spacing(R"({"feature_size": {"size": 0.01, "fraction": 2}})"),
       "bad.json: /spacing/feature_size/fraction: expected a number in (0, 1], got 2"},
      {"feature_size fraction zero", spacing(R"({"feature_size": {"size": 0.01, "fraction": 0}})"),
       "bad.json: /spacing/feature_size/fraction: expected a number in (0, 1], got 0"},
      {"feature_size negative grading", spacing(R"({"feature_size": {"size": 0.01, "grading": -0.1}})"),
       "bad.json: /spacing/feature_size/grading: expected a number >= 0, got -0.1"},
      {"feature_size unknown key", spacing(R"({"feature_size": {"size": 0.01, "alpha": 0.3}})"),
       "bad.json: /spacing/feature_size/alpha: unknown key (expected one of: size, fraction, grading)"},
      {"feature_size not an object", spacing(R"({"feature_size": 0.01})"),
       "bad.json: /spacing/feature_size: expected an object with keys size, fraction, grading, got 0.01"},
      {"feature_size in 2D",
       R"({"dimension": 2, "domain": {"box": {"min": [0,0], "max": [1,1]}},
           "spacing": {"feature_size": {"size": 0.01}}})",
       "bad.json: /spacing: feature_size is a 3D feature; this scene has dimension 2"},
  };
  expectRefused(cases);
}

TEST(SceneDataNodes, PlummerTermsAreCollectedWithTheScaleAbove) {
  const Scene s = parseScene(R"({"domain": {"box": {"min": [0,0,0], "max": [1,1,1]}},
      "spacing": {"min": [{"constant": 0.1}, {"plummer": {"center": [1, 2, 3], "stars": 100}},
                          {"scale": {"by": 0.5, "field": {"scale": {"by": 3, "field":
                              {"plummer": {"center": [0, 0, 0], "stars": 5000, "scale": 0.2}}}}}}]}})",
                             "p.json");
  ASSERT_EQ(s.plummerTerms.size(), 2u);
  EXPECT_EQ(s.plummerTerms[0].path, "/spacing/min/1/plummer");
  EXPECT_EQ(s.plummerTerms[0].center, (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(s.plummerTerms[0].stars, 100);
  EXPECT_EQ(s.plummerTerms[0].scale, 1);
  EXPECT_EQ(s.plummerTerms[0].factor, 1);
  EXPECT_EQ(s.plummerTerms[1].path, "/spacing/min/2/scale/field/scale/field/plummer");
  EXPECT_EQ(s.plummerTerms[1].scale, 0.2);
  EXPECT_EQ(s.plummerTerms[1].factor, 1.5);
}

TEST(SceneDataNodes, TwoGalaxiesExampleParses) {
  const Scene s = loadScene(std::string(WELLSPACED_SOURCE_DIR) + "/examples/two-galaxies.json");
  EXPECT_EQ(s.plummerTerms.size(), 2u);
}


class GenerateToFile : public wellspaced::test::TempDirTest {};

// Both ways of writing while generating give the bytes of writeSeeds(generate()): in 3D with
// boundary seeds (their feature columns), in 2D (z = 0), for .ply and .xyz, on 1 and 2 threads.
TEST_F(GenerateToFile, BothModesWriteTheBytesOfWriteSeeds) {
  const std::string scenes[] = {
      R"({"domain": {"difference": [{"box": {"min": [0,0,0], "max": [1,1,1]}},
                                    {"sphere": {"center": [1,1,1], "radius": 0.5}}]},
          "spacing": {"min": [{"constant": 0.08}, {"point": {"at": [0.2,0.2,0.2], "size": 0.02, "grading": 0.5}}]}})",
      R"({"dimension": 2, "domain": {"sphere": {"center": [0, 0], "radius": 1}},
          "spacing": {"min": [{"constant": 0.05}, {"point": {"at": [0.5, 0], "size": 0.01, "grading": 0.4}}]}})"};
  for (const std::string& text : scenes)
    for (const char* ext : {".ply", ".xyz"}) {
      SCOPED_TRACE(text.substr(0, 40) + ext);
      Scene expectedScene = parseScene(text, "s.json");
      const fs::path expected = dir_ / (std::string("expected") + ext);
      const SeedSet seeds = generate(expectedScene, GenerateOptions{});
      writeSeeds(seeds, expected.string());
      ASSERT_GT(seeds.points.size(), 100u);
      for (const FileGeneration mode : {FileGeneration::InMemory, FileGeneration::Streamed})
        for (const int threads : {1, 2}) {
          Scene scene = parseScene(text, "s.json");
          GenerateOptions options;
          options.threads = threads;
          const fs::path out = dir_ / (std::string("out") + ext);
          const Report r = generateToFile(scene, options, out.string(), mode);
          EXPECT_EQ(r.points, seeds.points.size());
          EXPECT_TRUE(wellspaced::test::readFile(out) == wellspaced::test::readFile(expected))
              << (mode == FileGeneration::InMemory ? "in memory" : "streamed") << ", threads " << threads;
        }
    }
}

TEST_F(GenerateToFile, ARefusedSceneLeavesNoFile) {
  Scene scene = parseScene(R"({"domain": {"box": {"min": [0,0,0], "max": [1,1,1]}}, "spacing": {"constant": 0.01}})",
                           "s.json");
  GenerateOptions options;
  options.maxPoints = 1000;
  const fs::path out = dir_ / "out.ply";
  EXPECT_THROW(generateToFile(scene, options, out.string(), FileGeneration::InMemory), LimitError);
  EXPECT_TRUE(fs::is_empty(dir_));
}

}  // namespace
}  // namespace wellspaced
