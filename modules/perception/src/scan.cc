#include "sweep/perception/scan.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "sweep/core/check.h"

namespace sweep::perception {
namespace fs = std::filesystem;
using geometry::Iso3;
using geometry::Quat;
using geometry::Vec3;

namespace {

std::vector<std::string> ReadLines(const std::string& path) {
  std::ifstream in(path);
  SWEEP_THROW_UNLESS(in.good(), "cannot open '{}'", path);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

bool IsBlankOrComment(const std::string& line) {
  const auto p = line.find_first_not_of(" \t");
  return p == std::string::npos || line[p] == '#';
}

std::vector<std::string> Split(const std::string& line) {
  std::istringstream ls(line);
  std::vector<std::string> t;
  std::string s;
  while (ls >> s) t.push_back(s);
  return t;
}

double ParseNumber(const std::string& s, const std::string& where) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  SWEEP_THROW_UNLESS(end != s.c_str() && *end == '\0', "{}: '{}' is not a number", where, s);
  return v;
}

int CountValid(const geometry::DepthImage& d) {
  return static_cast<int>(std::count_if(d.data.begin(), d.data.end(), [](std::uint16_t v) { return v > 0; }));
}

void ValidateIntrinsics(const CameraIntrinsics& K, const std::string& where) {
  SWEEP_THROW_UNLESS(K.width > 0 && K.height > 0, "{}: image size must be > 0, got {}x{}", where, K.width,
                     K.height);
  SWEEP_THROW_UNLESS(std::isfinite(K.fx) && K.fx > 0, "{}: fx must be > 0, got {}", where, K.fx);
  SWEEP_THROW_UNLESS(std::isfinite(K.fy) && K.fy > 0, "{}: fy must be > 0, got {}", where, K.fy);
  SWEEP_THROW_UNLESS(std::isfinite(K.cx) && K.cx > 0 && K.cx < K.width, "{}: cx must be in (0, width={}), got {}",
                     where, K.width, K.cx);
  SWEEP_THROW_UNLESS(std::isfinite(K.cy) && K.cy > 0 && K.cy < K.height,
                     "{}: cy must be in (0, height={}), got {}", where, K.height, K.cy);
}

// Loads the images of every frame, checking size, bit depth and that depth has valid pixels.
void LoadImages(Scan& scan) {
  const geometry::ImageExpect expect{scan.intrinsics.width, scan.intrinsics.height};
  for (ScanFrame& f : scan.frames) {
    f.depth = geometry::LoadDepthPng(f.depth_path, expect);
    SWEEP_THROW_UNLESS(CountValid(f.depth) > 0, "depth image '{}' has no valid depth (all pixels 0)", f.depth_path);
    if (!f.color_path.empty()) f.color = geometry::LoadColorPng(f.color_path, expect);
  }
}

}  // namespace

Iso3 PoseFromTxyzQxyzw(const double v[7], const std::string& where) {
  for (int k = 0; k < 7; ++k)
    SWEEP_THROW_UNLESS(std::isfinite(v[k]), "{}: pose value {} is not finite ({})", where, k, v[k]);
  Quat q(v[6], v[3], v[4], v[5]);
  const double n = q.norm();
  SWEEP_THROW_UNLESS(std::abs(n - 1.0) <= kQuaternionNormTolerance,
                     "{}: quaternion (qx qy qz qw) = ({} {} {} {}) has norm {:.6f}, not 1 (tolerance {})", where,
                     v[3], v[4], v[5], v[6], n, kQuaternionNormTolerance);
  q.normalize();
  Iso3 X = Iso3::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() = Vec3(v[0], v[1], v[2]);
  return X;
}

Scan LoadTumScan(const std::string& dir, double depth_scale) {
  SWEEP_THROW_UNLESS(std::isfinite(depth_scale) && depth_scale > 0, "--depth-scale must be > 0, got {}", depth_scale);
  SWEEP_THROW_UNLESS(fs::is_directory(dir), "TUM scan directory '{}' does not exist", dir);
  Scan scan;
  scan.depth_scale = depth_scale;

  // Intrinsics.
  const std::string kpath = (fs::path(dir) / "camera_intrinsics.txt").string();
  SWEEP_THROW_UNLESS(fs::exists(kpath),
                     "'{}' is missing (lines 'fx V', 'fy V', 'cx V', 'cy V'; TUM freiburg1: fx 517.3 fy 516.5 "
                     "cx 318.6 cy 255.3)",
                     kpath);
  std::map<std::string, double> kv;
  {
    const auto lines = ReadLines(kpath);
    for (std::size_t i = 0; i < lines.size(); ++i) {
      if (IsBlankOrComment(lines[i])) continue;
      const auto t = Split(lines[i]);
      const std::string where = fmt::format("{}:{}", kpath, i + 1);
      SWEEP_THROW_UNLESS(t.size() == 2, "{}: expected 'NAME VALUE', got '{}'", where, lines[i]);
      kv[t[0]] = ParseNumber(t[1], where);
    }
    for (const char* k : {"fx", "fy", "cx", "cy"})
      SWEEP_THROW_UNLESS(kv.count(k), "'{}': field '{}' is missing", kpath, k);
  }

  // Associations: the first associations*.txt (name order) whose files all exist.
  std::vector<std::string> candidates;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("associations", 0) == 0 && e.path().extension() == ".txt") candidates.push_back(e.path().string());
  }
  std::sort(candidates.begin(), candidates.end());
  SWEEP_THROW_UNLESS(!candidates.empty(), "TUM scan directory '{}' has no associations*.txt", dir);
  std::string assoc_path, first_missing;
  std::vector<std::pair<double, std::pair<std::string, std::string>>> rows;  // depth stamp, (depth, rgb)
  for (const std::string& cand : candidates) {
    const auto lines = ReadLines(cand);
    std::vector<std::pair<double, std::pair<std::string, std::string>>> r;
    std::string missing;
    for (std::size_t i = 0; i < lines.size() && missing.empty(); ++i) {
      if (IsBlankOrComment(lines[i])) continue;
      const auto t = Split(lines[i]);
      const std::string where = fmt::format("{}:{}", cand, i + 1);
      SWEEP_THROW_UNLESS(t.size() >= 4, "{}: expected 'ts_rgb rgb/x.png ts_depth depth/x.png', got '{}'", where,
                         lines[i]);
      const double ts = ParseNumber(t[2], where);
      const std::string depth = (fs::path(dir) / t[3]).string(), rgb = (fs::path(dir) / t[1]).string();
      if (!fs::exists(depth)) missing = depth;
      else if (!fs::exists(rgb)) missing = rgb;
      r.push_back({ts, {depth, rgb}});
    }
    if (missing.empty() && !r.empty()) {
      assoc_path = cand;
      rows = std::move(r);
      break;
    }
    if (first_missing.empty()) first_missing = missing.empty() ? cand + " is empty" : missing + " (listed in " + cand + ")";
  }
  SWEEP_THROW_UNLESS(!assoc_path.empty(), "TUM scan '{}': no associations file with all its images present: {}", dir,
                     first_missing);

  // Ground truth, sorted by time.
  const std::string gpath = (fs::path(dir) / "groundtruth.txt").string();
  SWEEP_THROW_UNLESS(fs::exists(gpath), "'{}' is missing", gpath);
  std::vector<std::pair<double, Iso3>> gt;
  {
    const auto lines = ReadLines(gpath);
    for (std::size_t i = 0; i < lines.size(); ++i) {
      if (IsBlankOrComment(lines[i])) continue;
      const auto t = Split(lines[i]);
      const std::string where = fmt::format("{}:{}", gpath, i + 1);
      SWEEP_THROW_UNLESS(t.size() == 8, "{}: expected 'timestamp tx ty tz qx qy qz qw', got {} values", where,
                         t.size());
      double v[7];
      for (int k = 0; k < 7; ++k) v[k] = ParseNumber(t[k + 1], where);
      gt.push_back({ParseNumber(t[0], where), PoseFromTxyzQxyzw(v, where)});
    }
    SWEEP_THROW_UNLESS(!gt.empty(), "'{}' has no poses", gpath);
    std::stable_sort(gt.begin(), gt.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  }
  constexpr double kMaxGapS = 0.1;  // do not interpolate across tracking dropouts
  for (const auto& row : rows) {
    const double ts = row.first;
    auto it = std::lower_bound(gt.begin(), gt.end(), ts, [](const auto& a, double t) { return a.first < t; });
    Iso3 X_WC;
    if (it == gt.begin() || it == gt.end()) {
      const auto& e = it == gt.end() ? gt.back() : gt.front();
      SWEEP_THROW_UNLESS(std::abs(e.first - ts) <= 0.02,
                         "'{}': depth stamp {:.6f} ({}) is outside the ground truth [{:.6f}, {:.6f}]", gpath, ts,
                         row.second.first, gt.front().first, gt.back().first);
      X_WC = e.second;
    } else {
      const auto& b = *it;
      const auto& a = *(it - 1);
      SWEEP_THROW_UNLESS(b.first - a.first <= kMaxGapS,
                         "'{}': no ground truth within {} s around depth stamp {:.6f} ({})", gpath, kMaxGapS, ts,
                         row.second.first);
      const double s = b.first > a.first ? (ts - a.first) / (b.first - a.first) : 0.0;
      const Quat qa(a.second.linear()), qb(b.second.linear());
      X_WC = Iso3::Identity();
      X_WC.linear() = qa.slerp(s, qb).toRotationMatrix();
      X_WC.translation() = (1 - s) * a.second.translation() + s * b.second.translation();
    }
    ScanFrame f;
    f.depth_path = row.second.first;
    f.color_path = row.second.second;
    f.stamp = ts;
    f.X_WC = X_WC;
    scan.frames.push_back(std::move(f));
  }

  // Image size from the first depth image; then every image is checked against it.
  const geometry::DepthImage first = geometry::LoadDepthPng(scan.frames.front().depth_path);
  scan.intrinsics = {first.width, first.height, kv["fx"], kv["fy"], kv["cx"], kv["cy"]};
  ValidateIntrinsics(scan.intrinsics, kpath);
  LoadImages(scan);
  return scan;
}

