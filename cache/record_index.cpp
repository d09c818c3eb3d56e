#include "cache/record_index.h"

namespace smokevis {

void RecordIndex::reset(const Bounds3& world, int leaf_capacity, int max_depth) {
  world_ = world;
  leaf_capacity_ = std::max(leaf_capacity, 2);
  max_depth_ = std::max(max_depth, 0);
  nodes_.clear();
  overflow_.clear();
  overflow_box_.clear();
  count_ = 0;
  Node root;
  root.b = world;
  root.capacity = uint32_t(leaf_capacity_);
  nodes_.push_back(std::move(root));
}

void RecordIndex::insert(uint32_t id, const Bounds3& b, bool overflow) {
  ++count_;
  if (overflow || !inWorld(b)) {
    overflow_.push_back(id);
    overflow_box_.push_back(b);
    return;
  }
  insertAt(0, Ref{b, id});
}

void RecordIndex::insertAt(int n, const Ref& r) {
  if (nodes_[n].child >= 0) {
    const int c0 = nodes_[n].child;
    for (int c = 0; c < 8; ++c)
      if (overlaps(nodes_[c0 + c].b, r.box)) insertAt(c0 + c, r);
    return;
  }
  nodes_[n].items.push_back(r);
  if (nodes_[n].items.size() > nodes_[n].capacity && nodes_[n].depth < max_depth_) split(n);
}

void RecordIndex::split(int n) {
  // Splitting must reduce something: if some child would receive every reference (boxes covering
  // the node, or touching its faces), keep the leaf and let it grow instead.
  const Bounds3 b = nodes_[n].b;
  const Vec3 c = b.center();
  Bounds3 cb[8];
  for (int i = 0; i < 8; ++i) {
    cb[i].lo = {(i & 1) ? c.x : b.lo.x, (i & 2) ? c.y : b.lo.y, (i & 4) ? c.z : b.lo.z};
    cb[i].hi = {(i & 1) ? b.hi.x : c.x, (i & 2) ? b.hi.y : c.y, (i & 4) ? b.hi.z : c.z};
  }
  for (int i = 0; i < 8; ++i) {
    size_t cnt = 0;
    for (const Ref& r : nodes_[n].items) cnt += overlaps(cb[i], r.box) ? 1 : 0;
    if (cnt == nodes_[n].items.size()) {
      nodes_[n].capacity *= 2;
      return;
    }
  }
  const int c0 = int(nodes_.size());
  const uint8_t depth = uint8_t(nodes_[n].depth + 1);
  for (int i = 0; i < 8; ++i) {
    Node ch;
    ch.b = cb[i];
    ch.depth = depth;
    ch.capacity = uint32_t(leaf_capacity_);
    nodes_.push_back(std::move(ch));
  }
  std::vector<Ref> items = std::move(nodes_[n].items);
  nodes_[n].items.clear();
  nodes_[n].child = c0;
  for (const Ref& r : items)
    for (int i = 0; i < 8; ++i)
      if (overlaps(nodes_[c0 + i].b, r.box)) insertAt(c0 + i, r);
}

void RecordIndex::removeAt(int n, uint32_t id, const Bounds3& b) {
  if (nodes_[n].child >= 0) {
    for (int c = 0; c < 8; ++c)
      if (overlaps(nodes_[nodes_[n].child + c].b, b)) removeAt(nodes_[n].child + c, id, b);
    return;
  }
  auto& it = nodes_[n].items;
  it.erase(std::remove_if(it.begin(), it.end(), [&](const Ref& r) { return r.id == id; }), it.end());
}

void RecordIndex::update(uint32_t id, const Bounds3& old_bounds, const Bounds3& new_bounds) {
  for (size_t i = 0; i < overflow_.size(); ++i)
    if (overflow_[i] == id) {
      overflow_.erase(overflow_.begin() + long(i));
      overflow_box_.erase(overflow_box_.begin() + long(i));
      --count_;
      insert(id, new_bounds);
      return;
    }
  if (!nodes_.empty()) removeAt(0, id, old_bounds);
  --count_;
  insert(id, new_bounds);
}

std::vector<uint32_t> RecordIndex::overlapping(const Bounds3& b) const {
  std::vector<uint32_t> out;
  for (size_t i = 0; i < overflow_.size(); ++i)
    if (overlaps(overflow_box_[i], b)) out.push_back(overflow_[i]);
  if (!nodes_.empty() && overlaps(nodes_[0].b, b)) {
    std::vector<int> stack{0};
    while (!stack.empty()) {
      const int n = stack.back();
      stack.pop_back();
      const Node& nd = nodes_[n];
      if (nd.child >= 0) {
        for (int c = 0; c < 8; ++c)
          if (overlaps(nodes_[nd.child + c].b, b)) stack.push_back(nd.child + c);
      } else {
        for (const Ref& r : nd.items)
          if (overlaps(r.box, b)) out.push_back(r.id);
      }
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

size_t RecordIndex::memoryBytes() const {
  size_t m = nodes_.capacity() * sizeof(Node) + overflow_.capacity() * (sizeof(uint32_t) + sizeof(Bounds3));
  for (const Node& n : nodes_) m += n.items.capacity() * sizeof(Ref);
  return m;
}

}  // namespace smokevis
