#include "sweep/geometry/cloud_io.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string_view>

#include "file_util.h"
#include "sweep/core/check.h"
#include "sweep/core/log.h"

namespace sweep::geometry {
namespace {

using detail::Extension;
using detail::Lower;

// Scalar types of PCD (TYPE I/U/F with SIZE) and PLY (char ... double).
enum class Scalar { kI8, kU8, kI16, kU16, kI32, kU32, kF32, kF64 };

int ScalarSize(Scalar s) {
  switch (s) {
    case Scalar::kI8: case Scalar::kU8: return 1;
    case Scalar::kI16: case Scalar::kU16: return 2;
    case Scalar::kI32: case Scalar::kU32: case Scalar::kF32: return 4;
    case Scalar::kF64: return 8;
  }
  return 0;
}

template <typename T>
T Load(const unsigned char* p, bool big_endian = false) {
  unsigned char b[sizeof(T)];
  if (big_endian) {
    std::reverse_copy(p, p + sizeof(T), b);
  } else {
    std::memcpy(b, p, sizeof(T));
  }
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

double ReadScalar(const unsigned char* p, Scalar s, bool big_endian = false) {
  switch (s) {
    case Scalar::kI8: return Load<std::int8_t>(p);
    case Scalar::kU8: return Load<std::uint8_t>(p);
    case Scalar::kI16: return Load<std::int16_t>(p, big_endian);
    case Scalar::kU16: return Load<std::uint16_t>(p, big_endian);
    case Scalar::kI32: return Load<std::int32_t>(p, big_endian);
    case Scalar::kU32: return Load<std::uint32_t>(p, big_endian);
    case Scalar::kF32: return Load<float>(p, big_endian);
    case Scalar::kF64: return Load<double>(p, big_endian);
  }
  return 0;
}

std::uint32_t ReadBits32(const unsigned char* p) { return Load<std::uint32_t>(p); }

Rgb UnpackRgb(std::uint32_t v) {
  return {static_cast<std::uint8_t>((v >> 16) & 0xff), static_cast<std::uint8_t>((v >> 8) & 0xff),
          static_cast<std::uint8_t>(v & 0xff)};
}

// Drops (or rejects) non-finite points and invalid normals; shared by both readers.
void Finish(const std::string& path, const CloudLoadOptions& options, PointCloud& cloud) {
  std::size_t bad = 0;
  for (const Vec3& p : cloud.points) bad += p.allFinite() ? 0 : 1;
  if (options.invalid_points) *options.invalid_points = bad;
  SWEEP_THROW_UNLESS(bad == 0 || bad < cloud.points.size(),
                     "point cloud '{}' has no valid point: all {} points have NaN/infinite coordinates", path,
                     cloud.points.size());
  if (bad > 0) {
    SWEEP_THROW_UNLESS(options.drop_non_finite,
                       "point cloud '{}' has {} of {} points with NaN/infinite coordinates",
                       path, bad, cloud.points.size());
    std::size_t k = 0;
    for (std::size_t i = 0; i < cloud.points.size(); ++i) {
      if (!cloud.points[i].allFinite()) continue;
      cloud.points[k] = cloud.points[i];
      if (!cloud.normals.empty()) cloud.normals[k] = cloud.normals[i];
      if (!cloud.colors.empty()) cloud.colors[k] = cloud.colors[i];
      ++k;
    }
    cloud.points.resize(k);
    if (!cloud.normals.empty()) cloud.normals.resize(k);
    if (!cloud.colors.empty()) cloud.colors.resize(k);
  }
  std::size_t bad_normals = 0;
  for (Vec3& n : cloud.normals) {
    const double len = n.norm();
    if (!std::isfinite(len) || len < 1e-12) {
      ++bad_normals;
    } else {
      n /= len;
    }
  }
  if (bad_normals > 0) {
    log::Warn("point cloud '{}': {} normals are zero or not finite; ignoring all normals", path,
              bad_normals);
    cloud.normals.clear();
  }
}

// ---------------------------------------------------------------- PCD

struct PcdField {
  std::string name;
  Scalar type = Scalar::kF32;
  int size = 4;
  int count = 1;
  int offset = 0;  // bytes within a point record
};

// LZF decompression (the format of liblzf by M. Lehmann, used by PCL's binary_compressed).
std::string LzfDecompress(const unsigned char* in, std::size_t in_len, std::size_t out_len,
                          const std::string& path) {
  std::string out(out_len, '\0');
  auto* op = reinterpret_cast<unsigned char*>(out.data());
  unsigned char* const out_begin = op;
  unsigned char* const out_end = op + out_len;
  const unsigned char* ip = in;
  const unsigned char* const in_end = in + in_len;
  auto corrupt = [&]() {
    SWEEP_THROW(Status::kInvalidArgument, "point cloud '{}': corrupt binary_compressed data", path);
  };
  while (ip < in_end) {
    unsigned ctrl = *ip++;
    if (ctrl < 32) {
      const std::size_t len = ctrl + 1;
      if (ip + len > in_end || op + len > out_end) corrupt();
      std::memcpy(op, ip, len);
      op += len;
      ip += len;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_end) corrupt();
        len += *ip++;
      }
      if (ip >= in_end) corrupt();
      const std::size_t back = ((ctrl & 0x1f) << 8) + 1 + *ip++;
      len += 2;
      if (back > static_cast<std::size_t>(op - out_begin) || op + len > out_end) corrupt();
      const unsigned char* ref = op - back;
      for (std::size_t k = 0; k < len; ++k) *op++ = *ref++;
    }
  }
  if (op != out_end) {
    SWEEP_THROW(Status::kInvalidArgument,
                "point cloud '{}': binary_compressed data decompresses to {} bytes, header says {}",
                path, op - out_begin, out_len);
  }
  return out;
}

PointCloud LoadPcd(const std::string& path, const CloudLoadOptions& options) {
  const std::string text = detail::ReadWholeFile(path, "point cloud file");
  std::size_t pos = 0;
  std::vector<PcdField> fields;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  long long width = -1, height = 1, points = -1;
  std::string data;
  while (pos < text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    std::string line = text.substr(pos, eol - pos);
    pos = eol + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    key = Lower(key);
    if (key == "version" || key == "viewpoint") continue;
    if (key == "fields") {
      std::string n;
      while (ls >> n) fields.push_back({n});
    } else if (key == "size") {
      int v;
      while (ls >> v) sizes.push_back(v);
    } else if (key == "type") {
      std::string v;
      while (ls >> v) types.push_back(static_cast<char>(std::toupper(v[0])));
    } else if (key == "count") {
      int v;
      while (ls >> v) counts.push_back(v);
    } else if (key == "width") {
      ls >> width;
    } else if (key == "height") {
      ls >> height;
    } else if (key == "points") {
      ls >> points;
    } else if (key == "data") {
      ls >> data;
      data = Lower(data);
      break;
    } else {
      SWEEP_THROW(Status::kInvalidArgument, "point cloud '{}': unknown PCD header line '{}'", path,
                  line);
    }
  }
  SWEEP_THROW_UNLESS(!data.empty(), "point cloud '{}': PCD header has no DATA line (truncated?)",
                     path);
  SWEEP_THROW_UNLESS(!fields.empty(), "point cloud '{}': PCD header has no FIELDS", path);
  if (counts.empty()) counts.assign(fields.size(), 1);
  SWEEP_THROW_UNLESS(sizes.size() == fields.size() && types.size() == fields.size() &&
                         counts.size() == fields.size(),
                     "point cloud '{}': PCD FIELDS ({}), SIZE ({}), TYPE ({}) and COUNT ({}) "
                     "differ in length",
                     path, fields.size(), sizes.size(), types.size(), counts.size());
  SWEEP_THROW_UNLESS(fields.size() <= 1024, "point cloud '{}': PCD has {} FIELDS (at most 1024 are read)", path,
                     fields.size());
  SWEEP_THROW_UNLESS(width >= -1 && width < (1LL << 31) && height >= 0 && height < (1LL << 31),
                     "point cloud '{}': bad PCD WIDTH {} / HEIGHT {}", path, width, height);
  if (points < 0) points = width * height;
  SWEEP_THROW_UNLESS(points >= 0 && points < (1LL << 31), "point cloud '{}': bad POINTS {}", path,
                     points);
  int record = 0;
  for (std::size_t f = 0; f < fields.size(); ++f) {
    PcdField& fd = fields[f];
    fd.size = sizes[f];
    fd.count = counts[f];
    fd.offset = record;
    const char t = types[f];
    const int s = sizes[f];
    if (t == 'F' && s == 4) fd.type = Scalar::kF32;
    else if (t == 'F' && s == 8) fd.type = Scalar::kF64;
    else if (t == 'U' && s == 1) fd.type = Scalar::kU8;
    else if (t == 'U' && s == 2) fd.type = Scalar::kU16;
    else if (t == 'U' && s == 4) fd.type = Scalar::kU32;
    else if (t == 'I' && s == 1) fd.type = Scalar::kI8;
    else if (t == 'I' && s == 2) fd.type = Scalar::kI16;
    else if (t == 'I' && s == 4) fd.type = Scalar::kI32;
    else
      SWEEP_THROW(Status::kInvalidArgument, "point cloud '{}': field '{}' has unsupported TYPE {} SIZE {}",
                  path, fd.name, t, s);
    SWEEP_THROW_UNLESS(fd.count >= 1 && fd.count <= 65536, "point cloud '{}': field '{}' has COUNT {} (1..65536)",
                       path, fd.name, fd.count);
    record += fd.size * fd.count;
  }
  auto find = [&](std::string_view name) -> int {
    for (std::size_t f = 0; f < fields.size(); ++f)
      if (fields[f].name == name) return static_cast<int>(f);
    return -1;
  };
  const int fx = find("x"), fy = find("y"), fz = find("z");
  SWEEP_THROW_UNLESS(fx >= 0 && fy >= 0 && fz >= 0, "point cloud '{}': PCD FIELDS lack x, y or z",
                     path);
  const int fnx = find("normal_x"), fny = find("normal_y"), fnz = find("normal_z");
  const bool has_normals = fnx >= 0 && fny >= 0 && fnz >= 0;
  int frgb = find("rgb");
  if (frgb < 0) frgb = find("rgba");
  if (frgb >= 0 && fields[frgb].size != 4) frgb = -1;

  const auto n = static_cast<std::size_t>(points);
  // The header's count is a claim: check it against the bytes that are there before sizing
  // anything from it (a 12-byte file must not allocate gigabytes).
  const std::size_t body_bytes = text.size() - std::min(pos, text.size());
  std::size_t per_point = 0;  // values per point (ascii)
  for (const PcdField& f : fields) per_point += static_cast<std::size_t>(f.count);
  if (data == "ascii") {
    SWEEP_THROW_UNLESS(n <= body_bytes / (2 * per_point) + 1,
                       "point cloud '{}' is truncated: POINTS {} of {} values each cannot fit in {} data bytes", path,
                       n, per_point, body_bytes);
  } else if (data == "binary") {
    SWEEP_THROW_UNLESS(body_bytes / static_cast<std::size_t>(record) >= n,
                       "point cloud '{}' is truncated: {} data bytes, {} points need {}", path, body_bytes, n,
                       n * static_cast<std::size_t>(record));
  } else if (data == "binary_compressed") {
    SWEEP_THROW_UNLESS(body_bytes >= 8, "point cloud '{}' is truncated (compressed header)", path);
    // LZF expands at most ~88x (a 3-byte back reference copies 264 bytes); the compressed size
    // is itself a claim, bounded by the bytes present.
    const std::size_t csize = std::min<std::size_t>(
        ReadBits32(reinterpret_cast<const unsigned char*>(text.data() + pos)), body_bytes - 8);
    SWEEP_THROW_UNLESS(n * static_cast<std::size_t>(record) <= 100 * csize + 1024,
                       "point cloud '{}': {} points of {} bytes cannot come from {} compressed bytes", path, n, record,
                       csize);
  } else {
    SWEEP_THROW(Status::kInvalidArgument, "point cloud '{}': unsupported PCD DATA '{}' (ascii, binary, binary_compressed)",
                path, data);
  }
  PointCloud cloud;
  cloud.points.resize(n);
  if (has_normals) cloud.normals.resize(n);
  if (frgb >= 0) cloud.colors.resize(n);

  if (data == "ascii") {
    std::istringstream body(text.substr(pos));
    std::vector<std::string> tok;
    std::string line;
    std::size_t i = 0;
    std::vector<int> first(fields.size());
    for (std::size_t f = 0, k = 0; f < fields.size(); ++f) {
      first[f] = static_cast<int>(k);
      k += fields[f].count;
    }
    auto num = [&](int f) -> double {
      const std::string& s = tok[first[f]];
      if (Lower(s) == "nan") return std::numeric_limits<double>::quiet_NaN();
      char* end = nullptr;
      const double v = std::strtod(s.c_str(), &end);
      SWEEP_THROW_UNLESS(end && *end == '\0', "point cloud '{}': point {} field '{}' is not a number: '{}'",
                         path, i, fields[f].name, s);
      return v;
    };
    while (i < n && std::getline(body, line)) {
      std::istringstream ls(line);
      tok.clear();
      std::string t;
      while (ls >> t) tok.push_back(t);
      if (tok.empty()) continue;
      SWEEP_THROW_UNLESS(tok.size() >= per_point,
                         "point cloud '{}': ascii point {} has {} values, expected {}", path, i,
                         tok.size(), per_point);
      cloud.points[i] = Vec3(num(fx), num(fy), num(fz));
      if (has_normals) cloud.normals[i] = Vec3(num(fnx), num(fny), num(fnz));
      if (frgb >= 0) {
        const std::string& s = tok[first[frgb]];
        std::uint32_t bits = 0;
        if (fields[frgb].type == Scalar::kF32) {
          const float v = std::strtof(s.c_str(), nullptr);
          std::memcpy(&bits, &v, 4);
        } else {
          bits = static_cast<std::uint32_t>(std::strtoull(s.c_str(), nullptr, 10));
        }
        cloud.colors[i] = UnpackRgb(bits);
      }
      ++i;
    }
    SWEEP_THROW_UNLESS(i == n, "point cloud '{}' is truncated: {} of {} ascii points", path, i, n);
  } else if (data == "binary" || data == "binary_compressed") {
    std::string raw;
    const unsigned char* base = nullptr;
    std::size_t field_major_stride = 0;  // 0: records (binary); else field-major (compressed)
    if (data == "binary") {
      base = reinterpret_cast<const unsigned char*>(text.data() + pos);
    } else {
      SWEEP_THROW_UNLESS(text.size() - pos >= 8, "point cloud '{}' is truncated (compressed header)",
                         path);
      const auto* h = reinterpret_cast<const unsigned char*>(text.data() + pos);
      const std::uint32_t csize = ReadBits32(h), usize = ReadBits32(h + 4);
      SWEEP_THROW_UNLESS(text.size() - pos - 8 >= csize,
                         "point cloud '{}' is truncated: {} compressed bytes announced, {} present",
                         path, csize, text.size() - pos - 8);
      SWEEP_THROW_UNLESS(usize == n * record,
                         "point cloud '{}': uncompressed size {} does not match {} points x {} bytes",
                         path, usize, n, record);
      raw = LzfDecompress(h + 8, csize, usize, path);
      base = reinterpret_cast<const unsigned char*>(raw.data());
      field_major_stride = 1;
    }
    // In binary_compressed, the data are field-major: all values of field 0, then field 1...
    auto at = [&](int f, std::size_t i) -> const unsigned char* {
      const PcdField& fd = fields[f];
      if (field_major_stride == 0) return base + i * record + fd.offset;
      return base + n * fd.offset + i * fd.size * fd.count;
    };
    for (std::size_t i = 0; i < n; ++i) {
      cloud.points[i] = Vec3(ReadScalar(at(fx, i), fields[fx].type), ReadScalar(at(fy, i), fields[fy].type),
                             ReadScalar(at(fz, i), fields[fz].type));
      if (has_normals)
        cloud.normals[i] = Vec3(ReadScalar(at(fnx, i), fields[fnx].type), ReadScalar(at(fny, i), fields[fny].type),
                                ReadScalar(at(fnz, i), fields[fnz].type));
      if (frgb >= 0) cloud.colors[i] = UnpackRgb(ReadBits32(at(frgb, i)));
    }
  } else {
    SWEEP_THROW(Status::kInvalidArgument, "point cloud '{}': unsupported PCD DATA '{}'", path, data);
  }
  Finish(path, options, cloud);
  return cloud;
}

// ---------------------------------------------------------------- PLY

struct PlyProperty {
  std::string name;
  Scalar type = Scalar::kF32;
  bool is_list = false;
};
struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> props;
};

