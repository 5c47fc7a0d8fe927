/// @file certificate.h
/// @brief The certificate of a seed set from any source against a scene's spacing g: the
///        spacing ratio, the coverage delta, and the quality of its Delaunay tetrahedralization
///        against the paper's bounds (Theorem 4 for maximal sets, Lemma 7 for delta-samples).
///
/// Definitions (all measured with g = scale * spacing, alpha_g = scale * alpha, see prepareSpacing):
/// - spacing ratio: min over pairs p != q of ||p - q|| / min(g(p), g(q)), capped at 2 (pairs
///   farther apart than 2 max(g(p), g(q)) are never examined); pass when no pair is below 1
///   (no conflict), which the generator guarantees everywhere.
/// - coverage delta: max over probes x of dist(x, S) / g(x); pass when <= 2 + alpha_g (Lemma 5).
///   Probes: the Halton sequence in bases 2, 3, 5 (from index 1), shifted modulo 1 by a random
///   vector (a Cranley-Patterson rotation, seed probeSeed), mapped to the domain's box; a point
///   is a probe when it lies in the domain and, for CoverageRegion::Interior, when
///   -signedBound(x) >= interiorMargin * g(x).
/// - interior tets: Delaunay tets whose circumball lies in the domain, decided conservatively:
///   -signedBound(circumcenter) >= circumradius (the paper's bounds ignore boundary effects,
///   Section 4.4, i.e. assume exactly this). Radius-edge ratio = circumradius / shortest edge.
/// - domain tets: Delaunay tets whose centroid lies in the domain (those a restriction by
///   centroid keeps); of them, the share whose circumcenter lies outside the domain measures how
///   far Delaunay balls poke out (the boundary pass of Section 4.4 exists to keep it small), and
///   the depth outside is reported as signedBound(circumcenter) / circumradius (a lower bound of
///   dist(circumcenter, domain) / R, which can never exceed 1: the vertices on the circumsphere
///   are in the domain).
/// - center-inside tets: Delaunay tets whose circumcenter lies in the domain (those the
///   circumcenter restriction keeps), boundary tets included: their radius-edge ratios are the
///   mesh's quality up to the boundary.
/// - boundary seeds (feature dimension 0, 1, 2 in the seed file) are measured against
///   g_b = g / c, c = generator.boundary_ratio, as the generator placed them, and count as
///   inside within 1e-9 of the domain's size (they are on the boundary up to rounding); two corners are
///   exempt from the spacing test (every corner is a seed, however close the next one).
/// - percentiles are nearest-rank: p-th of N sorted values is the value at rank ceil(p N / 100).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "wellspaced/mesh.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced {

/// Where coverage is measured.
enum class CoverageRegion {
  /// Probes at least interiorMargin * g(x) from the boundary: for seed sets made without a
  /// boundary pass (generator.conform false, or another source), whose coverage near the
  /// boundary is not guaranteed.
  Interior,
  /// Probes anywhere in the domain, near the boundary too: what the boundary pass guarantees.
  Everywhere
};

struct CertificateOptions {
  /// Coverage probes to draw; 0: max(100000, 2 * points).
  std::uint64_t probes = 0;
  CoverageRegion coverage = CoverageRegion::Everywhere;
  /// Interior probes lie at least this many g(x) from the boundary (by CsgDomain::signedBound).
  double interiorMargin = 2.5;
  /// Seed of the probes' Cranley-Patterson rotation.
  std::uint64_t probeSeed = 1;
  /// A tet whose smallest dihedral angle is below this (degrees) counts as a sliver.
  double sliverDegrees = 5;
  /// Worker threads; 0: all cores. The certificate never depends on it.
  int threads = 0;
  /// Optional: (phase, fraction) on the calling thread.
  ProgressFn progress;
};

/// The Delaunay quality of a point set in a domain (interior tets, see the file's definitions).
struct DelaunayQuality {
  std::uint64_t tets = 0;                                             ///< tets of the Delaunay tetrahedralization
  std::uint64_t interiorTets = 0;                                     ///< those whose circumball lies in the domain
  double radiusEdgeMedian = 0, radiusEdgeP99 = 0, radiusEdgeMax = 0;  ///< over interior tets
  double dihedralMin = 0, dihedralP1 = 0;  ///< of the interior tets' smallest dihedral angles, degrees
  double sliverDegrees = 0;                ///< the sliver threshold used
  std::uint64_t slivers = 0;               ///< interior tets whose smallest dihedral angle < sliverDegrees
  int maxDegree = 0;                       ///< most edges at a vertex of the restricted mesh (circumcenter rule)
  std::uint64_t domainTets = 0;            ///< tets whose centroid lies in the domain
  std::uint64_t outsideCenterTets = 0;     ///< of those, the tets whose circumcenter lies outside it
  double maxOutsideDepth = 0;              ///< max signedBound(circumcenter) / circumradius over all tets (<= 1)
  std::uint64_t centerInsideTets = 0;      ///< tets whose circumcenter lies in the domain
  double centerInsideRadiusEdgeP99 = 0, centerInsideRadiusEdgeMax = 0;  ///< over those
  /// The interior tet of the largest radius-edge ratio (where a set's quality is worst).
  struct WorstTet {
    std::array<std::uint32_t, 4> vertices{};  ///< indices into the tetrahedralized points
    Point3 circumcenter{0, 0, 0};
    double circumradius = 0, shortestEdge = 0;  ///< length units; their ratio is radiusEdgeMax
  } worstTet;
  std::vector<double> radiusEdge;          ///< per interior tet, in tet order (for histograms)
  std::vector<double> minDihedral;         ///< per interior tet, degrees
};

