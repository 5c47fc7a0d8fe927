/// @file wellspaced.h
/// @brief The public API: a scene in, a certified well-spaced seed set and its report out.
///
/// @code
///   wellspaced::Scene scene = wellspaced::loadScene("examples/bracket.json");
///   wellspaced::SeedSet seeds = wellspaced::generate(scene, {});
///   wellspaced::writeSeeds(seeds, "bracket.ply");
/// @endcode
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "wellspaced/fields/plummer.h"
#include "wellspaced/generator/generate_points.h"
#include "wellspaced/scene.h"

namespace wellspaced {

constexpr const char* kVersion = "0.1.0";

struct GenerateOptions {
  std::optional<std::uint64_t> seed;   ///< overrides the scene's generator.seed
  int threads = 0;                     ///< 0: all cores; the points never depend on it
  std::uint64_t maxPoints = 100'000'000;  ///< refuse larger work (LimitError) before doing it
  std::uint64_t maxVoxels = 400'000'000;  ///< refuse larger distance grids (LimitError)
  ProgressFn progress;                 ///< optional: (phase, fraction) on the calling thread
};

/// What the generator did about a `plummer` term, whose slope grows without bound with r: where
/// the domain reaches beyond the radius r_beta at which the term's slope is beta, either other
/// terms of a `min` cap it (alpha < beta) or g is scaled.
struct PlummerTermReport {
  std::string path;          ///< JSON path of the term
  double reach = 0;          ///< largest distance from its center to the domain's box (length units)
  double radiusBeta = 0;     ///< r_beta: factor * ls'(r_beta) = beta (length units)
  double slopeAtReach = 0;   ///< factor * ls'(reach): the term's largest slope over the domain's box
  /// "within" (reach <= r_beta), "capped" (beyond, but the formula's alpha < beta: the term never
  /// decides the spacing where it is steep) or "scaled" (alpha >= beta: g = (beta/alpha) * spacing)
  std::string action;
  std::string summary;       ///< the same in one sentence with the numbers
};

/// A surface of the domain's CSG that seeds can lie on: the index a host mesher gets per seed
/// (CGAL Mesh_3's surface patch index, a Gmsh physical surface). Boxes have six (faces -x, +x,
/// -y, +y, -z, +z), spheres one, numbered in the primitives' depth-first order.
struct SurfaceEntry {
  int index = 0;
  int primitive = 0;   ///< the primitive's depth-first index
  int face = -1;       ///< box face 0..5, -1 for a sphere
  std::string path;    ///< JSON path of the primitive in the scene file
};

/// What the boundary pass (the paper's Section 4.4) placed before the interior filter.
struct BoundaryReport {
  bool conform = false;                 ///< the pass ran (generator.conform and a 3D scene)
  std::string skipped;                  ///< why it did not run, when it did not
  double ratio = 1;                     ///< c: boundary seeds use g_b = g / c ((alpha_g / c)-Lipschitz)
  std::array<std::uint64_t, 4> pointsByDimension{};  ///< corners, crease, surface, interior seeds
  std::uint64_t creaseCurves = 0;       ///< crease pieces found from the CSG
  std::uint64_t creaseCandidates = 0, surfaceCandidates = 0;
  std::uint64_t surfaceCellsUnresolved = 0;  ///< surface cells at the depth limit (0: 1-sample on surfaces)
  double seconds = 0;
  /// The pass ran while the distance grid was made (it needs none: on the boundary every
  /// `boundary` term is its size), so its seconds are part of the grid phase's.
  bool alongsideGrid = false;
  std::vector<SurfaceEntry> surfaces;   ///< the table behind the seeds' surface indices
};

/// What `generate --report` writes (the spec's "Report"), with how alpha was bounded.
struct Report {
  std::uint64_t points = 0;
  double lipschitz = 0;        ///< alpha of the formula (sound upper bound)
  std::string lipschitzMethod; ///< how alpha was bounded
  double beta = 0;
  double scale = 1;            ///< beta / alpha when alpha >= beta (lipschitz "scale"), else 1
  double delta = 2;            ///< the sample guarantee 2 + alpha_g, alpha_g = scale * alpha
  double voxelSize = 0;        ///< of the grid actually used; 0 when the formula needs no grid
  double bandWidth = 0;        ///< half-width of the grid's band inside the domain (length units)
  double exteriorBandWidth = 0;  ///< ... and outside it (where the formula is read only near the boundary)
  /// How the grid's distances were computed: voxelizeMethodName, "analytic" (the CSG's exact
  /// interior distance) or "mesh" (distances to its dual-contouring mesh); empty without a grid.
  std::string gridMethod;
  std::uint64_t gridVoxels = 0;
  std::uint64_t gridBytes = 0;
  std::uint64_t seed = 0;
  int threads = 0;
  GapFilling gapFilling = GapFilling::TwoBlockers;  ///< the scene's generator.gap_filling
  std::string formula;         ///< the spacing formula, as understood
  std::vector<PlummerTermReport> plummer;  ///< one per `plummer` term, in the order of the file
  /// Whether the formula has a `feature_size` term, and what that means, in one sentence.
  bool usesFeatureSize = false;
  std::string featureSizeNote;
  /// Lemma 7's radius-edge bound c delta / (1 - alpha_g delta) with delta = 2 + alpha_g and c the
  /// boundary ratio (infinity if alpha_g delta >= 1): what every Delaunay tet of the seeds whose
  /// circumcenter lies in the domain obeys, boundary tets included.
  double radiusEdgeBound = 0;
  BoundaryReport boundary;
  PointGenerationStats generation;
  double secondsLipschitz = 0, secondsGrid = 0, secondsWrite = 0, secondsTotal = 0;
};

/// A generated seed set; 2D sets have z = 0.
struct SeedSet {
  int dimension = 3;
  std::vector<std::array<double, 3>> points;
  std::vector<double> spacing;  ///< g (the spacing of the conflict test) at each point
  /// Per point, the dimension of the feature it lies on: 0 corner, 1 crease, 2 surface,
  /// 3 interior. Empty when unknown (e.g. read from a file without it).
  std::vector<std::uint8_t> featureDimension;
  /// The surface indices (Report::boundary.surfaces) of the CSG surfaces point i lies on, for
  /// i < surfaces.size(): one for surface seeds, two for crease seeds, up to three for corners;
  /// -1 fills the rest. Points beyond lie on no surface (generate() puts the boundary seeds
  /// first and stores no entry for the interior ones: 12 bytes a seed; readSeeds() drops the
  /// trailing entries of no surface, so a written set reads back equal).
  std::vector<std::array<int, 3>> surfaces;
  Report report;
};

/// @brief Run the paper's Well-Spaced-Point-Generation on a scene.
/// Builds the distance grid if the formula has `boundary` terms (and binds it to the scene's
/// formula, so one Scene must not be generated from two threads at once).
/// @throw InputError if generator.lipschitz is "error" and alpha >= beta, or for a 2D scene that
///        needs the distance grid
/// @throw LimitError if the points or voxels would exceed the limits
SeedSet generate(Scene& scene, const GenerateOptions& options);

/// How generateToFile holds the seeds.
enum class FileGeneration {
  /// The whole octree at once; each tile's seeds kept until all are counted, then written at
  /// their places in the file by the workers (a .ply; an .xyz is written after): the fastest,
  /// with no copy of the seed set.
  InMemory,
  /// Block by block of the octree in Morton order (see generateWellSpacedPointsStreamed),
  /// written as they are made, never all held: bounded memory.
  Streamed
};

/// @brief generate() and writeSeeds() in one: the file is byte for byte the one
/// writeSeeds(generate(scene, options), path) writes, and the report the same but for the
/// times (secondsWrite: writing, secondsTotal: all of it). Atomic as writeSeeds: a failure
/// leaves no file.
/// @throw InputError, LimitError as generate() and writeSeeds()
Report generateToFile(Scene& scene, const GenerateOptions& options, const std::string& path,
                      FileGeneration mode = FileGeneration::Streamed);

/// @brief Make the scene's spacing ready to evaluate, as generate() does before it generates:
/// build the distance grid if the formula has `boundary` terms, bound alpha, choose the scale.
/// The spacing of the conflict test is then g(x) = scale * spacing(x) (see spacingAt).
/// @return a Report with lipschitz, lipschitzMethod, beta, scale, delta, the grid fields, seed,
///         formula and their seconds set (no points)
/// @throw as generate()
Report prepareSpacing(Scene& scene, const GenerateOptions& options);

/// g(x) = scale * spacing(x) of a scene prepared by prepareSpacing (2D scenes ignore x[2]).
double spacingAt(const Scene& scene, const Report& prepared, const std::array<double, 3>& x);

/// The report as JSON text (the spec's Report keys plus details).
std::string reportToJson(const Report& report);

enum class SeedFormat { Xyz, Ply };

/// Format from the file name's extension (.xyz, .ply). @throw InputError for other extensions
SeedFormat seedFormatFor(const std::string& path);

/// @brief Write seeds: `.xyz` one "x y z" line per point (%.17g), `.ply` binary little-endian
/// with double x, y, z and a double `spacing` property, and when the set has feature dimensions,
/// `uchar dimension` and `int surface0, surface1, surface2` (see SeedSet). Written to a temporary file in the same
/// folder and renamed, so a failed run leaves no partial file.
/// @throw InputError if the file cannot be written (message names it)
void writeSeeds(const SeedSet& seeds, const std::string& path);

/// @brief Read seeds written by anyone: `.xyz` (the first three numbers of each line; blank and
/// '#' lines skipped) or `.ply` (ASCII or binary of either endianness; a `vertex` element with
/// x, y, z of any numeric type, and `spacing`, `dimension` (0..3) and `surface0..2` if present).
/// Points and those properties only: report is left empty.
/// @throw InputError naming the file (and line) for anything else, e.g. "seeds.ply: expected a
///        PLY vertex element with x, y, z properties, got element vertex with a, b, c"
SeedSet readSeeds(const std::string& path);

/// @brief Write Plummer stars: `.ply` binary little-endian with double x, y, z, spacing (the
/// `plummer` node's ls at the star, for the model's N, a and center) and, if drawn, vx, vy, vz;
/// `.xyz` one "x y z" line per star ("x y z vx vy vz" with velocities). Atomic as writeSeeds.
/// @throw InputError for another extension or if the file cannot be written
void writeStars(const PlummerSampling& model, const PlummerStars& stars, const std::string& path);

/// A plane through a scene's domain, for pictures of its spacing.
struct SliceOptions {
  int axis = 2;          ///< the plane is x[axis] = at (0: x, 1: y, 2: z; 2D scenes: 2 only)
  double at = 0;         ///< (length units; ignored in 2D)
  int resolution = 0;    ///< pixels along the picture's longer side; 0: 512 for PNG, 160 for SVG
};

/// @brief Picture the formula's value (the spacing as written, before any scale) on a plane over
/// the domain's bounding box, with a colour bar: `.png` (8-bit RGB) or `.svg`. The colour scale is
/// logarithmic when the largest value exceeds 4 times the smallest, else linear; points outside
/// the domain are greyed. Written atomically.
/// @param scene a scene prepared by prepareSpacing (its boundary terms need the grid)
/// @throw InputError for another extension, an axis out of range or a plane missing the domain's box
void writeSpacingSlice(const Scene& scene, const SliceOptions& options, const std::string& path);

/// @brief Write text to a file atomically (temporary file + rename). @throw InputError
void writeFileAtomically(const std::string& path, const std::string& contents);

}  // namespace wellspaced