Scalar PlyType(const std::string& t, const std::string& path) {
  if (t == "char" || t == "int8") return Scalar::kI8;
  if (t == "uchar" || t == "uint8") return Scalar::kU8;
  if (t == "short" || t == "int16") return Scalar::kI16;
  if (t == "ushort" || t == "uint16") return Scalar::kU16;
  if (t == "int" || t == "int32") return Scalar::kI32;
  if (t == "uint" || t == "uint32") return Scalar::kU32;
  if (t == "float" || t == "float32") return Scalar::kF32;
  if (t == "double" || t == "float64") return Scalar::kF64;
  SWEEP_THROW(Status::kInvalidArgument, "point cloud '{}': unknown PLY property type '{}'", path, t);
}

PointCloud LoadPly(const std::string& path, const CloudLoadOptions& options) {
  const std::string text = detail::ReadWholeFile(path, "point cloud file");
  std::size_t pos = 0;
  auto next_line = [&]() -> std::string {
    std::size_t eol = text.find('\n', pos);
    SWEEP_THROW_UNLESS(eol != std::string::npos, "point cloud '{}': PLY header has no end_header", path);
    std::string line = text.substr(pos, eol - pos);
    pos = eol + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return line;
  };
  SWEEP_THROW_UNLESS(next_line() == "ply", "point cloud '{}' is not a PLY file (no 'ply' magic)", path);
  std::string format;
  std::vector<PlyElement> elements;
  for (;;) {
    const std::string line = next_line();
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "end_header") break;
    if (key == "format") {
      ls >> format;
    } else if (key == "element") {
      PlyElement e;
      ls >> e.name >> e.count;
      SWEEP_THROW_UNLESS(e.count >= 0, "point cloud '{}': PLY element '{}' has count {}", path, e.name, e.count);
      elements.push_back(e);
    } else if (key == "property") {
      SWEEP_THROW_UNLESS(!elements.empty(), "point cloud '{}': PLY property before any element", path);
      std::string t;
      ls >> t;
      PlyProperty p;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.is_list = true;
      } else {
        p.type = PlyType(t, path);
        ls >> p.name;
      }
      elements.back().props.push_back(p);
    }
    // comment / obj_info lines are skipped.
  }
  SWEEP_THROW_UNLESS(format == "ascii" || format == "binary_little_endian" || format == "binary_big_endian",
                     "point cloud '{}': unsupported PLY format '{}' (ascii, binary_little_endian and "
                     "binary_big_endian are read)",
                     path, format);
  const bool binary = format != "ascii";
  const bool big_endian = format == "binary_big_endian";
  const unsigned char* bytes = reinterpret_cast<const unsigned char*>(text.data());
  std::istringstream body;
  if (!binary) body.str(text.substr(pos));
  PointCloud cloud;
  bool found = false;
  for (const PlyElement& e : elements) {
    const bool is_vertex = e.name == "vertex";
    if (!is_vertex) {
      if (found) break;  // nothing after the vertices is needed
      SWEEP_THROW_UNLESS(e.count == 0 || !binary || std::none_of(e.props.begin(), e.props.end(),
                                                                 [](const PlyProperty& p) { return p.is_list; }),
                         "point cloud '{}': PLY element '{}' with lists before 'vertex' is not supported",
                         path, e.name);
      if (binary) {
        std::size_t rec = 0;
        for (const PlyProperty& p : e.props) rec += static_cast<std::size_t>(ScalarSize(p.type));
        const std::size_t left = text.size() - std::min(pos, text.size());
        SWEEP_THROW_UNLESS(rec == 0 || static_cast<std::size_t>(e.count) <= left / rec,
                           "point cloud '{}' is truncated: PLY element '{}' claims {} entries of {} bytes, {} bytes left",
                           path, e.name, e.count, rec, left);
        pos += rec * static_cast<std::size_t>(e.count);
      } else if (!e.props.empty()) {
        SWEEP_THROW_UNLESS(static_cast<std::size_t>(e.count) <= text.size(),
                           "point cloud '{}' is truncated: PLY element '{}' claims {} lines", path, e.name, e.count);
        for (long long i = 0; i < e.count; ++i) {
          std::string skip;
          SWEEP_THROW_UNLESS(static_cast<bool>(std::getline(body, skip)),
                             "point cloud '{}' is truncated: PLY element '{}' {} of {} missing", path, e.name, i,
                             e.count);
        }
      }
      continue;
    }
    SWEEP_THROW_UNLESS(!found, "point cloud '{}': PLY file has more than one 'vertex' element", path);
    found = true;
    int ix = -1, iy = -1, iz = -1, inx = -1, iny = -1, inz = -1, ir = -1, ig = -1, ib = -1;
    int record = 0;
    std::vector<int> offsets;
    for (std::size_t k = 0; k < e.props.size(); ++k) {
      const PlyProperty& p = e.props[k];
      SWEEP_THROW_UNLESS(!p.is_list, "point cloud '{}': PLY vertex property '{}' is a list", path, p.name);
      offsets.push_back(record);
      record += ScalarSize(p.type);
      const int kk = static_cast<int>(k);
      if (p.name == "x") ix = kk;
      if (p.name == "y") iy = kk;
      if (p.name == "z") iz = kk;
      if (p.name == "nx" || p.name == "normal_x") inx = kk;
      if (p.name == "ny" || p.name == "normal_y") iny = kk;
      if (p.name == "nz" || p.name == "normal_z") inz = kk;
      if (p.name == "red" || p.name == "r") ir = kk;
      if (p.name == "green" || p.name == "g") ig = kk;
      if (p.name == "blue" || p.name == "b") ib = kk;
    }
    SWEEP_THROW_UNLESS(ix >= 0 && iy >= 0 && iz >= 0, "point cloud '{}': PLY vertex lacks x, y or z", path);
    const bool has_n = inx >= 0 && iny >= 0 && inz >= 0;
    const bool has_c = ir >= 0 && ig >= 0 && ib >= 0;
    const auto n = static_cast<std::size_t>(e.count);
    {
      const std::size_t left = text.size() - std::min(pos, text.size());
      const std::size_t min_bytes = binary ? static_cast<std::size_t>(record) : 2 * e.props.size();
      SWEEP_THROW_UNLESS(min_bytes == 0 || n <= left / min_bytes + (binary ? 0 : 1),
                         "point cloud '{}' is truncated: {} vertices cannot fit in {} data bytes", path, n, left);
    }
    cloud.points.resize(n);
    if (has_n) cloud.normals.resize(n);
    if (has_c) cloud.colors.resize(n);
    auto color = [&](double v, int k) {
      const bool is_float = e.props[k].type == Scalar::kF32 || e.props[k].type == Scalar::kF64;
      const double c = is_float ? v * 255.0 : v;
      if (!(c > 0)) return std::uint8_t{0};  // also NaN
      return static_cast<std::uint8_t>(c >= 255 ? 255L : std::lround(c));
    };
    std::vector<double> vals(e.props.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (binary) {
        SWEEP_THROW_UNLESS(pos + record <= text.size(),
                           "point cloud '{}' is truncated: vertex {} of {} missing", path, i, n);
        for (std::size_t k = 0; k < e.props.size(); ++k) vals[k] = ReadScalar(bytes + pos + offsets[k], e.props[k].type, big_endian);
        pos += record;
      } else {
        std::string line;
        do {
          SWEEP_THROW_UNLESS(static_cast<bool>(std::getline(body, line)),
                             "point cloud '{}' is truncated: vertex {} of {} missing", path, i, n);
        } while (line.find_first_not_of(" \t\r") == std::string::npos);
        std::istringstream ls(line);
        for (std::size_t k = 0; k < e.props.size(); ++k) {
          std::string t;
          SWEEP_THROW_UNLESS(static_cast<bool>(ls >> t), "point cloud '{}': vertex {} has too few values", path, i);
          if (Lower(t) == "nan") {
            vals[k] = std::numeric_limits<double>::quiet_NaN();
            continue;
          }
          char* end = nullptr;
          vals[k] = std::strtod(t.c_str(), &end);
          SWEEP_THROW_UNLESS(end && *end == '\0', "point cloud '{}': vertex {} property '{}' is not a number: '{}'",
                             path, i, e.props[k].name, t);
        }
      }
      cloud.points[i] = Vec3(vals[ix], vals[iy], vals[iz]);
      if (has_n) cloud.normals[i] = Vec3(vals[inx], vals[iny], vals[inz]);
      if (has_c) cloud.colors[i] = {color(vals[ir], ir), color(vals[ig], ig), color(vals[ib], ib)};
    }
  }
  SWEEP_THROW_UNLESS(found, "point cloud '{}': PLY file has no 'vertex' element", path);
  Finish(path, options, cloud);
  return cloud;
}

}  // namespace

