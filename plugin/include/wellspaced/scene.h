/// @file scene.h
/// @brief A scene (`wellspaced-scene/1`, see docs of the scene format): the CSG domain, the
///        spacing formula, and the generator and grid settings, read from a JSON file.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "wellspaced/csg/csg_tree.h"
#include "wellspaced/fields/spacing_field.h"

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
};

struct GridSettings {
  std::optional<double> voxelSize;  ///< unset: chosen from the smallest boundary spacing
};

template <int D>
struct SceneGeometry {
  std::unique_ptr<CsgDomain<D>> domain;
  std::shared_ptr<SpacingField<D>> spacing;
};

/// A parsed and validated scene. Exactly one of geometry2 / geometry3 is set.
struct Scene {
  std::string file;  ///< the file it came from, for messages
  int dimension = 3;
  SceneGeometry<2> geometry2;
  SceneGeometry<3> geometry3;
  GeneratorSettings generator;
  GridSettings grid;
};

/// @brief Parse a scene from JSON text (comments allowed).
/// @param text the document
/// @param file the name used in messages
/// @throw InputError "FILE: /json/path: expected ..., got ..." for every violation of the format,
///        "FILE:LINE:COLUMN: not valid JSON: ..." for syntax errors
Scene parseScene(const std::string& text, const std::string& file);

/// @brief Read and parse a scene file. @throw InputError as parseScene, or if it cannot be read
Scene loadScene(const std::string& path);

}  // namespace wellspaced
