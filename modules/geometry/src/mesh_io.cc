#include "sweep/geometry/mesh_io.h"

#include "sweep/geometry/cloud_io.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <unordered_map>

#include "file_util.h"
#include "sweep/core/check.h"

namespace sweep::geometry {
namespace {

using detail::Extension;
using detail::Lower;

void CheckFinite(const Vec3& v, const std::string& path, const std::string& where) {
  SWEEP_THROW_UNLESS(v.allFinite(), "{}: non-finite coordinate at {}", path, where);
}

// Adds polygon `idx` (already 0-based, validated) as a triangle fan.
void AddPolygon(TriangleMesh& m, const std::vector<int>& idx) {
  for (std::size_t k = 1; k + 1 < idx.size(); ++k) m.faces.push_back({idx[0], idx[k], idx[k + 1]});
}

// ---------------------------------------------------------------- OBJ
TriangleMesh LoadObj(const std::string& path) {
  std::ifstream in(path);
  SWEEP_THROW_UNLESS(in.good(), "cannot open file '{}'", path);
  TriangleMesh m;
  std::string line;
  int line_no = 0;
  std::vector<int> idx;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::string tag;
    if (!(ls >> tag)) continue;
    if (tag == "v") {
      Vec3 v;
      SWEEP_THROW_UNLESS(static_cast<bool>(ls >> v.x() >> v.y() >> v.z()),
                         "{}:{}: vertex needs 3 numbers", path, line_no);
      CheckFinite(v, path, fmt::format("line {}", line_no));
      m.vertices.push_back(v);
    } else if (tag == "f") {
      idx.clear();
      std::string tok;
      while (ls >> tok) {
        const auto slash = tok.find('/');
        const std::string head = tok.substr(0, slash);
        char* end = nullptr;
        const long i = std::strtol(head.c_str(), &end, 10);
        SWEEP_THROW_UNLESS(end != head.c_str() && *end == '\0', "{}:{}: bad face index '{}'", path,
                           line_no, tok);
        const long n = static_cast<long>(m.vertices.size());
        const long zero_based = i > 0 ? i - 1 : n + i;
        SWEEP_THROW_UNLESS(i != 0 && zero_based >= 0 && zero_based < n,
                           "{}:{}: face index {} out of range (1..{} vertices so far)", path, line_no, i, n);
        idx.push_back(static_cast<int>(zero_based));
      }
      SWEEP_THROW_UNLESS(idx.size() >= 3, "{}:{}: face with {} vertices (need >= 3)", path, line_no,
                         idx.size());
      AddPolygon(m, idx);
    }
  }
  return m;
}

// ---------------------------------------------------------------- STL
TriangleMesh LoadStl(const std::string& path) {
  const std::string data = detail::ReadWholeFile(path, "file");
  TriangleMesh m;
  std::vector<Vec3> corners;
  bool binary = false;
  if (data.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    if (84 + 50ull * n == data.size()) binary = true;
  }
  if (binary) {
    std::uint32_t n = 0;
    std::memcpy(&n, data.data() + 80, 4);
    for (std::uint32_t t = 0; t < n; ++t) {
      const char* rec = data.data() + 84 + 50ull * t;
      for (int k = 0; k < 3; ++k) {
        float xyz[3];
        std::memcpy(xyz, rec + 12 + 12 * k, 12);
        Vec3 v(xyz[0], xyz[1], xyz[2]);
        CheckFinite(v, path, fmt::format("facet {}", t));
        corners.push_back(v);
      }
    }
  } else {
    std::istringstream in(data);
    std::string line;
    int line_no = 0;
    bool solid = false;
    while (std::getline(in, line)) {
      ++line_no;
      std::istringstream ls(line);
      std::string tag;
      if (!(ls >> tag)) continue;
      tag = Lower(tag);
      if (tag == "solid") solid = true;
      if (tag == "vertex") {
        Vec3 v;
        SWEEP_THROW_UNLESS(static_cast<bool>(ls >> v.x() >> v.y() >> v.z()),
                           "{}:{}: vertex needs 3 numbers", path, line_no);
        CheckFinite(v, path, fmt::format("line {}", line_no));
        corners.push_back(v);
      }
    }
    SWEEP_THROW_UNLESS(solid, "{}: neither binary STL (size {} does not match 84 + 50 n) nor ascii "
                              "STL ('solid' missing): truncated or not an STL file", path, data.size());
    SWEEP_THROW_UNLESS(corners.size() % 3 == 0, "{}: {} facet vertices is not a multiple of 3 "
                                                "(truncated facet)", path, corners.size());
  }
  // Weld bit-identical corners (STL stores every facet's corners separately).
  struct Key {
    double x, y, z;
    bool operator<(const Key& o) const { return std::tie(x, y, z) < std::tie(o.x, o.y, o.z); }
  };
  std::map<Key, int> index;
  std::vector<int> ids(corners.size());
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const Key k{corners[i].x(), corners[i].y(), corners[i].z()};
    auto [it, fresh] = index.emplace(k, static_cast<int>(m.vertices.size()));
    if (fresh) m.vertices.push_back(corners[i]);
    ids[i] = it->second;
  }
  for (std::size_t t = 0; t + 2 < ids.size(); t += 3) m.faces.push_back({ids[t], ids[t + 1], ids[t + 2]});
  return m;
}