/// @brief The quality of a Delaunay tetrahedralization restricted to a domain.
/// @param delaunay delaunayTetrahedralize's result
/// @param domain the domain deciding interior tets and the restriction
/// @param sliverDegrees the sliver threshold
DelaunayQuality delaunayQuality(const TetMesh& delaunay, const CsgDomain<3>& domain, double sliverDegrees);

/// Everything `wellspaced check` reports, and the verdict.
struct Certificate {
  std::uint64_t points = 0;
  double alphaG = 0;  ///< alpha_g = scale * alpha, the Lipschitz constant of g
  double delta = 0;   ///< 2 + alpha_g: the sample guarantee of the generator (Lemma 5)

  std::uint64_t outside = 0;  ///< points outside the domain (the generator puts none there)

  double spacingRatio = 0;                 ///< capped at 2: exact whenever below 2
  std::array<int, 2> closestPair{-1, -1};  ///< a pair attaining it (smallest indices on ties); -1 at the cap
  std::uint64_t conflictingPoints = 0;     ///< points with another closer than min(g(p), g(q))
  std::uint64_t closeCornerPairs = 0;      ///< pairs of corners (dimension 0) closer than that: exempt

  CoverageRegion coverageRegion = CoverageRegion::Interior;
  double interiorMargin = 0;
  std::uint64_t probes = 0;         ///< probes drawn (fewer than asked when the region is small)
  double coverage = 0;              ///< coverage delta (0 without probes, infinity without points)
  Point3 worstProbe{0, 0, 0};       ///< a probe attaining it
  std::uint64_t addableProbes = 0;  ///< probes x no point conflicts with: the set is not maximal there

  DelaunayQuality quality;
  double theorem4Bound = 0;  ///< 1 / (1 - alpha_g), maximal sets (infinity if alpha_g >= 1)
  double lemma7Bound = 0;    ///< delta / (1 - alpha_g delta), delta-samples (infinity if alpha_g delta >= 1)
  /// Maximal as far as measured: no addable probe, and no interior tet beyond Theorem 4's bound
  /// (its circumcenter could be added). Then Theorem 4 applies, otherwise Lemma 7.
  bool maximal = false;

  bool insideOk = false, spacingOk = false, coverageOk = false;
  bool radiusEdgeOk = false;  ///< radiusEdgeMax <= lemma7Bound (implied by spacing and coverage)
  bool passed = false;        ///< all four

  double secondsSpacing = 0, secondsCoverage = 0, secondsDelaunay = 0, secondsQuality = 0;
};

/// @brief Certify a seed set (from any source) against a scene's spacing.
/// @param scene a 3D scene, prepared (prepareSpacing) with `prepared`
/// @param points the seeds
/// @param featureDimension per point, 0..3 (empty: all interior), as SeedSet::featureDimension:
///        points of dimension 0..2 are measured against g / generator.boundary_ratio
/// @throw InputError for a 2D scene (dimension 3 only so far), or featureDimension of another size
Certificate certify(const Scene& scene, const Report& prepared, const std::vector<Point3>& points,
                    const CertificateOptions& options, const std::vector<std::uint8_t>& featureDimension = {});

/// @brief The coverage probes of the file's definition, in sequence order.
/// @param scene a 3D scene, prepared with `prepared`
/// @param count probes wanted; the search stops after 64 * count + 10^6 Halton points
/// @throw InputError for a 2D scene
std::vector<Point3> coverageProbes(const Scene& scene, const Report& prepared, std::uint64_t count,
                                   const CertificateOptions& options);

/// @brief The certificate as readable text, lines of "name value (definition) verdict".
/// @param seedsName the seed file's name, for the heading
std::string certificateToText(const Certificate& c, const std::string& seedsName);

/// The certificate as JSON (all numbers, the verdicts, and the definitions' parameters).
std::string certificateToJson(const Certificate& c);

/// @brief What failed, in one line, e.g. "spacing: 2 points in conflict (ratio 1e-06 < 1)";
/// empty when the certificate passed.
std::string certificateFailures(const Certificate& c);

/// @brief An SVG picture: histograms of the radius-edge ratio and of the smallest dihedral angle of
/// the interior tets of a seed set against a baseline (the Poisson set of the same count), with
/// the seed set's bounds and the sliver threshold marked.
/// @param seeds the seed set's certificate
/// @param baseline the baseline's Delaunay quality in the same domain
/// @param title the picture's title
std::string qualityPlotSvg(const Certificate& seeds, const DelaunayQuality& baseline, const std::string& title);

}  // namespace wellspaced
