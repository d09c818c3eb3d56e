#pragma once
// Spatial index over record influence bounds (axis-aligned boxes), for any record kind (ARIC
// surface zones, Ward spheres, volume zones): an octree whose leaves hold references to every box
// overlapping them (replication), so a point query is one root-to-leaf descent plus a scan of a
// short list. Leaves split past `leaf_capacity` references unless one child would get them all
// (boxes that cover the leaf or touch its faces: splitting would only replicate them). Boxes not
// contained in the root go to an overflow list scanned by every query.
//
// Threading: queries are const and may run concurrently; insert() must not overlap queries (the
// caches insert in a sequential, deterministic phase between parallel phases). Results depend only
// on the insertion sequence, never on timing.
#include <algorithm>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "core/vecmath.h"

namespace smokevis {

class RecordIndex {
 public:
  RecordIndex() = default;
  explicit RecordIndex(const Bounds3& world, int leaf_capacity = 16, int max_depth = 18) {
    reset(world, leaf_capacity, max_depth);
  }
  void reset(const Bounds3& world, int leaf_capacity = 16, int max_depth = 18);

  // Adds item `id` (ids may be sparse, need not be dense) with bounds b. `overflow` puts it on the
  // overflow list even if b fits the world (an index that must visit its items in the same order
  // as another index holding larger boxes of the same items: see inWorld()).
  void insert(uint32_t id, const Bounds3& b, bool overflow = false);
  // Whether insert(id, b) would put the item in the octree (b inside the world box).
  bool inWorld(const Bounds3& b) const { return !nodes_.empty() && containsBox(nodes_[0].b, b); }
  // Replaces the bounds of an item (e.g. a radius shrunk by neighbour clamping): removal + insert.
  void update(uint32_t id, const Bounds3& old_bounds, const Bounds3& new_bounds);

  // f(id) for every item whose box contains p (each at most once), in a fixed order (the overflow
  // list, then the leaf's list, each in insertion order). If f returns bool, false stops the visit.
  template <class F>
  void forEachContaining(const Vec3& p, F&& f) const {
    auto visit = [&f](uint32_t id) {
      if constexpr (std::is_same_v<decltype(f(id)), bool>)
        return f(id);
      else
        return (f(id), true);
    };
    for (uint32_t i = 0; i < overflow_.size(); ++i)
      if (inside(overflow_box_[i], p) && !visit(overflow_[i])) return;
    if (nodes_.empty() || !nodes_[0].b.contains(p)) return;
    int n = 0;
    while (nodes_[n].child >= 0) {
      const Node& nd = nodes_[n];
      const Vec3 c = nd.b.center();
      n = nd.child + (p.x > c.x ? 1 : 0) + (p.y > c.y ? 2 : 0) + (p.z > c.z ? 4 : 0);
    }
    for (const Ref& r : nodes_[n].items)
      if (inside(r.box, p) && !visit(r.id)) return;
  }
  // How many boxes a point query at p tests (overflow + its leaf's list): the index's cost.
  size_t boxesTestedAt(const Vec3& p) const {
    size_t m = overflow_.size();
    if (nodes_.empty() || !nodes_[0].b.contains(p)) return m;
    int n = 0;
    while (nodes_[n].child >= 0) {
      const Vec3 c = nodes_[n].b.center();
      n = nodes_[n].child + (p.x > c.x ? 1 : 0) + (p.y > c.y ? 2 : 0) + (p.z > c.z ? 4 : 0);
    }
    return m + nodes_[n].items.size();
  }
  // Ids of items whose box overlaps b, sorted and unique.
  std::vector<uint32_t> overlapping(const Bounds3& b) const;

  size_t size() const { return count_; }
  size_t nodeCount() const { return nodes_.size(); }
  size_t memoryBytes() const;
  const Bounds3& world() const { return world_; }

 private:
  struct Ref {
    Bounds3 box;
    uint32_t id;
  };
  struct Node {
    Bounds3 b;
    int32_t child = -1;  // index of the first of 8 children, -1 = leaf
    uint8_t depth = 0;
    uint32_t capacity = 16;
    std::vector<Ref> items;
  };
  // Bounds3::contains without the short-circuit branches (the leaf scan's hot test; most boxes
  // fail one of the six comparisons at random).
  static bool inside(const Bounds3& b, const Vec3& p) {
    return (p.x >= b.lo.x) & (p.x <= b.hi.x) & (p.y >= b.lo.y) & (p.y <= b.hi.y) & (p.z >= b.lo.z) & (p.z <= b.hi.z);
  }
  static bool overlaps(const Bounds3& a, const Bounds3& b) {
    return a.lo.x <= b.hi.x && a.hi.x >= b.lo.x && a.lo.y <= b.hi.y && a.hi.y >= b.lo.y && a.lo.z <= b.hi.z &&
           a.hi.z >= b.lo.z;
  }
  static bool containsBox(const Bounds3& outer, const Bounds3& in) {
    return in.lo.x >= outer.lo.x && in.lo.y >= outer.lo.y && in.lo.z >= outer.lo.z && in.hi.x <= outer.hi.x &&
           in.hi.y <= outer.hi.y && in.hi.z <= outer.hi.z;
  }
  void insertAt(int n, const Ref& r);
  void split(int n);
  void removeAt(int n, uint32_t id, const Bounds3& b);

  Bounds3 world_;
  int leaf_capacity_ = 16, max_depth_ = 18;
  std::vector<Node> nodes_;
  std::vector<uint32_t> overflow_;
  std::vector<Bounds3> overflow_box_;
  size_t count_ = 0;
};

}  // namespace smokevis
