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

  // Adds item `id` (ids may be sparse, need not be dense) with bounds b.
  void insert(uint32_t id, const Bounds3& b);
  // Replaces the bounds of an item (e.g. a radius shrunk by neighbour clamping): removal + insert.
  void update(uint32_t id, const Bounds3& old_bounds, const Bounds3& new_bounds);

  // f(id) for every item whose box contains p (each at most once).
  template <class F>
  void forEachContaining(const Vec3& p, F&& f) const {
    for (uint32_t i = 0; i < overflow_.size(); ++i)
      if (overflow_box_[i].contains(p)) f(overflow_[i]);
    if (nodes_.empty() || !nodes_[0].b.contains(p)) return;
    int n = 0;
    while (nodes_[n].child >= 0) {
      const Node& nd = nodes_[n];
      const Vec3 c = nd.b.center();
      n = nd.child + (p.x > c.x ? 1 : 0) + (p.y > c.y ? 2 : 0) + (p.z > c.z ? 4 : 0);
    }
    for (const Ref& r : nodes_[n].items)
      if (r.box.contains(p)) f(r.id);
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
