#pragma once
// Spatial index over record influence bounds (axis-aligned boxes), for any record kind (ARIC
// surface zones, Ward spheres, volume zones): an octree in which a box is stored at the level of its
// own size -- in the nodes it overlaps among those whose children are smaller than the box along
// some axis, or in the leaves it overlaps where the tree is not that deep: at most 2 per axis, 8
// in all -- so a box costs a bounded number of references, whatever the tree's depth around it.
// (Copied into every leaf it overlapped, as before, a large zone among small ones was stored in
// each of the fine leaves the small ones made: gigabytes for ~3 000 Ward records in a furnished
// office.) A point query descends root to leaf, tests the boxes stored along the path (and the
// overflow list of boxes not inside the world box) and visits those containing the point in
// increasing id order. Leaves split past `leaf_capacity` references unless no box could move down
// (boxes that all overlap one child go down too: the caches pad the world box by the largest zone,
// so the scene sits in a corner of each first-level octant).
//
// Threading: queries are const and may run concurrently; insert() must not overlap queries (the
// caches insert in a sequential, deterministic phase between parallel phases). Results depend only
// on the set of items, never on timing or insertion order (ids visited in increasing order).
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

  // Adds item `id` (ids may be sparse, need not be dense; at most one item per id) with bounds b.
  void insert(uint32_t id, const Bounds3& b);
  // Replaces the bounds of an item (e.g. a radius shrunk by neighbour clamping): removal + insert.
  void update(uint32_t id, const Bounds3& old_bounds, const Bounds3& new_bounds);

  // f(id) for every item whose box contains p (each once), in increasing id order. If f returns
  // bool, false stops the visit.
  template <class F>
  void forEachContaining(const Vec3& p, F&& f) const {
    IdList ids;
    visitPath(p, [&ids](uint32_t id) { return ids.push(id), true; });
    uint32_t* v = ids.data();
    std::sort(v, v + ids.n);
    for (size_t i = 0; i < ids.n; ++i) {
      if constexpr (std::is_same_v<decltype(f(v[i])), bool>) {
        if (!f(v[i])) return;
      } else {
        f(v[i]);
      }
    }
  }
  // Whether pred(id) holds for some item whose box contains p: the items in storage order, up to
  // the first that satisfies pred (no sorting; for yes/no questions such as "is p covered").
  template <class P>
  bool anyContaining(const Vec3& p, P&& pred) const {
    bool found = false;
    visitPath(p, [&](uint32_t id) { return !(found = pred(id)); });
    return found;
  }
  // How many boxes a point query at p tests (overflow + the boxes stored along its path): the
  // index's cost.
  size_t boxesTestedAt(const Vec3& p) const;
  // Ids of items whose box overlaps b, sorted and unique.
  std::vector<uint32_t> overlapping(const Bounds3& b) const;
  // The same ids appended to *out, unsorted and with repeats (an item is met once per node holding
  // it), for callers that gather several queries and sort once. *stack is the traversal's; both are
  // the caller's, reused across queries so that a query does not allocate once they have grown.
  void appendOverlapping(const Bounds3& b, std::vector<uint32_t>* out, std::vector<int>* stack) const;

  size_t size() const { return count_; }
  size_t nodeCount() const { return nodes_.size(); }
  // Stored references (an item counts once per node that holds it, overflow items once).
  size_t references() const;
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
    std::vector<Ref> items;  // leaf: every box overlapping it; inner node: those larger than a child
  };
  // The child of inner node nd whose octant holds p (p on a centre plane: the lower one).
  static int childAt(const Node& nd, const Vec3& p) {
    const Vec3 c = nd.b.center();
    return nd.child + (p.x > c.x ? 1 : 0) + (p.y > c.y ? 2 : 0) + (p.z > c.z ? 4 : 0);
  }
  // Whether box r may go down into node b's children: no larger than a child along any axis (so it
  // overlaps at most two children per axis, at any depth).
  static bool movable(const Bounds3& r, const Bounds3& b) {
    const Vec3 dr = r.hi - r.lo, db = b.hi - b.lo;
    return (dr.x <= 0.5f * db.x) & (dr.y <= 0.5f * db.y) & (dr.z <= 0.5f * db.z);
  }
  // The ids a point query collects before sorting; no allocation up to kLocal ids.
  struct IdList {
    static constexpr size_t kLocal = 64;
    uint32_t local[kLocal];
    std::vector<uint32_t> spill;
    size_t n = 0;
    void push(uint32_t id) {
      if (n < kLocal) {
        local[n] = id;
      } else {
        if (n == kLocal) spill.assign(local, local + kLocal);
        spill.push_back(id);
      }
      ++n;
    }
    uint32_t* data() { return n <= kLocal ? local : spill.data(); }
  };
  // f(id) for the items whose box contains p, in storage order (overflow list, then the nodes from
  // the root down to p's leaf), each once; false from f stops.
  template <class F>
  void visitPath(const Vec3& p, F&& f) const {
    for (uint32_t i = 0; i < overflow_.size(); ++i)
      if (inside(overflow_box_[i], p) && !f(overflow_[i])) return;
    if (nodes_.empty() || !nodes_[0].b.contains(p)) return;
    for (int n = 0;;) {
      const Node& nd = nodes_[n];
      for (const Ref& r : nd.items)
        if (inside(r.box, p) && !f(r.id)) return;
      if (nd.child < 0) return;
      n = childAt(nd, p);
    }
  }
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
  // Whether insert(id, b) puts the item in the octree (b inside the world box), not on the
  // overflow list.
  bool inWorld(const Bounds3& b) const { return !nodes_.empty() && containsBox(nodes_[0].b, b); }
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