// ---------------------------------------------------------------- PLY
struct PlyProperty {
  std::string name;
  std::string type;        // scalar type, or the item type of a list
  std::string count_type;  // non-empty for a list
};
struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> props;
};
struct PlyHeader {
  std::string format;
  std::vector<PlyElement> elements;
  std::size_t body = 0;  // byte offset of the data
};

int TypeSize(const std::string& t, const std::string& path) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  SWEEP_THROW(Status::kInvalidArgument, "{}: unknown PLY property type '{}'", path, t);
}

double ReadBinary(const char* p, const std::string& t, bool big_endian) {
  if (t == "char" || t == "int8") return static_cast<std::int8_t>(*p);
  if (t == "uchar" || t == "uint8") return static_cast<std::uint8_t>(*p);
  auto get = [p, big_endian](auto v) {
    char b[sizeof(v)];
    if (big_endian) {
      std::reverse_copy(p, p + sizeof(v), b);
    } else {
      std::memcpy(b, p, sizeof(v));
    }
    std::memcpy(&v, b, sizeof(v));
    return static_cast<double>(v);
  };
  if (t == "short" || t == "int16") return get(std::int16_t{});
  if (t == "ushort" || t == "uint16") return get(std::uint16_t{});
  if (t == "int" || t == "int32") return get(std::int32_t{});
  if (t == "uint" || t == "uint32") return get(std::uint32_t{});
  if (t == "float" || t == "float32") return get(float{});
  return get(double{});
}

PlyHeader ReadPlyHeader(const std::string& data, const std::string& path) {
  PlyHeader h;
  SWEEP_THROW_UNLESS(data.rfind("ply", 0) == 0, "{}: not a PLY file (no 'ply' magic)", path);
  std::size_t pos = 0;
  int line_no = 0;
  while (true) {
    const auto eol = data.find('\n', pos);
    SWEEP_THROW_UNLESS(eol != std::string::npos, "{}: truncated PLY header (no end_header)", path);
    std::string line = data.substr(pos, eol - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = eol + 1;
    ++line_no;
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "format") {
      ls >> h.format;
    } else if (tag == "element") {
      PlyElement e;
      long long count = -1;
      ls >> e.name >> count;
      SWEEP_THROW_UNLESS(count >= 0, "{}: header line {}: bad element count", path, line_no);
      e.count = static_cast<std::size_t>(count);
      h.elements.push_back(e);
    } else if (tag == "property") {
      SWEEP_THROW_UNLESS(!h.elements.empty(), "{}: header line {}: property before element", path, line_no);
      PlyProperty p;
      std::string t;
      ls >> t;
      if (t == "list") {
        ls >> p.count_type >> p.type >> p.name;
        TypeSize(p.count_type, path);
      } else {
        p.type = t;
        ls >> p.name;
      }
      TypeSize(p.type, path);
      h.elements.back().props.push_back(p);
    } else if (tag == "end_header") {
      break;
    }
  }
  h.body = pos;
  SWEEP_THROW_UNLESS(h.format == "ascii" || h.format == "binary_little_endian" || h.format == "binary_big_endian",
                     "{}: PLY format '{}' not supported (ascii, binary_little_endian or binary_big_endian)", path,
                     h.format);
  return h;
}

