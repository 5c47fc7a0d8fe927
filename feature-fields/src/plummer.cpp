/// @file plummer.cpp
/// @brief Plummer star sampling (Aarseth-Henon-Wielen) and the analysis of the Plummer spacing's
///        slope: the radius r_s where ls'(r_s) = s and the expected number of stars beyond it.
///
/// Derivation (the paper's Lemmas 8 and 9, corrected). With u = r/a, K0 = (4 pi/3)^(1/3) and
/// K = (5/3) K0 ~ 2.68665,
///   ls'(r) = K N^(-1/3) u (1 + u^2)^(-1/6)          (increasing in u, from 0 to infinity).
/// Lemma 8: ls'(r) = s  <=>  u (1 + u^2)^(-1/6) = c,  c = s N^(1/3) / K.
///   Raising to the sixth power, w = u^2 is the unique positive root of w^3 - c^6 w - c^6 = 0, and
///   w = c^3 (1 + 1/w)^(1/2) = c^3 + 1/2 + O(c^-3). Hence
///   r_s = a (c^3 + 1/2)^(1/2) + O(a N^(-1)) ~ a s^(3/2) K^(-3/2) N^(1/2):
///   the paper's K1 ~ 1/K^(2/3) is a slip for K^(-3/2) ~ 0.2271 (for s = 1).
/// Lemma 9: the expected number of stars beyond r_s is E = N (1 - M(u_s)), M(u) = (1 + 1/u^2)^(-3/2).
///   With t = 1/w: 1 - (1 + t)^(-3/2) = (3/2) t - (15/8) t^2 + O(t^3), LINEAR in t (the paper uses
///   a bound K2 t^(3/2), and its inequality (1+t)^(-3/2) >= 1 - K2 t^(3/2) fails for small t).
///   With 1/w = c^-3 - (1/2) c^-6 + O(c^-9) and N / c^3 = K^3 / s^3:
///     E = (3/2) K^3 s^-3 - (21/8) K^6 s^-6 N^-1 + O(N^-2)  ->  (3/2) K^3 / s^3 ~ 29.09 (s = 1),
///   a constant, not Theta(1/sqrt(N)). The probability of at least one star beyond r_1 is
///   1 - M(u_1)^N -> 1 - exp(-29.09) ~ 1 - 2e-13: an untruncated Plummer sample of any size has,
///   almost surely, some 29 stars where the spacing's slope exceeds 1. (A mass cut-off m removes
///   them once N (1 - m) exceeds ~29; the default m = 0.999 does for N > ~29000.)
#include "wellspaced/fields/plummer.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "node_support.h"
#include "wellspaced/fields/spacing_field.h"

namespace wellspaced {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// A uniform double in the open interval (0, 1) from the generator's raw output: the top 53 bits
/// plus half a step, so neither end is ever drawn.
double openUnit(std::mt19937_64& rng) { return (double(rng() >> 11) + 0.5) * 0x1.0p-53; }

/// A uniformly random unit vector (Archimedes: z uniform in [-1, 1], azimuth uniform).
Vec<3> randomDirection(std::mt19937_64& rng) {
  const double z = 2 * openUnit(rng) - 1;
  const double phi = 2 * kPi * openUnit(rng);
  const double s = std::sqrt(std::max(0.0, 1 - z * z));
  return Vec<3>{{s * std::cos(phi), s * std::sin(phi), z}};
}

void requirePositiveFinite(const char* what, double v) {
  if (!(v > 0) || !std::isfinite(v))
    throw std::invalid_argument(std::string(what) + " must be positive and finite, got " + detail::num(v));
}

}  // namespace

double plummerEnclosedMass(double u) { return 1 - plummerMassBeyond(u); }

double plummerMassBeyond(double u) {
  if (!(u > 0)) return 1;
  // 1 - (1 + 1/u^2)^(-3/2) = -expm1(-(3/2) log1p(1/u^2)).
  return -std::expm1(-1.5 * std::log1p(1 / (u * u)));
}

