// bench/run's CGAL Mesh_3 peer as bench/run meets it: its vertices lie in the scene's domain, the
// domain's corners and crease circles are vertices (the features are protected), its JSON line
// counts the vertices it writes, and bad input exits with 1 and a message.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "temp_dir.h"
#include "wellspaced/wellspaced.h"

namespace {

namespace fs = std::filesystem;

struct Outcome {
  int code = -1;
  std::string out, err;
};

class MeshThreeDriver : public wellspaced::test::TempDirTest {
 protected:
  fs::path write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return dir_ / name;
  }
  Outcome run(const std::string& arguments) {
    Outcome o;
    // In the test's folder: CGAL writes its state to the working folder when an assertion fails.
    const int status = std::system(("cd " + dir_.string() + " && " + WELLSPACED_MESH3_DRIVER + " " + arguments + " >" +
                                    (dir_ / "out").string() + " 2>" + (dir_ / "err").string())
                                       .c_str());
    o.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    o.out = wellspaced::test::readFile(dir_ / "out");
    o.err = wellspaced::test::readFile(dir_ / "err");
    return o;
  }
  /// The vertex count of the driver's JSON line.
  static long vertices(const Outcome& o) {
    const auto at = o.out.find("\"vertices\": ");
    return at == std::string::npos ? -1 : std::stol(o.out.substr(at + 12));
  }
};

TEST_F(MeshThreeDriver, CubeVerticesAreInsideAndIncludeTheCorners) {
  const fs::path scene = write("cube.json", R"({"domain": {"box": {"min": [0,0,0], "max": [1,1,1]}},
                                                 "spacing": {"constant": 0.15}})");
  const Outcome o = run(scene.string() + " --threads 2 -o " + (dir_ / "v.ply").string());
  ASSERT_EQ(o.code, 0) << o.err;
  const wellspaced::SeedSet mesh = wellspaced::readSeeds((dir_ / "v.ply").string());
  EXPECT_EQ(vertices(o), long(mesh.points.size()));
  EXPECT_GT(mesh.points.size(), 100u);
  // Surface vertices are found by bisection to the driver's relative error bound 1e-6.
  for (const auto& p : mesh.points)
    for (double c : p) ASSERT_TRUE(c >= -1e-6 && c <= 1 + 1e-6) << p[0] << " " << p[1] << " " << p[2];
  for (int corner = 0; corner < 8; ++corner) {
    const std::array<double, 3> q{double(corner & 1), double(corner >> 1 & 1), double(corner >> 2 & 1)};
    double nearest = 1;
    for (const auto& p : mesh.points) nearest = std::min(nearest, std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]));
    EXPECT_LT(nearest, 1e-12) << "corner " << q[0] << " " << q[1] << " " << q[2];
  }
}

TEST_F(MeshThreeDriver, BoxMinusSphereHasVerticesAlongTheCreaseCircleAndSpacingFromTheScene) {
  const fs::path scene = write("hole.json", R"({"domain": {"difference": [{"box": {"min": [0,0,0], "max": [1,1,1]}},
                                                   {"sphere": {"center": [0.5,0.5,1], "radius": 0.3}}]},
                                                 "spacing": {"constant": 0.15}})");
  const Outcome o = run(scene.string() + " -o " + (dir_ / "v.ply").string());
  ASSERT_EQ(o.code, 0) << o.err;
  const wellspaced::SeedSet mesh = wellspaced::readSeeds((dir_ / "v.ply").string());
  int onCircle = 0;
  for (std::size_t i = 0; i < mesh.points.size(); ++i) {
    const auto& p = mesh.points[i];
    // Crease vertices lie on the circle's polyline, whose chords cut into the sphere by < 1e-4 r.
    EXPECT_GE(std::hypot(p[0] - 0.5, p[1] - 0.5, p[2] - 1), 0.3 - 3e-5);
    EXPECT_DOUBLE_EQ(mesh.spacing[i], 0.15);
    onCircle += std::abs(p[2] - 1) < 1e-9 && std::abs(std::hypot(p[0] - 0.5, p[1] - 0.5) - 0.3) < 1e-4;
  }
  // Protected at sizes 0.15 along a circle of length 0.6 pi: a handful of vertices at least.
  EXPECT_GE(onCircle, 6);
}

TEST_F(MeshThreeDriver, BadSizeFactorExitsWithOneAndSaysWhatCame) {
  const fs::path scene = write("cube.json", R"({"domain": {"box": {"min": [0,0,0], "max": [1,1,1]}},
                                                 "spacing": {"constant": 0.15}})");
  const Outcome o = run(scene.string() + " --size-factor -2");
  EXPECT_EQ(o.code, 1);
  EXPECT_EQ(o.err, "mesh3_driver: --size-factor: expected a positive number, got -2\n");
  EXPECT_EQ(run((dir_ / "missing.json").string()).code, 1);
}

}  // namespace