Scan LoadRgbdScan(const std::string& dir) {
  SWEEP_THROW_UNLESS(fs::is_directory(dir), "RGB-D scan directory '{}' does not exist", dir);
  Scan scan;
  const std::string kpath = (fs::path(dir) / "intrinsics.json").string();
  SWEEP_THROW_UNLESS(fs::exists(kpath), "'{}' is missing", kpath);
  nlohmann::json j;
  {
    std::ifstream in(kpath);
    try {
      j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      SWEEP_THROW(Status::kInvalidArgument, "'{}' is not valid JSON: {}", kpath, e.what());
    }
  }
  SWEEP_THROW_UNLESS(j.is_object(), "'{}' must hold a JSON object", kpath);
  auto num = [&](const char* key) -> double {
    SWEEP_THROW_UNLESS(j.contains(key) && j[key].is_number(), "'{}': field '{}' is missing or not a number", kpath,
                       key);
    return j[key].get<double>();
  };
  const double w = num("width"), h = num("height");
  SWEEP_THROW_UNLESS(w == std::floor(w) && h == std::floor(h) && w > 0 && h > 0 && w < 1e5 && h < 1e5,
                     "'{}': width and height must be positive integers, got {} x {}", kpath, w, h);
  scan.intrinsics = {static_cast<int>(w), static_cast<int>(h), num("fx"), num("fy"), num("cx"), num("cy")};
  scan.depth_scale = num("depth_scale");
  SWEEP_THROW_UNLESS(std::isfinite(scan.depth_scale) && scan.depth_scale > 0, "'{}': depth_scale must be > 0, got {}",
                     kpath, scan.depth_scale);
  ValidateIntrinsics(scan.intrinsics, kpath);

  const std::string fpath = (fs::path(dir) / "frames.txt").string();
  SWEEP_THROW_UNLESS(fs::exists(fpath), "'{}' is missing", fpath);
  const auto lines = ReadLines(fpath);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (IsBlankOrComment(lines[i])) continue;
    const auto t = Split(lines[i]);
    const std::string where = fmt::format("{}:{}", fpath, i + 1);
    SWEEP_THROW_UNLESS(t.size() == 9, "{}: expected 'DEPTH_PNG COLOR_PNG_OR_- tx ty tz qx qy qz qw', got {} values",
                       where, t.size());
    double v[7];
    for (int k = 0; k < 7; ++k) v[k] = ParseNumber(t[k + 2], where);
    // Image names stay inside the scan directory: relative, no '..' (an uploaded scan must not
    // make sweepd read files of its host, issue 13).
    for (int k = 0; k < 2; ++k) {
      if (k == 1 && t[1] == "-") continue;
      const fs::path name(t[static_cast<std::size_t>(k)]);
      bool up = false;
      for (const auto& part : name) up |= part == "..";
      SWEEP_THROW_UNLESS(name.is_relative() && !up && !name.empty(),
                         "{}: image path '{}' must be relative to the scan directory, without '..'", where,
                         name.string());
    }
    ScanFrame f;
    f.depth_path = (fs::path(dir) / t[0]).string();
    SWEEP_THROW_UNLESS(fs::exists(f.depth_path), "{}: depth image '{}' does not exist", where, f.depth_path);
    if (t[1] != "-") {
      f.color_path = (fs::path(dir) / t[1]).string();
      SWEEP_THROW_UNLESS(fs::exists(f.color_path), "{}: colour image '{}' does not exist", where, f.color_path);
    }
    f.stamp = static_cast<double>(scan.frames.size());
    f.X_WC = PoseFromTxyzQxyzw(v, where);
    scan.frames.push_back(std::move(f));
  }
  SWEEP_THROW_UNLESS(!scan.frames.empty(), "'{}' lists no frames", fpath);
  LoadImages(scan);
  return scan;
}

}  // namespace sweep::perception
