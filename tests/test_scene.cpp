// Scene files: valid ones parse to what they say; every broken one is refused with its exact
// message (file, JSON path, what was expected, what came).
#include <gtest/gtest.h>

#include "broken_scenes.h"
#include "wellspaced/errors.h"
#include "wellspaced/scene.h"

namespace wellspaced {
namespace {

using test::brokenScenes;

TEST(Scene, BrokenScenesAreRefusedWithExactMessages) {
  for (const auto& c : brokenScenes()) {
    SCOPED_TRACE(c.name);
    try {
      parseScene(c.text, "bad.json");
      ADD_FAILURE() << "accepted a broken scene";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), c.message);
    }
  }
}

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
  for (const char* name : {"block-with-hole.json", "uniform-cube.json", "graded-bracket.json"}) {
    SCOPED_TRACE(name);
    EXPECT_NO_THROW(loadScene(std::string(WELLSPACED_SOURCE_DIR) + "/examples/" + name));
  }
}

}  // namespace
}  // namespace wellspaced
