/// @file stratified_cells.h
/// @brief Internal: how a leaf is cut into the cells that each get one candidate (the filter's
///        drawing, and the octree's choice of root side, which predicts it).
#pragma once

#include <array>
#include <cmath>

namespace wellspaced {

/// The cells of a box cut cellsPerAxis[0] x ... per axis.
template <int D>
int cellCount(const std::array<int, D>& cellsPerAxis) {
  int cells = 1;
  for (const int n : cellsPerAxis) cells *= n;
  return cells;
}

/// L^D: the stratified cells (candidates) of an octree leaf where g is known constant.
template <int D>
int cellsPerLeaf(int oversampling) {
  std::array<int, D> full;
  full.fill(oversampling);
  return cellCount<D>(full);
}

/// @brief visit(j, digits) for the cells j of a box cut cellsPerAxis[0] x ... per axis, in
/// order, axis 0's digit fastest (counted up, not divided out: drawing calls it for every leaf).
/// Returns the number of cells.
template <int D, class Visit>
int forEachCell(const std::array<int, D>& cellsPerAxis, const Visit& visit) {
  const int cells = cellCount<D>(cellsPerAxis);
  std::array<int, D> digit{};
  for (int j = 0; j < cells; ++j) {
    visit(j, digit);
    for (int k = 0; k < D && ++digit[k] == cellsPerAxis[k]; ++k) digit[k] = 0;
  }
  return cells;
}

/// @brief The stratified cells per axis of a graded leaf: the fewest (at most L per axis) whose
/// cells' diameter does not exceed gLo, a lower bound of g over the leaf, so that every point of
/// the leaf has its cell's candidate within g. The octree guarantees L per axis suffice
/// (sqrt(D) side / L <= gLo); where g's bound lies above that (g varies, and leaves come in
/// powers of two), fewer cells keep the guarantee with fewer candidates: the axes are refined one
/// at a time, the coarsest first, starting from axis firstAxis (the leaf's hash: no axis is
/// favoured; the count does not depend on it).
/// @param side the leaf's side; @param gLo a lower bound of g over the leaf (same units)
/// @param oversampling L
template <int D>
std::array<int, D> stratifiedCells(double side, double gLo, int oversampling, int firstAxis) {
  std::array<int, D> n;
  n.fill(1);
  const auto diameter = [&] {
    double sum = 0;
    for (int k = 0; k < D; ++k) sum += 1.0 / (double(n[k]) * n[k]);
    return side * std::sqrt(sum) * (1 + 1e-12);  // slack for the candidates' rounding
  };
  while (diameter() > gLo) {
    int axis = -1;
    for (int i = 0; i < D; ++i) {
      const int k = (firstAxis + i) % D;
      if (n[k] < oversampling && (axis < 0 || n[k] < n[axis])) axis = k;
    }
    if (axis < 0) break;  // L per axis: what the octree guarantees
    ++n[axis];
  }
  return n;
}

}  // namespace wellspaced
