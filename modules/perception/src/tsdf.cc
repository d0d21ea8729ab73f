#include "sweep/perception/tsdf.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>

#include "sweep/core/check.h"

namespace sweep::perception {
using geometry::Iso3;
using geometry::PointCloud;
using geometry::Vec3;

namespace {

constexpr int kB = 8;                 // voxels per block edge
constexpr int kBlockVoxels = kB * kB * kB;
constexpr int kAxisBits = 21;
constexpr std::int64_t kAxisOffset = 1 << (kAxisBits - 1);
constexpr std::uint64_t kEmpty = ~0ull;

struct Voxel {
  float tsdf = 1.f;    // signed distance / truncation, in [-1, 1]
  float weight = 0.f;
  std::array<std::uint8_t, 3> rgb{};
};

struct Block {
  std::array<int, 3> coord{};
  int last_frame = -1;
  std::array<Voxel, kBlockVoxels> v;
};

std::uint64_t Key(int bx, int by, int bz) {
  auto part = [](int c) { return static_cast<std::uint64_t>(c + kAxisOffset) & ((1ull << kAxisBits) - 1); };
  return (part(bx) << (2 * kAxisBits)) | (part(by) << kAxisBits) | part(bz);
}

int FloorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// Open addressing, linear probing, power-of-two capacity (faster than std::unordered_map for
// the millions of look-ups an integration does).
class BlockMap {
 public:
  BlockMap() { Rehash(1 << 12); }
  int Find(std::uint64_t k) const {
    for (std::size_t i = Slot(k);; i = (i + 1) & mask_) {
      if (keys_[i] == k) return vals_[i];
      if (keys_[i] == kEmpty) return -1;
    }
  }
  // Returns the value for k, inserting `v` when absent (then *inserted = true).
  int FindOrInsert(std::uint64_t k, int v, bool* inserted) {
    if (2 * (size_ + 1) > keys_.size()) Rehash(keys_.size() * 2);
    for (std::size_t i = Slot(k);; i = (i + 1) & mask_) {
      if (keys_[i] == k) {
        *inserted = false;
        return vals_[i];
      }
      if (keys_[i] == kEmpty) {
        keys_[i] = k;
        vals_[i] = v;
        ++size_;
        *inserted = true;
        return v;
      }
    }
  }
  std::size_t size() const { return size_; }

 private:
  std::size_t Slot(std::uint64_t k) const { return static_cast<std::size_t>((k * 0x9E3779B97F4A7C15ull) >> shift_); }
  void Rehash(std::size_t cap) {
    std::vector<std::uint64_t> ok = std::move(keys_);
    std::vector<int> ov = std::move(vals_);
    keys_.assign(cap, kEmpty);
    vals_.assign(cap, -1);
    mask_ = cap - 1;
    shift_ = 64 - static_cast<int>(std::log2(static_cast<double>(cap)) + 0.5);
    size_ = 0;
    for (std::size_t i = 0; i < ok.size(); ++i) {
      if (ok[i] == kEmpty) continue;
      bool ins;
      FindOrInsert(ok[i], ov[i], &ins);
    }
  }
  std::vector<std::uint64_t> keys_;
  std::vector<int> vals_;
  std::size_t mask_ = 0;
  int shift_ = 52;
  std::size_t size_ = 0;
};

}  // namespace

struct TsdfVolume::Impl {
  BlockMap map;
  std::deque<Block> blocks;
  std::vector<int> visible;
  int frame = 0;
  bool has_color = false;

  std::size_t max_blocks = 0;
  double voxel_size_m = 0;