struct PlyData {
  TriangleMesh mesh;
  PointCloud cloud;
  bool has_faces = false;
};

// Reads vertices (with normals/colours) and faces of a PLY file.
PlyData LoadPly(const std::string& path) {
  const std::string data = detail::ReadWholeFile(path, "file");
  const PlyHeader h = ReadPlyHeader(data, path);
  PlyData out;
  const bool ascii = h.format == "ascii";
  std::size_t pos = h.body;
  std::istringstream text(ascii ? data.substr(h.body) : std::string());
  std::vector<double> values;
  int vertex_elements = 0, face_elements = 0;
  for (const PlyElement& e : h.elements) {
    const bool is_vertex = e.name == "vertex";
    const bool is_face = e.name == "face";
    vertex_elements += is_vertex;
    face_elements += is_face;
    SWEEP_THROW_UNLESS(vertex_elements <= 1 && face_elements <= 1, "{}: PLY file has more than one '{}' element",
                       path, e.name);
    int ix = -1, iy = -1, iz = -1, inx = -1, iny = -1, inz = -1, ir = -1, ig = -1, ib = -1, ilist = -1;
    for (int k = 0; k < static_cast<int>(e.props.size()); ++k) {
      const std::string& n = e.props[k].name;
      if (n == "x") ix = k;
      if (n == "y") iy = k;
      if (n == "z") iz = k;
      if (n == "nx" || n == "normal_x") inx = k;
      if (n == "ny" || n == "normal_y") iny = k;
      if (n == "nz" || n == "normal_z") inz = k;
      if (n == "red" || n == "r") ir = k;
      if (n == "green" || n == "g") ig = k;
      if (n == "blue" || n == "b") ib = k;
      if ((n == "vertex_indices" || n == "vertex_index") && !e.props[k].count_type.empty()) ilist = k;
    }
    if (is_vertex) {
      SWEEP_THROW_UNLESS(ix >= 0 && iy >= 0 && iz >= 0, "{}: vertex element lacks x, y, z", path);
    }
    if (is_face) {
      SWEEP_THROW_UNLESS(ilist >= 0, "{}: face element lacks a vertex_indices list", path);
    }
    const bool has_n = inx >= 0 && iny >= 0 && inz >= 0;
    const bool has_c = ir >= 0 && ig >= 0 && ib >= 0;
    std::vector<int> list;
    if (e.props.empty()) continue;  // nothing to read, however many it claims
    // Every entry takes at least one byte: a count beyond the data is a lie (a 10^18 count
    // must not keep a worker busy).
    SWEEP_THROW_UNLESS(e.count <= data.size() - std::min(pos, data.size()),
                       "{}: truncated PLY: element '{}' claims {} entries, {} data bytes remain", path, e.name,
                       e.count, data.size() - std::min(pos, data.size()));
    for (std::size_t i = 0; i < e.count; ++i) {
      values.assign(e.props.size(), 0.0);
      list.clear();
      for (int k = 0; k < static_cast<int>(e.props.size()); ++k) {
        const PlyProperty& p = e.props[k];
        auto scalar = [&](const std::string& t) -> double {
          if (ascii) {
            double v;
            SWEEP_THROW_UNLESS(static_cast<bool>(text >> v), "{}: truncated PLY data in element '{}' {} of {}",
                               path, e.name, i, e.count);
            return v;
          }
          const int sz = TypeSize(t, path);
          SWEEP_THROW_UNLESS(pos + sz <= data.size(), "{}: truncated PLY data in element '{}' {} of {}",
                             path, e.name, i, e.count);
          const double v = ReadBinary(data.data() + pos, t, h.format == "binary_big_endian");
          pos += sz;
          return v;
        };
        if (p.count_type.empty()) {
          values[k] = scalar(p.type);
        } else {
          const double cnt = scalar(p.count_type);
          SWEEP_THROW_UNLESS(cnt >= 0 && cnt < 1e6, "{}: bad list length {} in element '{}' {}", path, cnt,
                             e.name, i);
          for (int c = 0; c < static_cast<int>(cnt); ++c) {
            const double v = scalar(p.type);
            if (k != ilist) continue;
            SWEEP_THROW_UNLESS(v >= 0 && v < 2147483647.0, "{}: bad vertex index {} in element '{}' {}", path, v,
                               e.name, i);
            list.push_back(static_cast<int>(v));
          }
        }
      }
      if (is_vertex) {
        Vec3 v(values[ix], values[iy], values[iz]);
        CheckFinite(v, path, fmt::format("vertex {}", i));
        out.mesh.vertices.push_back(v);
        out.cloud.points.push_back(v);
        if (has_n) {
          out.cloud.normals.emplace_back(values[inx], values[iny], values[inz]);
        }
        if (has_c) {
          auto byte = [](double v) {  // any number, NaN included, to 0..255
            return static_cast<std::uint8_t>(!(v > 0) ? 0L : v >= 255 ? 255L : std::lround(v));
          };
          out.cloud.colors.push_back({byte(values[ir]), byte(values[ig]), byte(values[ib])});
        }
      } else if (is_face) {
        SWEEP_THROW_UNLESS(list.size() >= 3, "{}: face {} has {} vertices (need >= 3)", path, i, list.size());
        for (int v : list) {
          SWEEP_THROW_UNLESS(v >= 0 && v < static_cast<int>(out.mesh.vertices.size()),
                             "{}: face {} index {} out of range (0..{})", path, i, v,
                             static_cast<int>(out.mesh.vertices.size()) - 1);
        }
        AddPolygon(out.mesh, list);
        out.has_faces = true;
      }
    }
  }
  if (!out.cloud.normals.empty()) out.mesh.vertex_normals = out.cloud.normals;
  return out;
}

