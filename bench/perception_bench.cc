// Perception: TSDF integration, extraction, filters and segmentation, with PCL's Euclidean
// clustering run on the same cloud in the same process as the anchor (docs/design.md#figures:
// Open3D CPU TSDF 26-42 ms/frame at 1 cm (Open3D is not installed here, so its figure is
// the published one); PCL Euclidean clustering 1.15 s on 196k points (measured here)).
//
// Inputs: the built-in synthetic scene rendered at 640x480 from 30 views (always), the real
// TUM fr1_rpy frames (44 x 640x480) and PCL's table_scene_mug_stereo_textured.pcd (a 307k-point
// tabletop frame) when ../shared/data is present. One core: nothing here starts threads.
//
// Usage: perception_bench [--quick] [OUT.json]
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "sweep/geometry/cloud_io.h"
#include "sweep/perception/config.h"
#include "sweep/perception/filters.h"
#include "sweep/perception/scan.h"
#include "sweep/perception/segmentation.h"
#include "sweep/perception/synth.h"
#include "sweep/perception/tsdf.h"
#include "sweep/planner/formats.h"

namespace {

namespace fs = std::filesystem;
using sweep::geometry::PointCloud;
using sweep::planner::Json;
namespace perc = sweep::perception;

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// CPU time of this thread: the figure that does not depend on what else the shared machine runs.
double CpuNow() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

struct TsdfRun {
  double ms_per_frame = 0, cpu_ms_per_frame = 0, extract_s = 0;
  std::size_t points = 0, blocks = 0;
};

TsdfRun Fuse(const perc::Scan& scan, double voxel, PointCloud* out) {
  perc::TsdfOptions o;
  o.voxel_size_m = voxel;
  o.truncation_m = 4 * voxel;
  perc::TsdfVolume vol(o);
  const double t0 = Now(), c0 = CpuNow();
  for (const perc::ScanFrame& f : scan.frames) vol.Integrate(f.depth, f.color, scan.intrinsics, scan.depth_scale, f.X_WC);
  const double t1 = Now(), c1 = CpuNow();
  PointCloud c = vol.ExtractSurface(1.0);
  TsdfRun r;
  r.extract_s = Now() - t1;
  r.ms_per_frame = 1e3 * (t1 - t0) / scan.frames.size();
  r.cpu_ms_per_frame = 1e3 * (c1 - c0) / scan.frames.size();
  r.points = c.size();
  r.blocks = vol.num_blocks();
  if (out) *out = std::move(c);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string out_json;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else out_json = argv[i];
  }
  Json result = Json::object();
  const std::string data = SWEEP_SHARED_DATA;
  std::printf("perception bench (one core; %s)\n", quick ? "quick" : "full");
  std::printf("%-44s %12s %12s %14s\n", "what", "ours", "anchor", "goal");

  // 1. TSDF integration, 640x480.
  const std::string synth_dir = (fs::temp_directory_path() / ("sweep_perception_bench_" + std::to_string(::getpid()))).string();
  perc::SynthOptions so;
  so.out_dir = synth_dir;
  so.width = 640;
  so.height = 480;
  so.views = quick ? 8 : 30;
  so.noise_sigma_m = 0.002;
  perc::SynthScene(so);
  const perc::Scan synth = perc::LoadRgbdScan(synth_dir);
  fs::remove_all(synth_dir);
  PointCloud fused_5mm;
  for (double voxel : {0.01, 0.005}) {
    const TsdfRun r = Fuse(synth, voxel, voxel == 0.005 ? &fused_5mm : nullptr);
    const std::string what = fmt::format("TSDF synth {} views, {} mm voxels", synth.frames.size(), voxel * 1e3);
    std::printf("%-44s %9.1f ms %9s    %14s  (cpu %.1f ms)\n", (what + " /frame").c_str(), r.ms_per_frame,
                voxel == 0.01 ? "26-42 ms" : "-", voxel == 0.01 ? "<= 30 ms" : "-", r.cpu_ms_per_frame);
    std::printf("%-44s %10.3f s %12s %14s  (%zu points, %zu blocks)\n", "  surface extraction", r.extract_s, "-", "-",
                r.points, r.blocks);
    result[fmt::format("tsdf_synth_{}mm", voxel * 1e3)] = {
        {"ms_per_frame", r.ms_per_frame}, {"cpu_ms_per_frame", r.cpu_ms_per_frame}, {"extract_s", r.extract_s}, {"points", r.points}, {"blocks", r.blocks},
        {"frames", synth.frames.size()}};
  }
  const std::string tum_dir = data + "/tum_fr1_rpy";
  if (fs::is_directory(tum_dir)) {
    const perc::Scan tum = perc::LoadTumScan(tum_dir);
    for (double voxel : {0.01, 0.005}) {
      const TsdfRun r = Fuse(tum, voxel, nullptr);
      const std::string what = fmt::format("TSDF TUM fr1_rpy {} frames, {} mm", tum.frames.size(), voxel * 1e3);
      std::printf("%-44s %9.1f ms %9s    %14s  (cpu %.1f ms)\n", (what + " /frame").c_str(), r.ms_per_frame,
                  voxel == 0.01 ? "26-42 ms" : "-", voxel == 0.01 ? "<= 30 ms" : "-", r.cpu_ms_per_frame);
      std::printf("%-44s %10.3f s %12s %14s  (%zu points)\n", "  surface extraction", r.extract_s, "-", "-", r.points);
      result[fmt::format("tsdf_tum_{}mm", voxel * 1e3)] = {
          {"ms_per_frame", r.ms_per_frame}, {"cpu_ms_per_frame", r.cpu_ms_per_frame}, {"extract_s", r.extract_s}, {"points", r.points}, {"frames", tum.frames.size()}};
    }
  } else {
    std::printf("(no TUM data at %s: real-frame TSDF skipped)\n", tum_dir.c_str());
  }

