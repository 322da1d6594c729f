#include "collision/mesh_loader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace semtwin {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw InvalidInput(path + ": " + what);
}

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot read the mesh file");
  std::stringstream s;
  s << in.rdbuf();
  if (in.bad()) fail(path, "error while reading the mesh file");
  return s.str();
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// ---- STL -------------------------------------------------------------------------------------

TriangleMesh read_binary_stl(const std::string& data, const std::string& path) {
  std::uint32_t count = 0;
  std::memcpy(&count, data.data() + 80, 4);
  TriangleMesh mesh;
  mesh.vertices.reserve(3 * std::size_t{count});
  for (std::uint32_t t = 0; t < count; ++t) {
    const char* record = data.data() + 84 + 50 * std::size_t{t} + 12;  // skip the normal
    for (int k = 0; k < 3; ++k) {
      float xyz[3];
      std::memcpy(xyz, record + 12 * k, 12);
      mesh.vertices.emplace_back(xyz[0], xyz[1], xyz[2]);
    }
    const int base = static_cast<int>(3 * t);
    mesh.triangles.push_back({base, base + 1, base + 2});
  }
  (void)path;
  return mesh;
}

TriangleMesh read_ascii_stl(const std::string& data, const std::string& path) {
  std::istringstream in(data);
  TriangleMesh mesh;
  std::string line;
  int line_no = 0, in_facet = 0;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream words(line);
    std::string word;
    if (!(words >> word)) continue;
    word = lower(word);
    if (word == "vertex") {
      Eigen::Vector3d v;
      if (!(words >> v.x() >> v.y() >> v.z()))
        fail(path, "line " + std::to_string(line_no) + ": expected three coordinates after 'vertex'");
      mesh.vertices.push_back(v);
      if (++in_facet == 3) {
        const int base = static_cast<int>(mesh.vertices.size()) - 3;
        mesh.triangles.push_back({base, base + 1, base + 2});
      }
    } else if (word == "facet") {
      in_facet = 0;
    } else if (word == "endfacet" && in_facet != 3) {
      fail(path, "line " + std::to_string(line_no) + ": a facet needs exactly three vertices");
    }
  }
  return mesh;
}

TriangleMesh read_stl(const std::string& data, const std::string& path) {
  if (data.size() >= 84) {
    std::uint32_t count = 0;
    std::memcpy(&count, data.data() + 80, 4);
    if (data.size() == 84 + 50 * std::size_t{count}) return read_binary_stl(data, path);
  }
  if (lower(data.substr(0, 5)) == "solid") return read_ascii_stl(data, path);
  fail(path, "not an STL file (neither ASCII 'solid ...' nor a binary STL of consistent length)");
}

// ---- OBJ -------------------------------------------------------------------------------------

TriangleMesh read_obj(const std::string& data, const std::string& path) {
  std::istringstream in(data);
  TriangleMesh mesh;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream words(line);
    std::string word;
    if (!(words >> word)) continue;
    const std::string where = "line " + std::to_string(line_no) + ": ";
    if (word == "v") {
      Eigen::Vector3d v;
      if (!(words >> v.x() >> v.y() >> v.z())) fail(path, where + "expected three coordinates after 'v'");
      mesh.vertices.push_back(v);
    } else if (word == "f") {
      std::vector<int> corners;
      std::string corner;
      while (words >> corner) {
        // i, i/t, i//n or i/t/n: only the position index matters; negative counts from the end.
        int index = 0;
        try {
          std::size_t used = 0;
          index = std::stoi(corner, &used);
          if (used < corner.size() && corner[used] != '/') throw std::invalid_argument("trailing");
        } catch (const std::exception&) {
          fail(path, where + "bad face corner '" + corner + "'");
        }
        const int n = static_cast<int>(mesh.vertices.size());
        const int resolved = index > 0 ? index - 1 : n + index;
        if (index == 0 || resolved < 0 || resolved >= n)
          fail(path, where + "face index " + std::to_string(index) + " refers to no vertex (" + std::to_string(n) +
                         " so far)");
        corners.push_back(resolved);
      }
      if (corners.size() < 3) fail(path, where + "a face needs at least three corners");
      for (std::size_t k = 1; k + 1 < corners.size(); ++k) mesh.triangles.push_back({corners[0], corners[k], corners[k + 1]});
    }
  }
  return mesh;
}

// ---- PLY -------------------------------------------------------------------------------------

struct PlyProperty {
  std::string name;
  std::string type;        // scalar type, or the item type of a list
  std::string count_type;  // list length type; empty for a scalar
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
};

int ply_type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

// Reads one binary little-endian value of a PLY type as a double.
double ply_binary_value(const std::string& data, std::size_t& pos, const std::string& t, const std::string& path) {
  const int size = ply_type_size(t);
  if (pos + size > data.size()) fail(path, "binary data ends early");
  const char* p = data.data() + pos;
  pos += size;
  auto get = [p](auto v) {
    std::memcpy(&v, p, sizeof v);
    return static_cast<double>(v);
  };
  if (t == "char" || t == "int8") return get(std::int8_t{});
  if (t == "uchar" || t == "uint8") return get(std::uint8_t{});
  if (t == "short" || t == "int16") return get(std::int16_t{});
  if (t == "ushort" || t == "uint16") return get(std::uint16_t{});
  if (t == "int" || t == "int32") return get(std::int32_t{});
  if (t == "uint" || t == "uint32") return get(std::uint32_t{});
  if (t == "float" || t == "float32") return get(float{});
  return get(double{});
}

