// PCL's Euclidean clustering as the side-by-side reference for bench/ (the only file of the
// project that includes PCL headers: they are slow to compile).
#include "sweep/perception/segmentation.h"

#ifdef SWEEP_HAVE_PCL
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#endif

namespace sweep::perception {

bool EuclideanClustersPcl(const std::vector<geometry::Vec3>& points, double tolerance_m, int min_size,
                          std::vector<int>* labels, int* num_clusters) {
#ifdef SWEEP_HAVE_PCL
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->points.reserve(points.size());
  for (const auto& p : points)
    cloud->points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  cloud->width = static_cast<std::uint32_t>(cloud->points.size());
  cloud->height = 1;
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  tree->setInputCloud(cloud);
  std::vector<pcl::PointIndices> clusters;
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(tolerance_m);
  ec.setMinClusterSize(min_size);
  ec.setMaxClusterSize(static_cast<int>(points.size()) + 1);
  ec.setSearchMethod(tree);
  ec.setInputCloud(cloud);
  ec.extract(clusters);
  labels->assign(points.size(), -1);
  for (std::size_t c = 0; c < clusters.size(); ++c)
    for (int i : clusters[c].indices) (*labels)[i] = static_cast<int>(c);
  *num_clusters = static_cast<int>(clusters.size());
  return true;
#else
  (void)points; (void)tolerance_m; (void)min_size; (void)labels; (void)num_clusters;
  return false;
#endif
}

}  // namespace sweep::perception