  // 2. Segmentation of a ~300k-point tabletop frame, and Euclidean clustering beside PCL's.
  PointCloud frame;
  std::string frame_name;
  const std::string mug = data + "/pcl_clouds/table_scene_mug_stereo_textured.pcd";
  if (fs::exists(mug)) {
    sweep::geometry::CloudLoadOptions lo;
    lo.drop_non_finite = true;
    frame = sweep::geometry::LoadCloud(mug, lo);
    frame_name = "table_scene_mug (PCL data)";
  } else {
    frame = fused_5mm;
    frame_name = "synth fused 5 mm";
  }
  perc::PerceptionConfig cfg;
  {
    // Raw frame (every point), then the pipeline's way: 1 cm down-sampling first.
    for (bool downsample : {false, true}) {
      const double c0 = CpuNow(), w0 = Now();
      PointCloud c = downsample ? perc::VoxelDownsample(frame, cfg.downsample_leaf_m) : frame;
      perc::EstimateNormals(c, cfg.normal_radius_m, sweep::geometry::Vec3::Zero());
      const double c1 = CpuNow();
      const perc::Segmentation seg = perc::SegmentScene(c, cfg);
      const double c2 = CpuNow(), w2 = Now();
      const std::string what = (downsample ? "down-sample+normals+segment " : "segment raw ") + frame_name;
      std::printf("%-44s %10.3f s %12s %14s  (cpu; wall %.3f s; %zu of %zu points, %zu planes, %zu segments; "
                  "down-sample+normals %.3f s)\n",
                  what.c_str(), downsample ? c2 - c0 : c2 - c1, "-", "<= 0.35 s", w2 - w0, c.size(), frame.size(),
                  seg.planes.size(), seg.segments.size(), c1 - c0);
      result[downsample ? "segment_frame_pipeline" : "segment_frame_raw"] = {
          {"cloud", frame_name}, {"points", c.size()}, {"cpu_s", downsample ? c2 - c0 : c2 - c1},
          {"normals_cpu_s", c1 - c0}, {"wall_s", w2 - w0}, {"segments", seg.segments.size()}};
    }
  }
  {
    std::vector<int> idx(frame.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
    int n_ours = 0, n_pcl = 0;
    const double tol = 0.02;
    const double t0 = CpuNow();
    const std::vector<int> ours = perc::EuclideanClusters(frame.points, idx, tol, 100, &n_ours);
    const double t1 = CpuNow();
    std::vector<int> pcl_labels;
    const bool have_pcl = perc::EuclideanClustersPcl(frame.points, tol, 100, &pcl_labels, &n_pcl);
    const double t2 = CpuNow();
    std::string pcl_s = have_pcl ? fmt::format("{:.3f} s", t2 - t1) : std::string("no PCL");
    std::printf("%-44s %10.3f s %12s %14s  (%zu points, %d / %d clusters)\n", "Euclidean clustering (cpu), same cloud, 2 cm",
                t1 - t0, pcl_s.c_str(), "faster", frame.size(), n_ours, n_pcl);
    result["euclidean_clusters"] = {{"points", frame.size()}, {"ours_s", t1 - t0}, {"clusters_ours", n_ours},
                                    {"pcl_s", have_pcl ? Json(t2 - t1) : Json()}, {"clusters_pcl", n_pcl}};
  }

  // 3. The 5 mm fused synthetic scene (about 1M points before down-sampling): filters + segmentation.
  {
    PointCloud c = fused_5mm;
    const std::size_t raw = c.size();
    const double t0 = CpuNow();
    perc::PerceptionConfig big = cfg;
    big.voxel_size_m = 0.005;
    big.downsample_leaf_m = 0.005;
    big.min_plane_inliers = 12000;
    big.min_cluster_size = 800;
    c = perc::Subset(c, perc::RadiusInliers(c, big.outlier_radius_m, big.outlier_min_neighbors));
    const double t1 = CpuNow();
    const perc::Segmentation seg = perc::SegmentScene(c, big);
    const double t2 = CpuNow();
    std::printf("%-44s %10.3f s %12s %14s  (cpu, outlier filter included; %zu of %zu points, %zu segments; "
                "outliers %.3f s, segmentation %.3f s)\n",
                "filter+segment fused synth scene, 5 mm", t2 - t0, "-", "<= 0.35 s", c.size(), raw,
                seg.segments.size(), t1 - t0, t2 - t1);
    result["segment_fused"] = {{"points", c.size()}, {"filter_and_segment_s", t2 - t0}, {"segment_s", t2 - t1},
                               {"outlier_s", t1 - t0},
                               {"segments", seg.segments.size()}};
  }
  const double rss = PeakRssMb();
  std::printf("%-44s %9.0f MB\n", "peak memory (whole run)", rss);
  result["peak_rss_mb"] = rss;
  if (!out_json.empty()) std::ofstream(out_json) << result.dump(2) << "\n";
  return 0;
}