  int GetOrCreate(int bx, int by, int bz) {
    if (blocks.size() >= max_blocks && map.Find(Key(bx, by, bz)) < 0)
      SWEEP_THROW(Status::kInvalidArgument,
                  "the TSDF volume needs more than max_blocks {} blocks of 8^3 voxels ({:.0f} MiB) at voxel_size_m "
                  "{} m (after {} frames); use a larger voxel_size_m", max_blocks,
                  static_cast<double>(max_blocks) * sizeof(Block) / (1 << 20), voxel_size_m, frame);
    bool inserted = false;
    const int idx = map.FindOrInsert(Key(bx, by, bz), static_cast<int>(blocks.size()), &inserted);
    if (inserted) {
      blocks.emplace_back();
      blocks.back().coord = {bx, by, bz};
    }
    return idx;
  }
  const Voxel* VoxelAt(int ix, int iy, int iz) const {
    const int bx = FloorDiv(ix, kB), by = FloorDiv(iy, kB), bz = FloorDiv(iz, kB);
    const int b = map.Find(Key(bx, by, bz));
    if (b < 0) return nullptr;
    const int lx = ix - bx * kB, ly = iy - by * kB, lz = iz - bz * kB;
    return &blocks[b].v[lx + kB * (ly + kB * lz)];
  }
};

TsdfVolume::TsdfVolume(const TsdfOptions& o) : options_(o), impl_(std::make_unique<Impl>()) {
  impl_->max_blocks = o.max_blocks;
  impl_->voxel_size_m = o.voxel_size_m;
  SWEEP_THROW_UNLESS(std::isfinite(o.voxel_size_m) && o.voxel_size_m > 0, "TSDF voxel_size_m must be > 0, got {}",
                     o.voxel_size_m);
  SWEEP_THROW_UNLESS(std::isfinite(o.truncation_m) && o.truncation_m >= o.voxel_size_m,
                     "TSDF truncation_m must be >= voxel_size_m ({}), got {}", o.voxel_size_m, o.truncation_m);
  SWEEP_THROW_UNLESS(o.depth_min_m >= 0 && o.depth_max_m > o.depth_min_m,
                     "TSDF depth range must satisfy 0 <= depth_min_m < depth_max_m, got [{}, {}]", o.depth_min_m,
                     o.depth_max_m);
  SWEEP_THROW_UNLESS(o.max_weight >= 1, "TSDF max_weight must be >= 1, got {}", o.max_weight);
}
TsdfVolume::~TsdfVolume() = default;
TsdfVolume::TsdfVolume(TsdfVolume&&) noexcept = default;
TsdfVolume& TsdfVolume::operator=(TsdfVolume&&) noexcept = default;

std::size_t TsdfVolume::num_blocks() const { return impl_->blocks.size(); }

int TsdfVolume::Integrate(const geometry::DepthImage& depth, const geometry::ColorImage& color,
                          const CameraIntrinsics& K, double depth_scale, const Iso3& X_WC) {
  SWEEP_THROW_UNLESS(depth.width == K.width && depth.height == K.height &&
                         depth.data.size() == static_cast<std::size_t>(K.width) * K.height,
                     "TSDF: depth image {}x{} does not match the intrinsics {}x{}", depth.width, depth.height,
                     K.width, K.height);
  const bool use_color = color.width > 0;
  SWEEP_THROW_UNLESS(!use_color || (color.width == K.width && color.height == K.height),
                     "TSDF: colour image {}x{} does not match the depth image {}x{}", color.width, color.height,
                     K.width, K.height);
  SWEEP_THROW_UNLESS(depth_scale > 0, "TSDF: depth_scale must be > 0, got {}", depth_scale);
  Impl& m = *impl_;
  if (use_color) m.has_color = true;
  const int frame = ++m.frame;
  const double vs = options_.voxel_size_m, trunc = options_.truncation_m;
  const double block_m = vs * kB;
  const double inv_scale = 1.0 / depth_scale;
  const int W = K.width, H = K.height;

  // 1. Allocate the blocks that the truncation band of every valid measurement touches.
  m.visible.clear();
  const Vec3 o_W = X_WC.translation();
  const Eigen::Matrix3d R_WC = X_WC.linear();
  const int samples = std::max(2, static_cast<int>(std::ceil(2 * trunc / (0.5 * block_m))) + 1);
  std::vector<std::uint64_t> last_key(samples, kEmpty);
  int valid = 0;
  for (int v = 0; v < H; ++v) {
    std::fill(last_key.begin(), last_key.end(), kEmpty);
    for (int u = 0; u < W; ++u) {
      const double d = depth.data[static_cast<std::size_t>(v) * W + u] * inv_scale;
      if (d <= options_.depth_min_m || d > options_.depth_max_m) continue;
      ++valid;
      const Vec3 ray_C((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
      const Vec3 ray_W = R_WC * ray_C;  // world displacement per metre of depth
      for (int s = 0; s < samples; ++s) {
        const double ds = d - trunc + (2 * trunc) * s / (samples - 1);
        if (ds <= 0) continue;
        const Vec3 p = o_W + ray_W * ds;
        const int bx = static_cast<int>(std::floor(p.x() / block_m + 0.5 / kB));
        const int by = static_cast<int>(std::floor(p.y() / block_m + 0.5 / kB));
        const int bz = static_cast<int>(std::floor(p.z() / block_m + 0.5 / kB));
        const std::uint64_t key = Key(bx, by, bz);
        if (key == last_key[s]) continue;
        last_key[s] = key;
        const int b = m.GetOrCreate(bx, by, bz);
        Block& blk = m.blocks[b];
        if (blk.last_frame != frame) {
          blk.last_frame = frame;
          m.visible.push_back(b);
        }
      }
    }
  }

  // 2. Projective update of every voxel of the touched blocks (Curless & Levoy 1996, eq. 1-2:
  //    running weighted average, weight capped).
  const Iso3 X_CW = X_WC.inverse();
  const Eigen::Matrix3f R = X_CW.linear().cast<float>();
  const Eigen::Vector3f t = X_CW.translation().cast<float>();
  const float fx = static_cast<float>(K.fx), fy = static_cast<float>(K.fy);
  const float cx = static_cast<float>(K.cx), cy = static_cast<float>(K.cy);
  const float fvs = static_cast<float>(vs), ftrunc = static_cast<float>(trunc), inv_trunc = 1.f / ftrunc;
  const float dmin = static_cast<float>(options_.depth_min_m), dmax = static_cast<float>(options_.depth_max_m);
  const float wmax = static_cast<float>(options_.max_weight), finv_scale = static_cast<float>(inv_scale);
  const Eigen::Vector3f step_x = R.col(0) * fvs, step_y = R.col(1) * fvs, step_z = R.col(2) * fvs;
  for (int b : m.visible) {
    Block& blk = m.blocks[b];
    const Eigen::Vector3f origin_W(static_cast<float>(blk.coord[0] * kB) * fvs, static_cast<float>(blk.coord[1] * kB) * fvs,
                                   static_cast<float>(blk.coord[2] * kB) * fvs);
    const Eigen::Vector3f origin_C = R * origin_W + t;
    for (int lz = 0; lz < kB; ++lz) {
      for (int ly = 0; ly < kB; ++ly) {
        Eigen::Vector3f p = origin_C + step_y * static_cast<float>(ly) + step_z * static_cast<float>(lz);
        Voxel* vox = &blk.v[kB * (ly + kB * lz)];
        for (int lx = 0; lx < kB; ++lx, p += step_x, ++vox) {
          const float z = p.z();
          if (z <= 1e-4f) continue;
          const float iz = 1.f / z;
          const int u = static_cast<int>(fx * p.x() * iz + cx + 0.5f);
          const int v = static_cast<int>(fy * p.y() * iz + cy + 0.5f);
          if (u < 0 || v < 0 || u >= W || v >= H) continue;
          const std::size_t pix = static_cast<std::size_t>(v) * W + u;
          const float d = static_cast<float>(depth.data[pix]) * finv_scale;
          if (d <= dmin || d > dmax) continue;
          const float sdf = d - z;
          if (sdf < -ftrunc) continue;  // behind the surface: unobserved
          const float tsdf = std::min(1.f, sdf * inv_trunc);
          const float w = vox->weight;
          vox->tsdf = (vox->tsdf * w + tsdf) / (w + 1.f);
          if (use_color && sdf < ftrunc) {
            const geometry::Rgb& c = color.data[pix];
            for (int k = 0; k < 3; ++k)
              vox->rgb[k] = static_cast<std::uint8_t>((vox->rgb[k] * w + c[k]) / (w + 1.f) + 0.5f);
          }
          vox->weight = std::min(w + 1.f, wmax);
        }
      }
    }
  }
  return valid;
}

PointCloud TsdfVolume::ExtractSurface(double min_weight) const {
  const Impl& m = *impl_;
  const double vs = options_.voxel_size_m;
  const float wmin = static_cast<float>(min_weight);
  // A true zero crossing changes by about voxel/truncation per voxel; a jump between opposite
  // truncated values is the back of a thin object or a carving artefact, not a surface.
  const float max_jump = static_cast<float>(std::min(1.0, 3.0 * vs / options_.truncation_m));
  PointCloud out;
  auto tsdf_at = [&](int ix, int iy, int iz, float* val) {
    const Voxel* q = m.VoxelAt(ix, iy, iz);
    if (!q || q->weight < wmin) return false;
    *val = q->tsdf;
    return true;
  };
  auto gradient = [&](int ix, int iy, int iz, Vec3* g) {
    float a, b;
    const int d[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    for (int k = 0; k < 3; ++k) {
      if (!tsdf_at(ix + d[k][0], iy + d[k][1], iz + d[k][2], &a) || !tsdf_at(ix - d[k][0], iy - d[k][1], iz - d[k][2], &b))
        return false;
      (*g)[k] = a - b;
    }
    return true;
  };
  for (const Block& blk : m.blocks) {
    for (int lz = 0; lz < kB; ++lz)
      for (int ly = 0; ly < kB; ++ly)
        for (int lx = 0; lx < kB; ++lx) {
          const Voxel& a = blk.v[lx + kB * (ly + kB * lz)];
          if (a.weight < wmin) continue;
          const int ix = blk.coord[0] * kB + lx, iy = blk.coord[1] * kB + ly, iz = blk.coord[2] * kB + lz;
          for (int axis = 0; axis < 3; ++axis) {
            const int jx = ix + (axis == 0), jy = iy + (axis == 1), jz = iz + (axis == 2);
            const Voxel* bq = (axis == 0 && lx + 1 < kB)   ? &blk.v[lx + 1 + kB * (ly + kB * lz)]
                              : (axis == 1 && ly + 1 < kB) ? &blk.v[lx + kB * (ly + 1 + kB * lz)]
                              : (axis == 2 && lz + 1 < kB) ? &blk.v[lx + kB * (ly + kB * (lz + 1))]
                                                           : m.VoxelAt(jx, jy, jz);
            if (!bq || bq->weight < wmin) continue;
            const float fa = a.tsdf, fb = bq->tsdf;
            if ((fa > 0) == (fb > 0) || fa == fb || std::abs(fa - fb) > max_jump) continue;
            const double s = fa / (fa - fb);
            Vec3 ga, gb;
            if (!gradient(ix, iy, iz, &ga) || !gradient(jx, jy, jz, &gb)) continue;
            Vec3 n = (1 - s) * ga + s * gb;
            const double len = n.norm();
            if (!(len > 1e-9)) continue;
            const Vec3 pa(ix * vs, iy * vs, iz * vs);
            Vec3 p = pa;
            p[axis] += s * vs;
            out.points.push_back(p);
            out.normals.push_back(n / len);
            if (m.has_color) {
              geometry::Rgb c;
              for (int k = 0; k < 3; ++k)
                c[k] = static_cast<std::uint8_t>(std::lround((1 - s) * a.rgb[k] + s * bq->rgb[k]));
              out.colors.push_back(c);
            }
          }
        }
  }
  return out;
}

bool TsdfVolume::Sample(const Vec3& p_W, double* sdf_m) const {
  const double vs = options_.voxel_size_m;
  const Vec3 g = p_W / vs;
  const int x0 = static_cast<int>(std::floor(g.x())), y0 = static_cast<int>(std::floor(g.y())),
            z0 = static_cast<int>(std::floor(g.z()));
  const double fx = g.x() - x0, fy = g.y() - y0, fz = g.z() - z0;
  double acc = 0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
    const Voxel* q = impl_->VoxelAt(x0 + dx, y0 + dy, z0 + dz);
    if (!q || q->weight <= 0) return false;
    acc += (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * (dz ? fz : 1 - fz) * q->tsdf;
  }
  *sdf_m = acc * options_.truncation_m;
  return true;
}

}  // namespace sweep::perception
