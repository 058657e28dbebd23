// Mesh files in and out: assimp for reading (with our own binary-STL size check first), a small binary
// STL writer for the asset generator.
#include "mesh_io.h"

#include "input_file.h"

#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <unordered_map>
#include <vector>

namespace tiledem {
namespace {
// An assertion inside assimp failed (see Assimp::aiAssertViolation below).
struct AssimpAssertion : std::runtime_error {
  using std::runtime_error::runtime_error;
};
}  // namespace
}  // namespace tiledem

// Debian's assimp 5.2.5 is built with its assertions on, and a failed one calls abort(): a malformed
// file could kill the program (found by tests/fuzz/fuzz_mesh.cpp: an OFF file whose header promises
// more faces than it holds aborts in the triangulation step). Upstream lets the handler be replaced
// (setAiAssertHandler), but Debian neither installs that header nor exports the setter, so the
// function assimp calls on a failed assertion is defined here, and the dynamic linker binds
// libassimp's call to it: it throws, load_mesh turns that into a MeshError naming the file.
// tests/geometry/test_mesh_io.cpp checks that the binding holds.
namespace Assimp {
void aiAssertViolation(const char* failedExpression, const char* file, int line);
void aiAssertViolation(const char* failedExpression, const char* file, int line) {
  throw tiledem::AssimpAssertion(std::string("internal check failed: ") + failedExpression + " in " + file + ":" +
                                 std::to_string(line));
}
}  // namespace Assimp

