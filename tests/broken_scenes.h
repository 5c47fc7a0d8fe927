// The table of broken scenes and their exact messages, shared by the parser's tests and the
// command-line tests (which also pin exit code 1 and that no output file is left).
#pragma once

#include <string>
#include <vector>

namespace wellspaced::test {

inline const std::string kBox = R"("domain": {"box": {"min": [0,0,0], "max": [1,1,1]}})";
inline const std::string kSpacing = R"("spacing": {"constant": 0.1})";

struct BrokenScene {
  const char* name;
  std::string text;
  std::string message;
};

inline std::vector<BrokenScene> brokenScenes() {
  return {
      {"missing domain", "{" + kSpacing + "}", "bad.json: /domain: required key is missing"},
      {"missing spacing", "{" + kBox + "}", "bad.json: /spacing: required key is missing"},
      {"unknown top-level key", "{" + kBox + "," + kSpacing + R"(, "grdi": {}})",
       "bad.json: /grdi: unknown key (expected one of: format, dimension, domain, spacing, generator, grid)"},
      {"unknown generator key", "{" + kBox + "," + kSpacing + R"(, "generator": {"sed": 3}})",
       "bad.json: /generator/sed: unknown key (expected one of: seed, beta, lipschitz, oversampling, conform, "
       "boundary_ratio, gap_filling)"},
      {"radius of the wrong type",
       R"({"domain": {"sphere": {"center": [0,0,0], "radius": "0.3"}}, )" + kSpacing + "}",
       "bad.json: /domain/sphere/radius: expected a number, got the string \"0.3\""},
      {"negative radius",
       R"({"domain": {"difference": [{"box": {"min": [0,0,0], "max": [1,1,1]}},
           {"sphere": {"center": [0,0,0], "radius": -1}}]}, )" + kSpacing + "}",
       "bad.json: /domain/difference/1/sphere/radius: expected a positive number, got -1"},
      {"NaN", "{\"domain\": {\"sphere\": {\"center\": [0,0,0],\n  \"radius\": NaN}}, " + kSpacing + "}",
       "bad.json:2:13: not valid JSON: syntax error while parsing value - invalid literal; last read: "
       "'\"radius\": N'"},
      {"number overflow", "{" + kBox + R"(, "spacing": {"constant": 1e999}})",
       "bad.json: not valid JSON: number overflow parsing '1e999'"},
      {"empty intersection",
       R"({"domain": {"intersection": [{"box": {"min": [0,0,0], "max": [1,1,1]}},
           {"box": {"min": [2,2,2], "max": [3,3,3]}}]}, )" + kSpacing + "}",
       "bad.json: /domain: the CSG expression describes an empty domain (no point of it was found)"},
      {"empty difference",
       R"({"domain": {"difference": [{"box": {"min": [0,0,0], "max": [1,1,1]}},
           {"sphere": {"center": [0.5,0.5,0.5], "radius": 1}}]}, )" + kSpacing + "}",
       "bad.json: /domain: the CSG expression describes an empty domain (no point of it was found)"},
      {"beta too large", "{" + kBox + "," + kSpacing + R"(, "generator": {"beta": 0.5}})",
       "bad.json: /generator/beta: expected a number in (0, 0.41421356), got 0.5"},
      {"beta zero", "{" + kBox + "," + kSpacing + R"(, "generator": {"beta": 0}})",
       "bad.json: /generator/beta: expected a number in (0, 0.41421356), got 0"},
      {"not JSON", "this is not JSON\n",
       "bad.json:1:2: not valid JSON: syntax error while parsing value - invalid literal; last read: 'th'"},
      {"short vector", R"({"domain": {"box": {"min": [0,0], "max": [1,1,1]}}, )" + kSpacing + "}",
       "bad.json: /domain/box/min: expected an array of 3 numbers, got an array of 2 entries"},
      {"inverted box", R"({"domain": {"box": {"min": [0,0,0], "max": [1,1,0]}}, )" + kSpacing + "}",
       "bad.json: /domain/box/max: expected every coordinate greater than min's, got 0 <= 0 in coordinate 2"},
      {"box with both extents", R"({"domain": {"box": {"min": [0,0,0], "size": [1,1,1]}}, )" + kSpacing + "}",
       "bad.json: /domain/box: expected either min and max or center and size, got both kinds"},
      {"difference of one", R"({"domain": {"difference": [{"box": {"min": [0,0,0], "max": [1,1,1]}}]}, )" + kSpacing + "}",
       "bad.json: /domain/difference: expected an array of at least 2 nodes, got an array of 1 entry"},
      {"node with two keys",
       R"({"domain": {"box": {"min": [0,0,0], "max": [1,1,1]}, "sphere": {"center": [0,0,0], "radius": 1}}, )" +
           kSpacing + "}",
       "bad.json: /domain: expected an object with exactly one key (box, sphere, union, intersection, difference), "
       "got an object with 2 keys"},
      {"unknown spacing node", "{" + kBox + R"(, "spacing": {"gaussian": 0.1}})",
       "bad.json: /spacing/gaussian: unknown key (expected one of: constant, point, segment, sphere, box, triangle, "
       "tetrahedron, boundary, plummer, min, scale, hessian, samples, feature_size)"},
      {"wrong format", R"({"format": "wellspaced-scene/2", )" + kBox + "," + kSpacing + "}",
       "bad.json: /format: expected \"wellspaced-scene/1\", got the string \"wellspaced-scene/2\""},
      {"dimension 4", R"({"dimension": 4, )" + kBox + "," + kSpacing + "}", "bad.json: /dimension: expected 2 or 3, got 4"},
      {"lipschitz mode", "{" + kBox + "," + kSpacing + R"(, "generator": {"lipschitz": "warn"}})",
       "bad.json: /generator/lipschitz: expected \"scale\" or \"error\", got the string \"warn\""},
      {"oversampling zero", "{" + kBox + "," + kSpacing + R"(, "generator": {"oversampling": 0}})",
       "bad.json: /generator/oversampling: expected an integer in [1, 16], got 0"},
      {"negative seed", "{" + kBox + "," + kSpacing + R"(, "generator": {"seed": -1}})",
       "bad.json: /generator/seed: expected an integer in [0, 2^64), got -1"},
      {"negative grading", "{" + kBox + R"(, "spacing": {"point": {"at": [0,0,0], "size": 0.01, "grading": -0.5}}})",
       "bad.json: /spacing/point/grading: expected a number >= 0, got -0.5"},
      {"missing size", "{" + kBox + R"(, "spacing": {"point": {"at": [0,0,0]}}})",
       "bad.json: /spacing/point/size: required key is missing"},
      {"plummer without stars", "{" + kBox + R"(, "spacing": {"plummer": {"center": [0,0,0], "stars": 0}}})",
       "bad.json: /spacing/plummer/stars: expected a positive number, got 0"},
      {"tetrahedron in 2D",
       R"({"dimension": 2, "domain": {"box": {"min": [0,0], "max": [1,1]}},
           "spacing": {"tetrahedron": {"vertices": [[0,0],[1,0],[0,1],[1,1]], "size": 0.1}}})",
       "bad.json: /spacing: tetrahedron is a 3D feature; this scene has dimension 2"},
      {"zero voxel size", "{" + kBox + "," + kSpacing + R"(, "grid": {"voxel_size": 0}})",
       "bad.json: /grid/voxel_size: expected a positive number, got 0"},
      {"root is an array", "[1, 2]",
       "bad.json: /: expected an object with keys format, dimension, domain, spacing, generator, grid, got an array "
       "of 2 entries"},
      {"vector entry not a number", R"({"domain": {"box": {"min": [0,null,0], "max": [1,1,1]}}, )" + kSpacing + "}",
       "bad.json: /domain/box/min/1: expected a finite number, got null"},
  };
}

}  // namespace wellspaced::test