TriangleMesh read_ply(const std::string& data, const std::string& path) {
  std::istringstream header(data);
  std::string line;
  if (!std::getline(header, line) || line.substr(0, 3) != "ply") fail(path, "not a PLY file (no 'ply' magic)");
  std::string format;
  std::vector<PlyElement> elements;
  bool ended = false;
  while (std::getline(header, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string word;
    if (!(words >> word)) continue;
    if (word == "format") {
      words >> format;
    } else if (word == "element") {
      PlyElement e;
      long long count = -1;  // read signed: an unsigned read takes "-1" for 2^64 - 1
      if (!(words >> e.name >> count) || count < 0) fail(path, "bad element line '" + line + "'");
      e.count = static_cast<std::size_t>(count);
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) fail(path, "property before any element");
      PlyProperty prop;
      std::string type;
      words >> type;
      if (type == "list") words >> prop.count_type >> prop.type >> prop.name;
      else { prop.type = type; words >> prop.name; }
      if (!ply_type_size(prop.type) || (!prop.count_type.empty() && !ply_type_size(prop.count_type)))
        fail(path, "unknown property type in '" + line + "'");
      elements.back().properties.push_back(prop);
    } else if (word == "end_header") {
      ended = true;
      break;
    }
  }
  if (!ended) fail(path, "PLY header has no end_header");
  const bool ascii = format == "ascii";
  if (!ascii && format != "binary_little_endian")
    fail(path, "PLY format '" + format + "' is not supported (ascii or binary_little_endian)");

  // A header that ends the file leaves the stream at its end, where tellg reports -1: no data.
  const std::streamoff header_end = header.tellg();
  std::size_t pos = header_end < 0 ? data.size() : static_cast<std::size_t>(header_end);
  for (const PlyElement& e : elements) {
    // Each instance takes at least a byte (binary) or a word (ASCII): a count beyond the data is a
    // corrupt header, and an element without properties would loop over nothing.
    if (e.count > 0 && e.properties.empty()) fail(path, "element '" + e.name + "' has no properties");
    if (e.count > data.size() - pos)
      fail(path, "element '" + e.name + "' claims " + std::to_string(e.count) + " entries, more than the data holds");
  }
  TriangleMesh mesh;
  std::istringstream body(ascii ? data.substr(pos) : std::string());
  auto next = [&](const std::string& type) {
    if (!ascii) return ply_binary_value(data, pos, type, path);
    double v;
    if (!(body >> v)) fail(path, "ASCII data ends early or holds a non-number");
    return v;
  };
  for (const PlyElement& e : elements) {
    for (std::size_t i = 0; i < e.count; ++i) {
      Eigen::Vector3d v(0, 0, 0);
      for (const PlyProperty& prop : e.properties) {
        if (prop.count_type.empty()) {
          const double value = next(prop.type);
          if (e.name == "vertex" && prop.name == "x") v.x() = value;
          if (e.name == "vertex" && prop.name == "y") v.y() = value;
          if (e.name == "vertex" && prop.name == "z") v.z() = value;
          continue;
        }
        const double n = next(prop.count_type);
        if (!(n >= 0 && n <= 1e6)) fail(path, e.name + " " + std::to_string(i) + ": bad list length");
        std::vector<int> corners;
        for (int k = 0; k < static_cast<int>(n); ++k) {
          // Checked before the cast: a float or huge index converted to int is undefined.
          const double index = next(prop.type);
          if (!(index >= 0 && index <= 2147483647.0 && index == std::floor(index)))
            fail(path, e.name + " " + std::to_string(i) + ": index " + std::to_string(index) + " is not a vertex index");
          corners.push_back(static_cast<int>(index));
        }
        if (e.name != "face" || (prop.name != "vertex_indices" && prop.name != "vertex_index")) continue;
        if (corners.size() < 3) fail(path, "face " + std::to_string(i) + ": needs at least three corners");
        for (std::size_t k = 1; k + 1 < corners.size(); ++k) mesh.triangles.push_back({corners[0], corners[k], corners[k + 1]});
      }
      if (e.name == "vertex") mesh.vertices.push_back(v);
    }
  }
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int index : mesh.triangles[t])
      if (index < 0 || index >= static_cast<int>(mesh.vertices.size()))
        fail(path, "a face refers to vertex " + std::to_string(index) + " of " + std::to_string(mesh.vertices.size()));
  return mesh;
}

}  // namespace

TriangleMesh load_mesh(const std::string& path, double scale) {
  if (!(scale > 0) || !std::isfinite(scale)) fail(path, "mesh scale must be a positive number");
  const std::string ext = lower(std::filesystem::path(path).extension().string());
  if (ext != ".stl" && ext != ".obj" && ext != ".ply")
    fail(path, "mesh files must be .stl, .obj or .ply, got '" + ext + "'");
  return parse_mesh(read_all(path), ext.substr(1), path, scale);
}

TriangleMesh parse_mesh(const std::string& data, const std::string& format, const std::string& name, double scale) {
  if (!(scale > 0) || !std::isfinite(scale)) fail(name, "mesh scale must be a positive number");
  if (format != "stl" && format != "obj" && format != "ply")
    fail(name, "mesh format must be stl, obj or ply, got '" + format + "'");
  const std::string& path = name;
  TriangleMesh mesh = format == "stl" ? read_stl(data, path) : format == "obj" ? read_obj(data, path) : read_ply(data, path);
  if (mesh.triangles.empty()) fail(path, "the mesh has no triangles");
  for (Eigen::Vector3d& v : mesh.vertices) {
    if (!v.allFinite()) fail(path, "the mesh has a vertex with a non-finite coordinate");
    v *= scale;
  }
  return mesh;
}

}  // namespace semtwin