namespace tiledem {
namespace {

namespace fs = std::filesystem;

constexpr std::uintmax_t kStlHeaderBytes = 84;    // 80-byte comment + uint32 triangle count
constexpr std::uintmax_t kStlTriangleBytes = 50;  // normal + 3 vertices (12 float32) + uint16

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw MeshError(path + ": " + what);
}

std::string fmt_coords(double x, double y, double z) {
  std::ostringstream s;
  s.precision(6);
  s << "(" << x << ", " << y << ", " << z << ")";
  return s.str();
}

std::uint32_t read_u32_le(const unsigned char* b) {
  return std::uint32_t(b[0]) | std::uint32_t(b[1]) << 8 | std::uint32_t(b[2]) << 16 |
         std::uint32_t(b[3]) << 24;
}

float read_f32_le(const unsigned char* b) {
  std::uint32_t u = read_u32_le(b);
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

// Is this STL file ASCII? Binary when the size is exactly what the header's triangle count announces
// (a binary header may start with "solid" too); otherwise ASCII when it starts with "solid" (after
// blanks) and its first kilobyte has no NUL byte (float data nearly always has some). Anything else is
// taken for binary, and then fails the size check.
bool is_ascii_stl(const std::vector<unsigned char>& head, std::uintmax_t size) {
  if (size >= kStlHeaderBytes && head.size() >= kStlHeaderBytes &&
      size == kStlHeaderBytes + kStlTriangleBytes * std::uintmax_t(read_u32_le(head.data() + 80)))
    return false;
  std::size_t i = 0;
  while (i < head.size() && std::isspace(head[i])) ++i;
  static const char kSolid[] = "solid";
  if (head.size() - i < 5) return false;
  for (int k = 0; k < 5; ++k)
    if (std::tolower(head[i + k]) != kSolid[k]) return false;
  return std::find(head.begin(), head.end(), 0) == head.end();
}

// Binary STL checked before assimp sees it: assimp may accept a truncated file, and it would pass NaN
// coordinates on to its vertex welding. Checks the header's triangle count against the file size and
// every coordinate for finiteness.
// OFF and PLY headers announce element counts, and assimp allocates them before it reads the elements
// (found by tests/fuzz/fuzz_mesh.cpp: an OFF file announcing 8 999 999 910 vertices made it ask for
// 49 GB and the process died). Each element takes at least one byte of the file, so a count larger
// than the file is refused here, naming it.
void precheck_counts(const std::string& path, std::uintmax_t size, bool ply) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open the file for reading");
  auto refuse = [&](const std::string& what, const std::string& count) {
    fail(path, "the header announces " + count + " " + what + ", more than a file of " + std::to_string(size) +
                   " bytes can hold");
  };
  // A count is read as assimp reads it, by its leading digits ("12abc" is 12); a token without any is left
  // to assimp
  auto too_many = [&](const std::string& tok) {
    const std::size_t nd = static_cast<std::size_t>(
        std::find_if(tok.begin(), tok.end(), [](unsigned char c) { return !std::isdigit(c); }) - tok.begin());
    if (nd == 0) return false;
    return nd > 19 || std::stoull(tok.substr(0, nd)) > size;
  };
  std::string line;
  if (ply) {
    // "element NAME COUNT" lines until end_header; a header without end_header, an unknown keyword, or a
    // property line that is not "property TYPE NAME" / "property list TYPE TYPE NAME", is refused too:
    // assimp's PLY parser looped forever on one ("property list uchar" and no end_header) and crashed
    // (SIGBUS) on others (an unknown keyword; a body line cut in two), all found by tools/fuzz.sh. An
    // ASCII body is checked line by line against the header: each element's lines, each line's numbers
    // (a list: its count, then as many), face indices within the vertices.
    struct Element {
      std::string name;
      std::uintmax_t count = 0;
      std::vector<bool> list;           // per property: a list?
      std::vector<int> bytes, count_bytes;  // per property: its (or its items') size; a list's count's size (0: none)
      std::vector<bool> real, is_signed;  // per property: floating point? a signed integer?
    };
    // The PLY scalar types (Bourke's PLY specification and its sized aliases, as assimp reads them)
    auto type_size = [](const std::string& t) {
      static const std::pair<const char*, int> types[] = {
          {"char", 1},  {"uchar", 1},  {"int8", 1},  {"uint8", 1},   {"short", 2},   {"ushort", 2},  {"int16", 2},
          {"uint16", 2}, {"int", 4},   {"uint", 4},  {"int32", 4},   {"uint32", 4},  {"float", 4},   {"float32", 4},
          {"double", 8}, {"float64", 8}};
      for (const auto& [name, n] : types)
        if (t == name) return n;
      return 0;
    };
    bool little = true;
    std::vector<Element> elems;
    bool ascii = false, ended = false;
    int n = 0;
    for (; n < 10000 && std::getline(in, line); ++n) {
      std::istringstream ls(line);
      std::vector<std::string> t;
      for (std::string w; ls >> w;) t.push_back(w);
      if (t.empty()) continue;
      const std::string at = "line " + std::to_string(n + 1) + " of the PLY header";
      if (t[0] == "end_header") {
        ended = true;
        break;
      }
      static const char* known[] = {"ply", "format", "comment", "obj_info", "element", "property"};
      if (std::none_of(std::begin(known), std::end(known), [&](const char* k) { return t[0] == k; }))
        fail(path, at + ": unknown keyword `" + t[0] + "` (a PLY header has ply, format, comment, obj_info, element, "
                        "property, end_header)");
      if (t[0] == "format") {
        if (t.size() != 3 || (t[1] != "ascii" && t[1] != "binary_little_endian" && t[1] != "binary_big_endian"))
          fail(path, at + ": expected `format ascii|binary_little_endian|binary_big_endian VERSION`");
        ascii = t[1] == "ascii";
        little = t[1] != "binary_big_endian";
      }
      if (t[0] == "element") {
        if (t.size() != 3) fail(path, at + ": expected `element NAME COUNT`");
        if (too_many(t[2])) refuse("'" + t[1] + "' elements", t[2]);
        Element e;
        e.name = t[1];
        try {
          e.count = std::stoull(t[2]);
        } catch (const std::exception&) {
          fail(path, at + ": the element count `" + t[2] + "` is not a number");
        }
        elems.push_back(e);
      }
      if (t[0] == "property") {
        if (!(t.size() == 3 && t[1] != "list") && !(t.size() == 5 && t[1] == "list"))
          fail(path, at + ": expected `property TYPE NAME` or `property list COUNT_TYPE INDEX_TYPE NAME`");
        if (elems.empty()) fail(path, at + ": a property before any element");
        const bool is_list = t[1] == "list";
        const std::string& type = is_list ? t[3] : t[1];
        const int nb = type_size(type), cb = is_list ? type_size(t[2]) : 0;
        if (nb == 0 || (is_list && cb == 0))
          fail(path, at + ": unknown property type `" + (nb == 0 ? type : t[2]) +
                         "` (char, uchar, short, ushort, int, uint, float, double, or int8 ... float64)");
        auto real = [](const std::string& x) { return x == "float" || x == "float32" || x == "double" || x == "float64"; };
        if (is_list && real(t[2])) fail(path, at + ": a list's count type must be an integer type, not `" + t[2] + "`");
        if (is_list && real(type) && elems.back().name == "face")
          fail(path, at + ": a face's vertex indices must have an integer type, not `" + type + "`");
        elems.back().list.push_back(is_list);
        elems.back().bytes.push_back(nb);
        elems.back().count_bytes.push_back(cb);
        elems.back().real.push_back(real(type));
        elems.back().is_signed.push_back(type == "char" || type == "int8" || type == "short" || type == "int16" ||
                                         type == "int" || type == "int32");
      }
    }
    if (!ended) fail(path, "the PLY header has no end_header line");
    std::uintmax_t vertices = 0;
    for (const Element& e : elems)
      if (e.name == "vertex") vertices = e.count;
    if (!ascii) {
      // A binary body is walked element by element: every list's count and every face's indices read (in the
      // header's byte order), so that a body cut short or an index outside the vertices is refused here (assimp
      // read past its buffer or crashed on such bodies: the class of tools/fuzz.sh's ASCII finds, in binary).
      const std::vector<char> body((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      std::size_t at = 0;
      auto read_int = [&](int nb, bool is_signed, std::int64_t& v) {  // an integer of nb <= 4 bytes; false past the end
        if (body.size() - at < static_cast<std::size_t>(nb)) return false;
        std::uint64_t u = 0;
        for (int b = 0; b < nb; ++b) {
          const auto byte = static_cast<unsigned char>(body[at + (little ? b : nb - 1 - b)]);
          u |= std::uint64_t(byte) << (8 * b);
        }
        at += static_cast<std::size_t>(nb);
        if (is_signed && ((u >> (8 * nb - 1)) & 1u)) u |= ~std::uint64_t(0) << (8 * nb);  // sign-extend
        v = static_cast<std::int64_t>(u);
        return true;
      };
      for (const Element& e : elems)
        for (std::uintmax_t k = 0; k < e.count; ++k) {
          const std::string where = "the PLY body's '" + e.name + "' " + std::to_string(k) + " (byte " +
                                    std::to_string(at) + " after the header)";
          for (std::size_t q = 0; q < e.list.size(); ++q) {
            if (!e.list[q]) {
              if (body.size() - at < static_cast<std::size_t>(e.bytes[q]))
                fail(path, where + ": the body ends early (" + std::to_string(e.count) + " '" + e.name + "' announced)");
              at += static_cast<std::size_t>(e.bytes[q]);
              continue;
            }
            std::int64_t c = 0;
            if (!read_int(e.count_bytes[q], false, c))
              fail(path, where + ": the body ends early (" + std::to_string(e.count) + " '" + e.name + "' announced)");
            if (c < 0 || c > 255) fail(path, where + ": a list's count " + std::to_string(c) + " is not 0-255");
            if (e.name != "face" || e.real[q]) {
              if (body.size() - at < static_cast<std::size_t>(c) * static_cast<std::size_t>(e.bytes[q]))
                fail(path, where + ": the body ends inside a list");
              at += static_cast<std::size_t>(c) * static_cast<std::size_t>(e.bytes[q]);
              continue;
            }
            for (std::int64_t i = 0; i < c; ++i) {
              std::int64_t idx = 0;
              if (!read_int(e.bytes[q], e.is_signed[q], idx)) fail(path, where + ": the body ends inside a list");
              if (idx < 0 || static_cast<std::uintmax_t>(idx) >= vertices)
                fail(path, where + ": vertex index " + std::to_string(idx) + " is not one of the " + std::to_string(vertices) +
                               " vertices");
            }
          }
        }
      return;
    }
    auto number = [](const std::string& w, double& v) {
      char* end = nullptr;
      v = std::strtod(w.c_str(), &end);
      return end && *end == 0 && !w.empty();
    };
    for (const Element& e : elems)
      for (std::uintmax_t k = 0; k < e.count; ++k) {
        ++n;
        if (!std::getline(in, line))
          fail(path, "the PLY body ends after " + std::to_string(k) + " of the " + std::to_string(e.count) + " '" + e.name +
                         "' elements the header announces");
        const std::string at = "line " + std::to_string(n + 1) + " ('" + e.name + "' " + std::to_string(k) + ")";
        std::istringstream ls(line);
        std::vector<std::string> t;
        for (std::string w; ls >> w;) t.push_back(w);
        std::size_t i = 0;
        for (bool is_list : e.list) {
          double v = 0;
          if (i >= t.size() || !number(t[i], v)) fail(path, at + ": expected a number for each property");
          ++i;
          if (!is_list) continue;
          if (!(v >= 0 && v <= 255 && v == std::floor(v))) fail(path, at + ": a list's count must be 0-255");
          for (int q = 0; q < static_cast<int>(v); ++q, ++i) {
            double x = 0;
            if (i >= t.size() || !number(t[i], x)) fail(path, at + ": the list is shorter than its count");
            if (e.name == "face" && !(x >= 0 && x < double(vertices) && x == std::floor(x)))
              fail(path, at + ": vertex index " + t[i] + " is not one of the " + std::to_string(vertices) + " vertices");
          }
        }
        if (i != t.size()) fail(path, at + ": " + std::to_string(t.size()) + " numbers where the header asks for " + std::to_string(i));
      }
  }
  // OFF: an optional keyword (OFF, COFF, NOFF, ...), comments after '#', then vertex, face, edge counts
  const char* what[] = {"vertices", "faces", "edges"};
  int k = 0;
  for (int n = 0; n < 10000 && k < 3 && std::getline(in, line); ++n) {
    line = line.substr(0, line.find('#'));
    std::istringstream ls(line);
    std::string tok;
    while (k < 3 && ls >> tok) {
      if (k == 0 && tok.find("OFF") != std::string::npos && !std::isdigit(static_cast<unsigned char>(tok[0]))) {
        // The keyword; assimp reads what follows it in the same token as the vertex count ("OFF666..." was
        // 13 GB of vertices: found by tools/fuzz.sh, tests/fuzz/regressions/off_count_in_keyword.off)
        tok = tok.substr(tok.find("OFF") + 3);
        if (tok.empty()) continue;
      }
      if (too_many(tok)) refuse(what[k], tok);
      ++k;
    }
  }
}

void precheck_binary_stl(const std::string& path, std::uintmax_t size) {
  if (size < kStlHeaderBytes) {
    std::ostringstream m;
    m << "truncated binary STL: " << size << " bytes, shorter than the " << kStlHeaderBytes
      << "-byte header";
    fail(path, m.str());
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open the file for reading");
  std::vector<unsigned char> header(kStlHeaderBytes);
  in.read(reinterpret_cast<char*>(header.data()), std::streamsize(header.size()));
  if (!in) fail(path, "cannot read the binary STL header");
  const std::uint32_t n = read_u32_le(header.data() + 80);
  const std::uintmax_t expected = kStlHeaderBytes + kStlTriangleBytes * std::uintmax_t(n);
  if (size < expected) {
    std::ostringstream m;
    m << "truncated binary STL: the header announces " << n << " triangles (" << expected
      << " bytes) but the file has " << size << " bytes (" << (size - kStlHeaderBytes) / kStlTriangleBytes
      << " complete triangles)";
    fail(path, m.str());
  }
  if (n == 0) fail(path, "empty mesh: the binary STL header announces 0 triangles");
  // Bytes after the announced triangles are ignored (as assimp does); some exporters pad files.

  // Non-finite coordinates, named by triangle and corner (file order).
  std::vector<unsigned char> tri(kStlTriangleBytes);
  for (std::uint32_t t = 0; t < n; ++t) {
    in.read(reinterpret_cast<char*>(tri.data()), std::streamsize(tri.size()));
    if (!in) fail(path, "read error in the binary STL triangle data");
    for (int k = 0; k < 3; ++k) {
      const unsigned char* p = tri.data() + 12 + 12 * k;
      const float x = read_f32_le(p), y = read_f32_le(p + 4), z = read_f32_le(p + 8);
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
        std::ostringstream m;
        m << "non-finite coordinates: vertex " << k << " of triangle " << t << " is "
          << fmt_coords(x, y, z);
        fail(path, m.str());
      }
    }
  }
}

// Exact-position key for the weld across meshes (-0 and +0 are made equal by adding 0.0).
struct PosKey {
  double x, y, z;
  bool operator==(const PosKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct PosKeyHash {
  std::size_t operator()(const PosKey& k) const {
    std::hash<double> h;
    std::size_t s = h(k.x);
    s ^= h(k.y) + 0x9e3779b97f4a7c15ULL + (s << 6) + (s >> 2);
    s ^= h(k.z) + 0x9e3779b97f4a7c15ULL + (s << 6) + (s >> 2);
    return s;
  }
};

// Transform of a point by an assimp node matrix, in double.
Vec3 transform_point(const aiMatrix4x4& m, const aiVector3D& p) {
  const double x = p.x, y = p.y, z = p.z;
  return {m.a1 * x + m.a2 * y + m.a3 * z + m.a4, m.b1 * x + m.b2 * y + m.b3 * z + m.b4,
          m.c1 * x + m.c2 * y + m.c3 * z + m.c4};
}

}  // namespace

void apply_placement(TriMesh& mesh, const MeshPlacement& placement) {
  const std::string name = mesh.source.empty() ? std::string("mesh") : mesh.source;
  if (!std::isfinite(placement.scale) || placement.scale <= 0) {
    std::ostringstream m;
    m << "invalid placement: scale " << placement.scale << " must be finite and > 0";
    fail(name, m.str());
  }
  const Quat& q = placement.rotation;
  const double qn = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  const Vec3& t = placement.translation_m;
  if (!std::isfinite(qn) || qn == 0 || !std::isfinite(t.x) || !std::isfinite(t.y) ||
      !std::isfinite(t.z))
    fail(name, "invalid placement: rotation must be a finite non-zero quaternion and the translation finite");
  const Quat worldFromFile = q.normalized();
  for (Vec3& p : mesh.vertices) p = worldFromFile.rotate(placement.scale * p) + t;
}

TriMesh load_mesh(const std::string& path, const MeshPlacement& placement) {
  // File-system level checks
  // A regular file of bounded size before anyone opens it (assimp reads the path itself): a FIFO would
  // block, a device would be read for ever
  std::uintmax_t size = 0;
  try {
    size = check_input_file(path, "mesh file", kMaxMeshFileBytes);
  } catch (const InputFileError& e) {
    throw MeshError(e.what());
  }
  if (size == 0) fail(path, "empty file (0 bytes)");

  // STL: decide ASCII or binary ourselves; check binary STL size and coordinates before assimp
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".stl") {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(path, "cannot open the file for reading");
    std::vector<unsigned char> head(std::size_t(std::min<std::uintmax_t>(size, 1024)));
    in.read(reinterpret_cast<char*>(head.data()), std::streamsize(head.size()));
    if (!in) fail(path, "cannot read the file");
    if (!is_ascii_stl(head, size)) precheck_binary_stl(path, size);
  }
  if (ext == ".off" || ext == ".ply") precheck_counts(path, size, ext == ".ply");

  // Read with assimp: triangulate, drop points and lines, drop normals/uvs/colours. No
  // aiProcess_JoinIdenticalVertices: its epsilon is absolute, in file units, and applied unevenly (seen
  // with assimp 5.2.5 on an ASCII STL: corners 3e-6 apart were merged, 1e-6 apart were not), a silent
  // tolerance that could collapse fine features. The exact weld below merges what STL/OBJ/PLY repeat;
  // check_and_repair welds with a reported, relative tolerance.
  Assimp::Importer imp;
  imp.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                                                     aiComponent_COLORS | aiComponent_TEXCOORDS);
  imp.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // ValidateDataStructure: assimp checks what its importer built (face counts, indices in range)
  // before the other steps use it, and refuses a broken scene with a message.
  const aiScene* scene = nullptr;
  try {
    scene = imp.ReadFile(path, aiProcess_ValidateDataStructure | aiProcess_Triangulate | aiProcess_RemoveComponent |
                                   aiProcess_SortByPType);
  } catch (const AssimpAssertion& e) {
    fail(path, std::string("unreadable mesh: assimp gave up on it (") + e.what() + ")");
  }
  if (!scene) fail(path, std::string("unreadable or unknown mesh format: ") + imp.GetErrorString());

  // Non-finite coordinates (before welding, so that the index is the file's corner index)
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* am = scene->mMeshes[mi];
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D& p = am->mVertices[v];
      if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) continue;
      std::ostringstream m;
      m << "non-finite coordinates: vertex " << v;
      if (scene->mNumMeshes > 1) m << " of mesh " << mi;
      for (unsigned f = 0; f < am->mNumFaces; ++f) {
        const aiFace& face = am->mFaces[f];
        if (std::find(face.mIndices, face.mIndices + face.mNumIndices, v) != face.mIndices + face.mNumIndices) {
          m << " (a corner of triangle " << f << ")";
          break;
        }
      }
      m << " is " << fmt_coords(p.x, p.y, p.z);
      fail(path, m.str());
    }
  }

  // Merge the triangles of every mesh referenced by the node tree, node transforms applied, with an
  // exact weld of coincident vertices across meshes
  TriMesh mesh;
  mesh.source = path;
  std::unordered_map<PosKey, int, PosKeyHash> index_of;
  std::function<void(const aiNode*, const aiMatrix4x4&)> visit = [&](const aiNode* node,
                                                                      const aiMatrix4x4& parent) {
    const aiMatrix4x4 fileFromNode = parent * node->mTransformation;
    for (unsigned k = 0; k < node->mNumMeshes; ++k) {
      const aiMesh* am = scene->mMeshes[node->mMeshes[k]];
      std::vector<int> local(am->mNumVertices);
      for (unsigned v = 0; v < am->mNumVertices; ++v) {
        const Vec3 p = transform_point(fileFromNode, am->mVertices[v]);
        const PosKey key{p.x + 0.0, p.y + 0.0, p.z + 0.0};
        auto it = index_of.find(key);
        if (it == index_of.end()) {
          it = index_of.emplace(key, int(mesh.vertices.size())).first;
          mesh.vertices.push_back(p);
        }
        local[v] = it->second;
      }
      for (unsigned f = 0; f < am->mNumFaces; ++f) {
        const aiFace& face = am->mFaces[f];
        if (face.mNumIndices != 3) continue;  // points/lines left by SortByPType (none expected)
        mesh.triangles.push_back({local[face.mIndices[0]], local[face.mIndices[1]], local[face.mIndices[2]]});
      }
    }
    for (unsigned c = 0; c < node->mNumChildren; ++c) visit(node->mChildren[c], fileFromNode);
  };
  if (scene->mRootNode) visit(scene->mRootNode, aiMatrix4x4());
  if (mesh.triangles.empty()) fail(path, "empty mesh: no triangles");

  // Non-finite after node transforms (a broken transform in the file)
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Vec3& p = mesh.vertices[v];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      fail(path, "non-finite coordinates after applying the file's node transforms: vertex " +
                     std::to_string(v) + " is " + fmt_coords(p.x, p.y, p.z));
  }

  apply_placement(mesh, placement);
  return mesh;
}

