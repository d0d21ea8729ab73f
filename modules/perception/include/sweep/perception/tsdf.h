#pragma once
// A block-sparse (voxel-hashed) truncated signed distance volume.
//
// Projective TSDF integration after Curless & Levoy, "A Volumetric Method for Building Complex
// Models from Range Images", SIGGRAPH 1996 (the paper's ref. [26]); storage in 8^3 voxel blocks
// in a hash map after Niessner et al., "Real-time 3D Reconstruction at Scale using Voxel
// Hashing", SIGGRAPH Asia 2013.

#include <cstdint>
#include <memory>

#include "sweep/geometry/image.h"
#include "sweep/geometry/types.h"
#include "sweep/perception/scan.h"

namespace sweep::perception {

struct TsdfOptions {
  double voxel_size_m = 0.01;
  double truncation_m = 0.04;
  double depth_min_m = 0.2;
  double depth_max_m = 3.0;
  double max_weight = 64.0;
  /// Memory bound: at most this many 8^3 blocks (6 KiB each; 100000 = 600 MiB). A scan that
  /// needs more (a voxel far too small for the scene) is refused with the figures named.
  std::size_t max_blocks = 100000;
};

class TsdfVolume {
 public:
  /// Throws sweep::Error when the options are not positive or truncation < voxel size.
  explicit TsdfVolume(const TsdfOptions& options);
  ~TsdfVolume();
  TsdfVolume(TsdfVolume&&) noexcept;
  TsdfVolume& operator=(TsdfVolume&&) noexcept;

  /// Fuses one depth image (units: 1/depth_scale m, 0 = none) taken with camera-to-world pose
  /// X_WC. `color` is optional (width 0: none) and must match the depth size. Returns the number
  /// of valid depth pixels used.
  int Integrate(const geometry::DepthImage& depth, const geometry::ColorImage& color,
                const CameraIntrinsics& K, double depth_scale, const geometry::Iso3& X_WC);

  /// The zero-level surface: one point per sign change of the TSDF along the x, y and z voxel
  /// edges (linear interpolation), the normal from the TSDF gradient (central differences,
  /// pointing to free space, i.e. towards the cameras) and the weight-averaged colour (empty
  /// when no frame had colour). Only voxels with weight >= min_weight take part.
  geometry::PointCloud ExtractSurface(double min_weight = 1.0) const;

  /// Signed distance (m) at a world point by trilinear interpolation; false when unobserved.
  bool Sample(const geometry::Vec3& p_W, double* sdf_m) const;

  std::size_t num_blocks() const;
  const TsdfOptions& options() const { return options_; }

 private:
  struct Impl;
  TsdfOptions options_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sweep::perception
