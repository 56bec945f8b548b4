#include "fluid_in_video/common/ply_io.h"

#include <cstring>
#include <fstream>
#include <sstream>

namespace fiv {

namespace {
void setError(std::string* error, const std::string& msg) {
  if (error) *error = msg;
}

template <typename T>
void writeBinary(std::ofstream& out, T value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}
}  // namespace

bool writePly(const std::string& path, const Mesh& mesh, bool ascii, std::string* error) {
  const std::string problem = mesh.validate();
  if (!problem.empty()) { setError(error, "invalid mesh: " + problem); return false; }
  std::ofstream out(path, std::ios::binary);
  if (!out) { setError(error, "cannot open " + path + " for writing"); return false; }
  const bool normals = mesh.hasNormals(), velocities = mesh.hasVelocities(), visible = mesh.hasVisibility();
  out << "ply\nformat " << (ascii ? "ascii" : "binary_little_endian") << " 1.0\n"
      << "comment fluid_in_video mesh\n"
      << "element vertex " << mesh.positions.size() << "\n"
      << "property float x\nproperty float y\nproperty float z\n";
  if (normals) out << "property float nx\nproperty float ny\nproperty float nz\n";
  if (velocities) out << "property float vx\nproperty float vy\nproperty float vz\n";
  if (visible) out << "property uchar visible\n";
  out << "element face " << mesh.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    std::vector<float> f(mesh.positions[i].data(), mesh.positions[i].data() + 3);
    if (normals) f.insert(f.end(), mesh.normals[i].data(), mesh.normals[i].data() + 3);
    if (velocities) f.insert(f.end(), mesh.velocities[i].data(), mesh.velocities[i].data() + 3);
    if (ascii) {
      for (std::size_t k = 0; k < f.size(); ++k) out << (k ? " " : "") << f[k];
      if (visible) out << " " << int(mesh.visible[i]);
      out << "\n";
    } else {
      for (float v : f) writeBinary(out, v);
      if (visible) writeBinary(out, mesh.visible[i]);
    }
  }
  for (const Eigen::Vector3i& t : mesh.triangles) {
    if (ascii) {
      out << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
    } else {
      writeBinary(out, std::uint8_t(3));
      for (int k = 0; k < 3; ++k) writeBinary(out, std::int32_t(t[k]));
    }
  }
  if (!out) { setError(error, "write to " + path + " failed"); return false; }
  return true;
}

namespace {
enum class Type { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64, Invalid };

Type parseType(const std::string& s) {
  if (s == "char" || s == "int8") return Type::Int8;
  if (s == "uchar" || s == "uint8") return Type::UInt8;
  if (s == "short" || s == "int16") return Type::Int16;
  if (s == "ushort" || s == "uint16") return Type::UInt16;
  if (s == "int" || s == "int32") return Type::Int32;
  if (s == "uint" || s == "uint32") return Type::UInt32;
  if (s == "float" || s == "float32") return Type::Float32;
  if (s == "double" || s == "float64") return Type::Float64;
  return Type::Invalid;
}

double readValue(std::istream& in, Type type, bool ascii) {
  if (ascii) { double v; in >> v; return v; }
  switch (type) {
    case Type::Int8: { std::int8_t v; in.read(reinterpret_cast<char*>(&v), 1); return v; }
    case Type::UInt8: { std::uint8_t v; in.read(reinterpret_cast<char*>(&v), 1); return v; }
    case Type::Int16: { std::int16_t v; in.read(reinterpret_cast<char*>(&v), 2); return v; }
    case Type::UInt16: { std::uint16_t v; in.read(reinterpret_cast<char*>(&v), 2); return v; }
    case Type::Int32: { std::int32_t v; in.read(reinterpret_cast<char*>(&v), 4); return v; }
    case Type::UInt32: { std::uint32_t v; in.read(reinterpret_cast<char*>(&v), 4); return v; }
    case Type::Float32: { float v; in.read(reinterpret_cast<char*>(&v), 4); return v; }
    case Type::Float64: { double v; in.read(reinterpret_cast<char*>(&v), 8); return v; }
    default: return 0;
  }
}

struct Property {
  std::string name;
  Type type = Type::Invalid;
  bool is_list = false;
  Type count_type = Type::Invalid;
};
struct Element {
  std::string name;
  std::size_t count = 0;
  std::vector<Property> properties;
};
}  // namespace

bool readPly(const std::string& path, Mesh* mesh, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) { setError(error, "cannot open " + path); return false; }
  std::string line;
  std::getline(in, line);
  if (line.rfind("ply", 0) != 0) { setError(error, path + " is not a PLY file"); return false; }
  bool ascii = false;
  std::vector<Element> elements;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      std::string fmt;
      ls >> fmt;
      if (fmt == "ascii") ascii = true;
      else if (fmt != "binary_little_endian") { setError(error, path + ": unsupported PLY format " + fmt); return false; }
    } else if (word == "element") {
      Element e;
      ls >> e.name >> e.count;
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) { setError(error, path + ": property before element"); return false; }
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.is_list = true;
        p.count_type = parseType(ct);
        p.type = parseType(it);
      } else {
        p.type = parseType(t);
        ls >> p.name;
      }
      if (p.type == Type::Invalid || (p.is_list && p.count_type == Type::Invalid)) {
        setError(error, path + ": unknown property type in '" + line + "'");
        return false;
      }
      elements.back().properties.push_back(p);
    } else if (word == "end_header") {
      break;
    }
  }
  *mesh = Mesh();
  for (const Element& e : elements) {
    const bool is_vertex = e.name == "vertex", is_face = e.name == "face";
    auto find = [&](const char* name) {
      for (std::size_t k = 0; k < e.properties.size(); ++k) if (e.properties[k].name == name) return int(k);
      return -1;
    };
    const int ix = find("x"), inx = find("nx"), ivx = find("vx"), ivis = find("visible");
    if (is_vertex && ix < 0) { setError(error, path + ": vertices have no x"); return false; }
    std::vector<double> values(e.properties.size());
    for (std::size_t i = 0; i < e.count; ++i) {
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        const Property& p = e.properties[k];
        if (p.is_list) {
          const int n = static_cast<int>(readValue(in, p.count_type, ascii));
          std::vector<int> idx(n);
          for (int j = 0; j < n; ++j) idx[j] = static_cast<int>(readValue(in, p.type, ascii));
          if (is_face && (p.name == "vertex_indices" || p.name == "vertex_index")) {
            for (int j = 1; j + 1 < n; ++j) mesh->triangles.emplace_back(idx[0], idx[j], idx[j + 1]);
          }
        } else {
          values[k] = readValue(in, p.type, ascii);
        }
      }
      if (!in) { setError(error, path + ": file ends inside element " + e.name); return false; }
      if (is_vertex) {
        mesh->positions.emplace_back(float(values[ix]), float(values[ix + 1]), float(values[ix + 2]));
        if (inx >= 0) mesh->normals.emplace_back(float(values[inx]), float(values[inx + 1]), float(values[inx + 2]));
        if (ivx >= 0) mesh->velocities.emplace_back(float(values[ivx]), float(values[ivx + 1]), float(values[ivx + 2]));
        if (ivis >= 0) mesh->visible.push_back(static_cast<std::uint8_t>(values[ivis]));
      }
    }
  }
  const std::string problem = mesh->validate();
  if (!problem.empty()) { setError(error, path + ": " + problem); return false; }
  return true;
}

}  // namespace fiv
