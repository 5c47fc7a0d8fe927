/// @file cone_envelope.cpp
/// @brief The exact lower Lipschitz envelope of weighted sites by branch and bound.
///
/// Exactness in floating point: a node's bound minHeight + alpha * dist(query, node box) is never
/// above a site's value h_i + alpha * dist(query, p_i) for a site of the node, also after
/// rounding (per-axis gaps to the box are at most the per-axis differences to a point inside it,
/// and +, *, sqrt round monotonically), so the search never prunes a site that would lower the
/// result.
#include "cone_envelope.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace wellspaced::detail {

namespace {

constexpr std::uint32_t kLeafSites = 8;

}  // namespace

template <int D>
ConeEnvelope<D>::ConeEnvelope(std::vector<Vec<D>> points, std::vector<double> heights, double slope)
    : slope_(slope) {
  if (points.empty() || points.size() != heights.size())
    throw std::invalid_argument("cone envelope: expected as many heights as sites, and at least one site");
  if (points.size() >= std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("cone envelope: too many sites");
  // Sort the sites into kd-tree order through a permutation, then lay them out in that order.
  std::vector<std::uint32_t> order(points.size());
  std::iota(order.begin(), order.end(), 0u);
  points_ = std::move(points);
  heights_ = std::move(heights);
  std::vector<Vec<D>> sortedPoints;
  std::vector<double> sortedHeights;
  nodes_.reserve(2 * points_.size() / kLeafSites + 2);
  build(order, 0, std::uint32_t(order.size()));
  sortedPoints.reserve(order.size());
  sortedHeights.reserve(order.size());
  for (std::uint32_t i : order) {
    sortedPoints.push_back(points_[i]);
    sortedHeights.push_back(heights_[i]);
  }
  points_ = std::move(sortedPoints);
  heights_ = std::move(sortedHeights);
}

template <int D>
std::uint32_t ConeEnvelope<D>::build(std::vector<std::uint32_t>& order, std::uint32_t begin, std::uint32_t end) {
  const std::uint32_t id = std::uint32_t(nodes_.size());
  nodes_.push_back({});
  AABB<D> box;
  double minHeight = std::numeric_limits<double>::infinity();
  for (std::uint32_t k = begin; k < end; ++k) {
    box.extend(points_[order[k]]);
    minHeight = std::min(minHeight, heights_[order[k]]);
  }
  std::uint32_t left = 0, right = 0;
  if (end - begin > kLeafSites) {
    int axis = 0;
    for (int k = 1; k < D; ++k)
      if (box.hi[k] - box.lo[k] > box.hi[axis] - box.lo[axis]) axis = k;
    const std::uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                     [&](std::uint32_t a, std::uint32_t b) { return points_[a][axis] < points_[b][axis]; });
    left = build(order, begin, mid);
    right = build(order, mid, end);
  }
  nodes_[id] = {box, minHeight, begin, end, left, right};
  return id;
}

template <int D>
template <class BoxDistance, class PointDistance>
double ConeEnvelope<D>::search(const BoxDistance& boxDistance, const PointDistance& pointDistance) const {
  struct Item {
    std::uint32_t node;
    double bound;
  };
  auto bound = [&](std::uint32_t n) { return nodes_[n].minHeight + slope_ * boxDistance(nodes_[n].box); };
  Item stack[128];  // depth-first: at most one pending sibling per level of a balanced tree
  int top = 0;
  stack[top++] = {0, bound(0)};
  double best = std::numeric_limits<double>::infinity();
  while (top > 0) {
    const Item item = stack[--top];
    if (item.bound >= best) continue;
    const KdNode& n = nodes_[item.node];
    if (n.left == 0) {
      for (std::uint32_t i = n.begin; i < n.end; ++i)
        best = std::min(best, heights_[i] + slope_ * pointDistance(points_[i]));
      continue;
    }
    Item a{n.left, bound(n.left)}, b{n.right, bound(n.right)};
    if (b.bound < a.bound) std::swap(a, b);
    if (b.bound < best) stack[top++] = b;  // the farther child waits
    if (a.bound < best) stack[top++] = a;
  }
  return best;
}

template <int D>
double ConeEnvelope<D>::value(const Vec<D>& x) const {
  return search([&](const AABB<D>& b) { return b.distanceTo(x); },
                [&](const Vec<D>& p) { return distance(x, p); });
}

template <int D>
double ConeEnvelope<D>::minimum(const AABB<D>& box) const {
  return search([&](const AABB<D>& b) { return b.distanceTo(box); },
                [&](const Vec<D>& p) { return box.distanceTo(p); });
}

template class ConeEnvelope<2>;
template class ConeEnvelope<3>;

}  // namespace wellspaced::detail
