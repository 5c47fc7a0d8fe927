/// @file scene.h
/// @brief A scene (`wellspaced-scene/1`, see docs of the scene format): the CSG domain, the
///        spacing formula, and the generator and grid settings, read from a JSON file.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "wellspaced/csg/csg_tree.h"
#include "wellspaced/fields/spacing_field.h"
#include "wellspaced/generator/generate_points.h"

namespace wellspaced {

/// What the generator does when the formula's Lipschitz constant alpha is at least beta.
enum class LipschitzMode {
  Scale,  ///< use g = (beta / alpha) * spacing (the paper's Lemma 6)
  Error   ///< refuse the scene
};

struct GeneratorSettings {
  std::uint64_t seed = 1;     ///< same scene and seed give the same points for any thread count
  double beta = 0.4;          ///< target Lipschitz constant, in (0, sqrt(2) - 1)
  LipschitzMode lipschitz = LipschitzMode::Scale;
  int oversampling = 2;       ///< L: L^D stratified candidates per octree leaf, in [1, 16]
  bool conform = true;        ///< run the boundary pass: seeds on corners, creases, surfaces first
  /// c >= 1: boundary seeds use g_b = g / c, which is (alpha_g / c)-Lipschitz (the paper's 4.4)
  double boundaryRatio = 1;
  /// how tiles where g varies fill the gaps of their greedy selection (see GapFilling)
  GapFilling gapFilling = GapFilling::TwoBlockers;
};

struct GridSettings {
  std::optional<double> voxelSize;  ///< unset: chosen from the smallest boundary spacing
};

template <int D>
struct SceneGeometry {
  std::unique_ptr<CsgDomain<D>> domain;
  std::shared_ptr<SpacingField<D>> spacing;
};

/// A `plummer` term of the spacing formula as the parser met it, for the analysis of its slope
/// (`field --analyze`) and the generate report.
struct PlummerTerm {
  std::string path;                   ///< JSON path of the node's body, e.g. "/spacing/min/1/plummer"
  std::array<double, 3> center{};     ///< z = 0 in 2D
  double stars = 0;                   ///< N
  double scale = 1;                   ///< a (length units)
  double factor = 1;                  ///< product of the `scale` factors above it: the term is factor * ls
};

/// A parsed and validated scene. Exactly one of geometry2 / geometry3 is set.
struct Scene {
  std::string file;  ///< the file it came from, for messages
  int dimension = 3;
  SceneGeometry<2> geometry2;
  SceneGeometry<3> geometry3;
  GeneratorSettings generator;
  GridSettings grid;
  std::vector<PlummerTerm> plummerTerms;  ///< in the order of the file
};

/// @brief Parse a scene from JSON text (comments allowed), with the spec's nodes, the
/// extensions `hessian` and `samples` (see the README), whose data files are read here, and
/// `feature_size`, and the generator keys `conform`, `boundary_ratio` and `gap_filling`.
/// @param text the document
/// @param file the name used in messages; relative data file names start in its folder
/// @throw InputError "FILE: /json/path: expected ..., got ..." for every violation of the format,
///        "FILE:LINE:COLUMN: not valid JSON: ..." for syntax errors
Scene parseScene(const std::string& text, const std::string& file);

/// @brief Read and parse a scene file. @throw InputError as parseScene, or if it cannot be read
Scene loadScene(const std::string& path);

}  // namespace wellspaced
