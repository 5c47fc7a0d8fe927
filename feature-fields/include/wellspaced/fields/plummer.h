/// @file plummer.h
/// @brief The Plummer model of a star cluster (the paper's Section 5): star positions and
///        velocities by the Aarseth-Henon-Wielen method, and the analysis of its spacing
///        ls(r) = a N^(-1/3) (4 pi/3)^(1/3) (1 + (r/a)^2)^(5/6): where its slope ls'(r) reaches
///        a given value, and how many stars lie beyond that radius.
///
/// Units. The model is sampled in Plummer units (G = M = a = 1, M the cluster's total mass) and
/// then scaled to a Plummer radius a: positions x = center + a xi, velocities v = a^(-1/2) nu,
/// i.e. G = M = 1 with the Plummer radius a. Virial (Henon) units, in which G = M = 1 and the
/// total energy is -1/4, are the case a = 3 pi / 16 (see kPlummerVirialScale).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "wellspaced/csg/vec.h"

namespace wellspaced {

/// The Plummer radius in virial (Henon) units: E = -(3 pi / 64) G M^2 / a = -1/4 at a = 3 pi/16;
/// velocities then scale by a^(-1/2) = sqrt(16 / (3 pi)).
constexpr double kPlummerVirialScale = 3.0 * 3.14159265358979323846 / 16.0;

/// The default mass cut-off: the innermost 99.9% of the mass (r <= 38.7 a), a common choice
/// of N-body initial-condition codes, which avoids a few stars at huge radii.
constexpr double kPlummerDefaultMassCutoff = 0.999;

struct PlummerSampling {
  std::uint64_t stars = 1000;  ///< N > 0
  double scale = 1;            ///< Plummer radius a > 0 (length units)
  Vec<3> center{};             ///< the cluster's center (length units)
  /// m in (0, 1]: the enclosed-mass fraction X is drawn uniformly from (0, m), so no star lies
  /// beyond r_cut = a (m^(-2/3) - 1)^(-1/2) and the radii follow M(r/a) / m on [0, r_cut].
  /// m = 1 is the untruncated model.
  double massCutoff = kPlummerDefaultMassCutoff;
  bool velocities = false;     ///< also draw velocities (isotropic, from the distribution function)
};

/// Stars of a Plummer cluster. velocities is empty unless requested.
struct PlummerStars {
  std::vector<Vec<3>> positions;   ///< length units
  std::vector<Vec<3>> velocities;  ///< units of sqrt(G M / length), G = M = 1
  double cutoffRadius = 0;         ///< r_cut (length units); infinity for massCutoff 1
};

/// @brief Draw the stars of a Plummer model (Aarseth, Henon & Wielen 1974).
/// Radius: X uniform on (0, m), r = a (X^(-2/3) - 1)^(-1/2), the inverse of the enclosed mass
/// M(r) = r^3 (1 + r^2)^(-3/2) (Plummer units). Direction: uniform on the sphere. Velocity (if
/// requested): q = v / v_esc with density proportional to g(q) = q^2 (1 - q^2)^(7/2) on [0, 1]
/// by rejection under the constant 0.1 (max g = 0.092 at q^2 = 2/9), v_esc = sqrt(2) (1 + r^2)^(-1/4)
/// in Plummer units, isotropic direction.
/// All positions are drawn first and the velocities after, so a run with velocities has the same
/// positions as one without; the same generator state gives the same stars.
/// @param options see PlummerSampling
/// @param rng the only source of randomness (uniforms from its raw 64-bit output, which the
///        standard fixes exactly: the same seed gives the same stars on every platform)
/// @throw std::invalid_argument if stars is 0, scale is not positive and finite, the center is
///        not finite or massCutoff is not in (0, 1]
PlummerStars samplePlummer(const PlummerSampling& options, std::mt19937_64& rng);

/// The enclosed mass fraction M(u) = u^3 (1 + u^2)^(-3/2) at u = r / a.
double plummerEnclosedMass(double u);
/// 1 - M(u), computed without cancellation for large u.
double plummerMassBeyond(double u);

/// The K of ls'(r) ~ K N^(-1/3) (r/a)^(2/3) for r >> a: K = (5/3) (4 pi / 3)^(1/3) ~ 2.68665.
double plummerSlopeConstant();

/// @brief The radius where ls'(r) = slope: the unique root (ls' increases from 0 to infinity),
/// found by bisection to double precision.
/// @param slope the target derivative (dimensionless, > 0)
/// @param stars N > 0; @param scale a > 0 (length units)
/// @return r (length units)
/// @throw std::invalid_argument unless all three are positive and finite
double plummerRadiusOfSlope(double slope, double stars, double scale);

/// The large-N form of plummerRadiusOfSlope: r ~ a slope^(3/2) K^(-3/2) N^(1/2) (length units).
double plummerRadiusOfSlopeAsymptotic(double slope, double stars, double scale);

/// What the paper's Lemmas 8 and 9 are about, for one target slope s.
struct PlummerSlopeAnalysis {
  double slope = 0;                  ///< s (dimensionless)
  double radius = 0;                 ///< r_s with ls'(r_s) = s, exact (length units)
  double radiusAsymptotic = 0;       ///< a s^(3/2) K^(-3/2) sqrt(N) (length units)
  double expectedBeyond = 0;         ///< N (1 - M(r_s / a)): expected stars beyond r_s
  double expectedBeyondAsymptotic = 0;  ///< the N -> infinity limit (3/2) K^3 / s^3
  double probabilityNoneBeyond = 0;  ///< M(r_s / a)^N: no star beyond r_s (tiny: 2.4e-13 for s = 1)
};

/// @brief Analyse the untruncated model for the slope s (see plummer.cpp for the derivation).
/// @throw std::invalid_argument as plummerRadiusOfSlope
PlummerSlopeAnalysis analyzePlummerSlope(double slope, double stars, double scale);

}  // namespace wellspaced