void save_stl(const TriMesh& mesh, const std::string& path) {
  if (mesh.triangles.size() > std::numeric_limits<std::uint32_t>::max())
    fail(path, "too many triangles for binary STL");
  const int nv = int(mesh.vertices.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (int i : mesh.triangles[t])
      if (i < 0 || i >= nv)
        fail(path, "cannot write: triangle " + std::to_string(t) + " refers to vertex " + std::to_string(i) +
                       " but the mesh has " + std::to_string(nv) + " vertices");
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    const Vec3& p = mesh.vertices[v];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      fail(path, "cannot write: vertex " + std::to_string(v) + " is " + fmt_coords(p.x, p.y, p.z));
  }

  // Little-endian encoders
  std::vector<unsigned char> buf;
  buf.reserve(kStlHeaderBytes + kStlTriangleBytes * mesh.triangles.size());
  auto put_u32 = [&buf](std::uint32_t u) {
    for (int k = 0; k < 4; ++k) buf.push_back((u >> (8 * k)) & 0xffu);
  };
  auto put_f32 = [&put_u32](double d) {
    const float f = float(d);
    std::uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    put_u32(u);
  };

  // Header: 80 bytes of text (not starting with "solid", which some readers take for ASCII STL)
  std::string header = "tiledem binary STL";
  header.resize(80, ' ');
  buf.insert(buf.end(), header.begin(), header.end());
  put_u32(std::uint32_t(mesh.triangles.size()));
  for (const auto& t : mesh.triangles) {
    const Vec3 &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    const Vec3 n = normalized(cross(b - a, c - a));
    put_f32(n.x), put_f32(n.y), put_f32(n.z);
    for (const Vec3* p : {&a, &b, &c}) put_f32(p->x), put_f32(p->y), put_f32(p->z);
    buf.push_back(0), buf.push_back(0);  // attribute byte count
  }

  // Write to path.tmp, then rename onto path
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) fail(path, "cannot open " + tmp + " for writing");
    out.write(reinterpret_cast<const char*>(buf.data()), std::streamsize(buf.size()));
    out.close();
    if (!out) {
      std::remove(tmp.c_str());
      fail(path, "write error on " + tmp);
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::remove(tmp.c_str());
    fail(path, "cannot rename " + tmp + " onto it: " + ec.message());
  }
}

}  // namespace tiledem