double plummerSlopeConstant() { return (5.0 / 3.0) * std::cbrt(4 * kPi / 3); }

PlummerStars samplePlummer(const PlummerSampling& o, std::mt19937_64& rng) {
  if (o.stars == 0) throw std::invalid_argument("stars must be at least 1, got 0");
  requirePositiveFinite("scale", o.scale);
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(o.center[i])) throw std::invalid_argument("center must have finite coordinates");
  if (!(o.massCutoff > 0 && o.massCutoff <= 1))
    throw std::invalid_argument("mass cut-off must be in (0, 1], got " + detail::num(o.massCutoff));

  PlummerStars out;
  out.cutoffRadius = o.massCutoff == 1 ? std::numeric_limits<double>::infinity()
                                       : o.scale / std::sqrt(std::pow(o.massCutoff, -2.0 / 3.0) - 1);
  // Radii in Plummer units, kept for the escape velocities.
  std::vector<double> radius(o.stars);
  out.positions.resize(o.stars);
  for (std::uint64_t i = 0; i < o.stars; ++i) {
    const double x = o.massCutoff * openUnit(rng);  // enclosed mass fraction in (0, m)
    radius[i] = 1 / std::sqrt(std::pow(x, -2.0 / 3.0) - 1);
    out.positions[i] = o.center + (o.scale * radius[i]) * randomDirection(rng);
  }
  if (!o.velocities) return out;

  const double velocityScale = 1 / std::sqrt(o.scale);
  out.velocities.resize(o.stars);
  for (std::uint64_t i = 0; i < o.stars; ++i) {
    double q, y;
    do {  // rejection under 0.1 >= max g(q) = g(sqrt(2/9)) ~ 0.0920
      q = openUnit(rng);
      y = 0.1 * openUnit(rng);
    } while (y > q * q * std::pow(1 - q * q, 3.5));
    const double escape = std::sqrt(2.0) * std::pow(1 + radius[i] * radius[i], -0.25);
    out.velocities[i] = (velocityScale * q * escape) * randomDirection(rng);
  }
  return out;
}

double plummerRadiusOfSlope(double slope, double stars, double scale) {
  requirePositiveFinite("slope", slope);
  requirePositiveFinite("stars", stars);
  requirePositiveFinite("scale", scale);
  // In u = r/a, ls' = K N^(-1/3) u (1 + u^2)^(-1/6) >= K N^(-1/3) u^(2/3) 2^(-1/6) for u >= 1,
  // so ls' >= slope at this upper end.
  const double c = slope * std::cbrt(stars) / plummerSlopeConstant();
  double lo = 0, hi = scale * std::max(1.0, std::pow(c * std::pow(2.0, 1.0 / 6.0), 1.5));
  while (true) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;  // the interval is two adjacent doubles
    (plummerSpacingDerivative(mid, stars, scale) < slope ? lo : hi) = mid;
  }
  return hi;
}

double plummerRadiusOfSlopeAsymptotic(double slope, double stars, double scale) {
  return scale * std::pow(slope / plummerSlopeConstant(), 1.5) * std::sqrt(stars);
}

PlummerSlopeAnalysis analyzePlummerSlope(double slope, double stars, double scale) {
  PlummerSlopeAnalysis a;
  a.slope = slope;
  a.radius = plummerRadiusOfSlope(slope, stars, scale);
  a.radiusAsymptotic = plummerRadiusOfSlopeAsymptotic(slope, stars, scale);
  const double beyond = plummerMassBeyond(a.radius / scale);
  a.expectedBeyond = stars * beyond;
  a.expectedBeyondAsymptotic = 1.5 * std::pow(plummerSlopeConstant() / slope, 3);
  a.probabilityNoneBeyond = std::exp(stars * std::log1p(-beyond));  // (1 - beyond)^N
  return a;
}

}  // namespace wellspaced
