#pragma once
// Point cloud filters: voxel down-sampling, radius outlier removal, normal estimation.

#include <vector>

#include "sweep/geometry/types.h"

namespace sweep::perception {

/// Replaces the points of each occupied cubic cell of edge `leaf_m` (cells centred on integer
/// multiples of leaf_m) by their centroid (normals averaged and re-normalised, colours averaged). Output
/// order: cells in the order of their first point. Any extent works (64-bit cell keys with
/// 21 bits per axis; throws sweep::Error when the extent / leaf exceeds 2^21 cells per axis
/// instead of silently returning the input like PCL's VoxelGrid).
geometry::PointCloud VoxelDownsample(const geometry::PointCloud& cloud, double leaf_m);

/// Indices of the points that have at least `min_neighbors` other points within `radius_m`
/// (a uniform grid of cell edge radius_m, exact distance test). Order preserved.
std::vector<int> RadiusInliers(const geometry::PointCloud& cloud, double radius_m, int min_neighbors);

/// The sub-cloud at `indices`.
geometry::PointCloud Subset(const geometry::PointCloud& cloud, const std::vector<int>& indices);

/// Normals by PCA of the neighbours within `radius_m` (smallest eigenvector of the covariance),
/// oriented towards `viewpoint_W`. Points with fewer than 3 neighbours get the direction to
/// the viewpoint. Overwrites cloud.normals.
void EstimateNormals(geometry::PointCloud& cloud, double radius_m, const geometry::Vec3& viewpoint_W);

/// Area of the surface sampled by `points` (with unit `normals`): the occupied cells of a grid of
/// edge `cell_m`, each counted as cell_m^2 / |n|_1 (a plane with unit normal n cuts
/// |n|_1 / cell_m^2 cells of a cubic grid per unit area on average).
double SurfaceAreaEstimate(const std::vector<geometry::Vec3>& points,
                           const std::vector<geometry::Vec3>& normals, double cell_m);

}  // namespace sweep::perception