template <typename T>
void PutBinary(std::ostream& out, T v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof(T));
}

}  // namespace

void ValidateMesh(const TriangleMesh& mesh, const std::string& what) {
  SWEEP_THROW_UNLESS(!mesh.vertices.empty(), "{}: mesh has no vertices", what);
  SWEEP_THROW_UNLESS(!mesh.faces.empty(), "{}: mesh has no faces", what);
  const int n = static_cast<int>(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    SWEEP_THROW_UNLESS(mesh.vertices[i].allFinite(), "{}: vertex {} is not finite", what, i);
  }
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int v : mesh.faces[f]) {
      SWEEP_THROW_UNLESS(v >= 0 && v < n, "{}: face {} index {} out of range (0..{})", what, f, v, n - 1);
    }
  }
  SWEEP_THROW_UNLESS(mesh.vertex_normals.empty() || mesh.vertex_normals.size() == mesh.vertices.size(),
                     "{}: {} vertex normals for {} vertices", what, mesh.vertex_normals.size(), n);
}

TriangleMesh LoadMesh(const std::string& path) {
  const std::string ext = Extension(path);
  TriangleMesh m;
  if (ext == "obj") {
    m = LoadObj(path);
  } else if (ext == "stl") {
    m = LoadStl(path);
  } else if (ext == "ply") {
    m = LoadPly(path).mesh;
  } else {
    SWEEP_THROW(Status::kInvalidArgument, "{}: unknown mesh extension '{}' (obj, ply, stl)", path, ext);
  }
  ValidateMesh(m, path);
  return m;
}

PointCloud LoadPointCloud(const std::string& path) {
  const std::string ext = Extension(path);
  PointCloud c;
  if (ext == "ply") {
    c = LoadPly(path).cloud;
  } else if (ext == "pcd") {
    c = LoadCloud(path);  // one PCD reader: cloud_io's (bounds-checked; organised clouds' NaNs dropped)
  } else {
    SWEEP_THROW(Status::kInvalidArgument, "{}: unknown point cloud extension '{}' (ply, pcd)", path, ext);
  }
  SWEEP_THROW_UNLESS(!c.points.empty(), "{}: point cloud has no (finite) points", path);
  return c;
}