PointCloud LoadCloud(const std::string& path, const CloudLoadOptions& options) {
  const std::string ext = Extension(path);
  if (ext == "pcd") return LoadPcd(path, options);
  if (ext == "ply") return LoadPly(path, options);
  SWEEP_THROW(Status::kInvalidArgument, "point cloud '{}': unknown extension '.{}' (expected .pcd or .ply)",
              path, ext);
}

void SaveCloudPly(const std::string& path, const PointCloud& cloud) {
  const std::size_t n = cloud.points.size();
  SWEEP_THROW_UNLESS(cloud.normals.empty() || cloud.normals.size() == n,
                     "SaveCloudPly('{}'): {} normals for {} points", path, cloud.normals.size(), n);
  SWEEP_THROW_UNLESS(cloud.colors.empty() || cloud.colors.size() == n,
                     "SaveCloudPly('{}'): {} colors for {} points", path, cloud.colors.size(), n);
  const bool has_n = !cloud.normals.empty(), has_c = !cloud.colors.empty();
  std::string header = fmt::format("ply\nformat binary_little_endian 1.0\ncomment sweep\nelement vertex {}\n"
                                   "property float x\nproperty float y\nproperty float z\n",
                                   n);
  if (has_n) header += "property float nx\nproperty float ny\nproperty float nz\n";
  if (has_c) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  header += "end_header\n";
  const std::size_t record = 12 + (has_n ? 12 : 0) + (has_c ? 3 : 0);
  std::string buf(n * record, '\0');
  char* p = buf.data();
  for (std::size_t i = 0; i < n; ++i) {
    const float xyz[3] = {static_cast<float>(cloud.points[i].x()), static_cast<float>(cloud.points[i].y()),
                          static_cast<float>(cloud.points[i].z())};
    std::memcpy(p, xyz, 12);
    p += 12;
    if (has_n) {
      const float nn[3] = {static_cast<float>(cloud.normals[i].x()), static_cast<float>(cloud.normals[i].y()),
                           static_cast<float>(cloud.normals[i].z())};
      std::memcpy(p, nn, 12);
      p += 12;
    }
    if (has_c) {
      std::memcpy(p, cloud.colors[i].data(), 3);
      p += 3;
    }
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  SWEEP_THROW_UNLESS(out.good(), "cannot write point cloud file '{}'", path);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
  SWEEP_THROW_UNLESS(out.good(), "failed writing point cloud file '{}'", path);
}

}  // namespace sweep::geometry
