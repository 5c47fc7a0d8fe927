/// @file sharp_features.h
/// @brief The sharp features of a 3D CSG domain of boxes and spheres, found exactly from the CSG
///        tree: the crease curves of its boundary (box edges, and the curves where two primitive
///        surfaces cross: segments, circles and their arcs) and the corners where creases end.
///
/// Every candidate curve (a box edge, the line of two box faces, the circle of a box face and a
/// sphere, or of two spheres) is cut at the parameters where it crosses another primitive's
/// surface or its clipping rectangle ends — all computed in closed form — and each piece is kept
/// if its midpoint is a crease of the domain: of the four wedges the two surfaces make around
/// the curve, one or three are inside the domain (two adjacent ones would be a smooth boundary,
/// none or four no boundary). Corners are the ends of kept pieces, except where exactly two
/// pieces continue each other smoothly.
#pragma once

#include <array>
#include <vector>

#include "wellspaced/csg/csg_tree.h"

namespace wellspaced {

/// A surface of the CSG: a primitive (its primitiveId) and, for boxes, the face (0..5:
/// -x, +x, -y, +y, -z, +z); spheres have face -1.
struct SurfaceId {
  int primitive = -1;
  int face = -1;
  friend bool operator==(const SurfaceId& a, const SurfaceId& b) {
    return a.primitive == b.primitive && a.face == b.face;
  }
};

/// A piece of a crease: a segment (from, to) or an arc of a circle (center, radius, in the
/// plane spanned by the orthonormal u, v, for angles [t0, t1]).
struct CreaseCurve {
  enum class Kind { Segment, Arc } kind = Kind::Segment;
  Vec<3> from, to;             ///< Segment
  Vec<3> center, u, v;         ///< Arc: point(t) = center + radius (cos t u + sin t v)
  double radius = 0;
  double t0 = 0, t1 = 1;       ///< parameter interval (Segment: [0, 1] of from -> to)
  std::array<SurfaceId, 2> surfaces;  ///< the two surfaces that meet along it

  Vec<3> point(double t) const;
  double length() const;
  /// The point at arc length s in [0, length()].
  Vec<3> pointAtLength(double s) const;
};

struct SharpFeatures {
  std::vector<Vec<3>> corners;       ///< distinct corners: where pieces end or meet at an angle
  std::vector<CreaseCurve> creases;  ///< pieces between consecutive crossings with other
                                     ///< surfaces (closed circles whole), each found once
};

/// @brief Find the corners and crease curves of the domain's boundary.
/// @param domain a 3D CSG of boxes and spheres
/// @param relativeTolerance tolerance relative to the domain's size for recognising duplicate
///        pieces; corners and piece ends closer than max(it, 1e-7) of the size are one point
///        (tangent crossings are accurate to about the square root of the rounding only)
SharpFeatures findSharpFeatures(const CsgDomain<3>& domain, double relativeTolerance = 1e-9);

}  // namespace wellspaced