bool PlyHasFaces(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  SWEEP_THROW_UNLESS(in.good(), "cannot open file '{}'", path);
  std::string head(65536, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  const PlyHeader h = ReadPlyHeader(head, path);
  for (const auto& e : h.elements) {
    if (e.name == "face" && e.count > 0) return true;
  }
  return false;
}

void SaveMeshPly(const std::string& path, const TriangleMesh& mesh, bool binary) {
  std::ofstream out(path, std::ios::binary);
  SWEEP_THROW_UNLESS(out.good(), "cannot write file '{}'", path);
  const bool normals = mesh.vertex_normals.size() == mesh.vertices.size() && !mesh.vertices.empty();
  out << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\ncomment sweep\n";
  out << "element vertex " << mesh.vertices.size() << "\nproperty double x\nproperty double y\nproperty double z\n";
  if (normals) out << "property float nx\nproperty float ny\nproperty float nz\n";
  out << "element face " << mesh.faces.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  char buf[128];
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Vec3& v = mesh.vertices[i];
    if (binary) {
      PutBinary(out, v.x());
      PutBinary(out, v.y());
      PutBinary(out, v.z());
      if (normals) {
        for (int k = 0; k < 3; ++k) PutBinary(out, static_cast<float>(mesh.vertex_normals[i][k]));
      }
    } else {
      std::snprintf(buf, sizeof(buf), "%.17g %.17g %.17g", v.x(), v.y(), v.z());
      out << buf;
      if (normals) {
        const Vec3& n = mesh.vertex_normals[i];
        std::snprintf(buf, sizeof(buf), " %.9g %.9g %.9g", n.x(), n.y(), n.z());
        out << buf;
      }
      out << "\n";
    }
  }
  for (const auto& f : mesh.faces) {
    if (binary) {
      PutBinary(out, std::uint8_t{3});
      for (int v : f) PutBinary(out, static_cast<std::int32_t>(v));
    } else {
      out << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
    }
  }
  SWEEP_THROW_UNLESS(out.good(), "error writing file '{}'", path);
}

void SavePointsPly(const std::string& path, const PointCloud& cloud, bool binary) {
  std::ofstream out(path, std::ios::binary);
  SWEEP_THROW_UNLESS(out.good(), "cannot write file '{}'", path);
  const bool normals = cloud.normals.size() == cloud.points.size() && !cloud.points.empty();
  const bool colors = cloud.colors.size() == cloud.points.size() && !cloud.points.empty();
  out << "ply\nformat " << (binary ? "binary_little_endian" : "ascii") << " 1.0\ncomment sweep\n";
  out << "element vertex " << cloud.points.size() << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (normals) out << "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out << "end_header\n";
  char buf[128];
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    if (binary) {
      for (int k = 0; k < 3; ++k) PutBinary(out, static_cast<float>(cloud.points[i][k]));
      if (normals) {
        for (int k = 0; k < 3; ++k) PutBinary(out, static_cast<float>(cloud.normals[i][k]));
      }
      if (colors) {
        for (int k = 0; k < 3; ++k) PutBinary(out, cloud.colors[i][k]);
      }
    } else {
      const Vec3& p = cloud.points[i];
      std::snprintf(buf, sizeof(buf), "%.9g %.9g %.9g", p.x(), p.y(), p.z());
      out << buf;
      if (normals) {
        const Vec3& n = cloud.normals[i];
        std::snprintf(buf, sizeof(buf), " %.7g %.7g %.7g", n.x(), n.y(), n.z());
        out << buf;
      }
      if (colors) {
        out << " " << int(cloud.colors[i][0]) << " " << int(cloud.colors[i][1]) << " " << int(cloud.colors[i][2]);
      }
      out << "\n";
    }
  }
  SWEEP_THROW_UNLESS(out.good(), "error writing file '{}'", path);
}

}  // namespace sweep::geometry
