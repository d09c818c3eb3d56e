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

void RecordIndex::insert(uint32_t id, const Bounds3& b) {
  ++count_;
  if (!inWorld(b)) {
    overflow_.push_back(id);
    overflow_box_.push_back(b);
    return;
  }
  insertAt(0, Ref{b, id});
}

void RecordIndex::insertAt(int n, const Ref& r) {
  if (nodes_[n].child >= 0) {
    if (!movable(r.box, nodes_[n].b)) {  // larger than a child: kept here
      nodes_[n].items.push_back(r);
      return;
    }
    const int c0 = nodes_[n].child;
    for (int c = 0; c < 8; ++c)
      if (overlaps(nodes_[c0 + c].b, r.box)) insertAt(c0 + c, r);
    return;
  }
  nodes_[n].items.push_back(r);
  if (nodes_[n].items.size() > nodes_[n].capacity && nodes_[n].depth < max_depth_) split(n);
}

void RecordIndex::split(int n) {
  // Splitting must move something down: if no box is small enough, keep the leaf and let it grow.
  // (Boxes that all overlap one child still go down: that child is half the size, and they stop
  // where they are larger than half a node, so the chain is as deep as their size makes it.)
  const Bounds3 b = nodes_[n].b;
  const Vec3 c = b.center();
  Bounds3 cb[8];
  for (int i = 0; i < 8; ++i) {
    cb[i].lo = {(i & 1) ? c.x : b.lo.x, (i & 2) ? c.y : b.lo.y, (i & 4) ? c.z : b.lo.z};
    cb[i].hi = {(i & 1) ? b.hi.x : c.x, (i & 2) ? b.hi.y : c.y, (i & 4) ? b.hi.z : c.z};
  }
  size_t moving = 0;
  for (const Ref& r : nodes_[n].items) moving += movable(r.box, b) ? 1 : 0;
  if (moving == 0) {
    nodes_[n].capacity *= 2;
    return;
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
  for (const Ref& r : items) {
    if (!movable(r.box, b)) {
      nodes_[n].items.push_back(r);
      continue;
    }
    for (int i = 0; i < 8; ++i)
      if (overlaps(nodes_[c0 + i].b, r.box)) insertAt(c0 + i, r);
  }
}

void RecordIndex::removeAt(int n, uint32_t id, const Bounds3& b) {
  auto& it = nodes_[n].items;
  it.erase(std::remove_if(it.begin(), it.end(), [&](const Ref& r) { return r.id == id; }), it.end());
  if (nodes_[n].child >= 0)
    for (int c = 0; c < 8; ++c)
      if (overlaps(nodes_[nodes_[n].child + c].b, b)) removeAt(nodes_[n].child + c, id, b);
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
  std::vector<int> stack;
  appendOverlapping(b, &out, &stack);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

void RecordIndex::appendOverlapping(const Bounds3& b, std::vector<uint32_t>* out, std::vector<int>* stack) const {
  for (size_t i = 0; i < overflow_.size(); ++i)
    if (overlaps(overflow_box_[i], b)) out->push_back(overflow_[i]);
  if (nodes_.empty() || !overlaps(nodes_[0].b, b)) return;
  stack->assign(1, 0);
  while (!stack->empty()) {
    const int n = stack->back();
    stack->pop_back();
    const Node& nd = nodes_[n];
    for (const Ref& r : nd.items)
      if (overlaps(r.box, b)) out->push_back(r.id);
    if (nd.child >= 0)
      for (int c = 0; c < 8; ++c)
        if (overlaps(nodes_[nd.child + c].b, b)) stack->push_back(nd.child + c);
  }
}

size_t RecordIndex::memoryBytes() const {
  size_t m = nodes_.capacity() * sizeof(Node) + overflow_.capacity() * (sizeof(uint32_t) + sizeof(Bounds3));
  for (const Node& n : nodes_) m += n.items.capacity() * sizeof(Ref);
  return m;
}

size_t RecordIndex::references() const {
  size_t m = overflow_.size();
  for (const Node& n : nodes_) m += n.items.size();
  return m;
}

size_t RecordIndex::boxesTestedAt(const Vec3& p) const {
  size_t m = overflow_.size();
  if (nodes_.empty() || !nodes_[0].b.contains(p)) return m;
  for (int n = 0;;) {
    const Node& nd = nodes_[n];
    m += nd.items.size();
    if (nd.child < 0) return m;
    n = childAt(nd, p);
  }
}

}  // namespace smokevis
