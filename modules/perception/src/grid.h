#pragma once
// Internal: a uniform grid over points for neighbour searches (cells numbered in the order of
// their first point, points bucketed per cell by counting sort: O(N), no sorting).

#include <cmath>
#include <cstdint>
#include <vector>

#include "sweep/core/check.h"
#include "sweep/geometry/types.h"

namespace sweep::perception::internal {

inline constexpr int kCellBits = 21;
inline constexpr std::int64_t kCellOffset = 1 << (kCellBits - 1);
inline constexpr std::uint64_t kNoKey = ~0ull;

// uint64 -> int map, open addressing with linear probing.
class HashIndex {
 public:
  explicit HashIndex(std::size_t expected = 16) {
    std::size_t cap = 16;
    while (cap < 2 * expected) cap *= 2;
    Reset(cap);
  }
  int Find(std::uint64_t k) const {
    for (std::size_t i = Slot(k);; i = (i + 1) & mask_) {
      if (keys_[i] == k) return vals_[i];
      if (keys_[i] == kNoKey) return -1;
    }
  }
  // Value for k; inserts `v` when absent.
  int FindOrInsert(std::uint64_t k, int v) {
    if (2 * (size_ + 1) > keys_.size()) Grow();
    for (std::size_t i = Slot(k);; i = (i + 1) & mask_) {
      if (keys_[i] == k) return vals_[i];
      if (keys_[i] == kNoKey) {
        keys_[i] = k;
        vals_[i] = v;
        ++size_;
        return v;
      }
    }
  }
  std::size_t size() const { return size_; }

 private:
  std::size_t Slot(std::uint64_t k) const { return static_cast<std::size_t>((k * 0x9E3779B97F4A7C15ull) >> shift_); }
  void Reset(std::size_t cap) {
    keys_.assign(cap, kNoKey);
    vals_.assign(cap, -1);
    mask_ = cap - 1;
    shift_ = 64;
    for (std::size_t c = cap; c > 1; c >>= 1) --shift_;
    size_ = 0;
  }
  void Grow() {
    std::vector<std::uint64_t> ok = std::move(keys_);
    std::vector<int> ov = std::move(vals_);
    Reset(ok.size() * 2);
    for (std::size_t i = 0; i < ok.size(); ++i)
      if (ok[i] != kNoKey) FindOrInsert(ok[i], ov[i]);
  }
  std::vector<std::uint64_t> keys_;
  std::vector<int> vals_;
  std::size_t mask_ = 0;
  int shift_ = 60;
  std::size_t size_ = 0;
};

struct CellCoord {
  int x, y, z;
};

inline CellCoord CellOf(const geometry::Vec3& p, double inv_cell) {
  return {static_cast<int>(std::floor(p.x() * inv_cell)), static_cast<int>(std::floor(p.y() * inv_cell)),
          static_cast<int>(std::floor(p.z() * inv_cell))};
}

inline std::uint64_t CellKey(int x, int y, int z) {
  auto part = [](int c) { return static_cast<std::uint64_t>(c + kCellOffset) & ((1ull << kCellBits) - 1); };
  return (part(x) << (2 * kCellBits)) | (part(y) << kCellBits) | part(z);
}

// Points (a subset given by `indices`, or all) bucketed into cells of edge `cell`.
struct PointGrid {
  double cell = 0;
  std::vector<CellCoord> coords;     // per cell
  std::vector<int> start;            // per cell + 1: range in `items`
  std::vector<int> items;            // positions into the subset (0..n-1)
  std::vector<int> cell_of;          // per subset position
  HashIndex index;

  PointGrid(const std::vector<geometry::Vec3>& pts, const std::vector<int>* indices, double cell_m)
      : cell(cell_m), index(indices ? indices->size() / 2 : pts.size() / 2) {
    const std::size_t n = indices ? indices->size() : pts.size();
    const double inv = 1.0 / cell_m;
    cell_of.resize(n);
    std::vector<int> count;
    for (std::size_t i = 0; i < n; ++i) {
      const geometry::Vec3& p = pts[indices ? (*indices)[i] : i];
      const CellCoord c = CellOf(p, inv);
      SWEEP_THROW_UNLESS(std::abs(static_cast<std::int64_t>(c.x)) < kCellOffset &&
                             std::abs(static_cast<std::int64_t>(c.y)) < kCellOffset &&
                             std::abs(static_cast<std::int64_t>(c.z)) < kCellOffset,
                         "point ({}, {}, {}) is too far from the origin for a {} m grid (limit 2^20 cells)", p.x(),
                         p.y(), p.z(), cell_m);
      const int id = index.FindOrInsert(CellKey(c.x, c.y, c.z), static_cast<int>(coords.size()));
      if (id == static_cast<int>(coords.size())) {
        coords.push_back(c);
        count.push_back(0);
      }
      cell_of[i] = id;
      ++count[id];
    }
    start.assign(coords.size() + 1, 0);
    for (std::size_t c = 0; c < coords.size(); ++c) start[c + 1] = start[c] + count[c];
    items.resize(n);
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) items[fill[cell_of[i]]++] = static_cast<int>(i);
  }
  std::size_t num_cells() const { return coords.size(); }
  // The ids of the (up to 27) occupied cells around cell c, c included.
  void Neighbors(int c, std::vector<int>* out) const {
    out->clear();
    const CellCoord& k = coords[c];
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int id = index.Find(CellKey(k.x + dx, k.y + dy, k.z + dz));
          if (id >= 0) out->push_back(id);
        }
  }
};

}  // namespace sweep::perception::internal
