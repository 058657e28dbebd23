#include "vtk_writer.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>

#include "atomic_file.h"
#include "schema.h"

namespace tiledem {

static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");

namespace {

namespace fs = std::filesystem;

bool host_is_little_endian() {
  const std::uint16_t one = 1;
  unsigned char b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

// Shortest text that reads back to the same double.
std::string exact(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// One data array of the appended block: its XML attributes and a function that streams its bytes.
struct Array {
  std::string type;  // Float64, Int32, Int64, UInt8, String
  std::string name;
  int components = 1;
  std::size_t tuples = 0;
  std::size_t bytes = 0;
  std::function<void(AtomicFileWriter&)> emit;
};

// Appended arrays are written in chunks of this many bytes at most.
constexpr std::size_t kChunk = 1 << 20;

template <class T>
Array span_array(std::string type, std::string name, int comps, const T* data, std::size_t n) {
  Array a{std::move(type), std::move(name), comps, n, n * sizeof(T), {}};
  a.emit = [data, n](AtomicFileWriter& w) {
    w.write(std::string_view(reinterpret_cast<const char*>(data), n * sizeof(T)));
  };
  return a;
}

// An array of n values of T made by f(i), written chunk by chunk.
template <class T, class F>
Array generated_array(std::string type, std::string name, std::size_t n, F f) {
  Array a{std::move(type), std::move(name), 1, n, n * sizeof(T), {}};
  a.emit = [n, f](AtomicFileWriter& w) {
    std::vector<T> buf;
    buf.reserve(std::min(n, kChunk / sizeof(T)));
    for (std::size_t i = 0; i < n; ++i) {
      buf.push_back(f(i));
      if (buf.size() * sizeof(T) >= kChunk || i + 1 == n) {
        w.write(std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size() * sizeof(T)));
        buf.clear();
      }
    }
  };
  return a;
}

// VTK string arrays: each string's bytes followed by a 0 byte.
Array string_array(std::string name, const std::vector<std::string>& strings) {
  std::string blob;
  for (const std::string& s : strings) blob += s + '\0';
  Array a{"String", std::move(name), 1, strings.size(), blob.size(), {}};
  a.emit = [blob](AtomicFileWriter& w) { w.write(blob); };
  return a;
}

struct Section {
  std::string tag;         // PointData, CellData, FieldData, Points, Verts, Polys
  std::string attributes;  // e.g. Scalars="radius"
  std::vector<Array> arrays;
};

// Write a PolyData file: the XML header with offsets, then the appended raw block.
void write_polydata(const std::string& path, std::size_t points, std::size_t verts, std::size_t polys,
                    std::vector<Section>& sections) {
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\"?>\n"
      << "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\""
      << (host_is_little_endian() ? "LittleEndian" : "BigEndian") << "\" header_type=\"UInt64\">\n"
      << "  <PolyData>\n";
  std::uint64_t offset = 0;
  auto array_xml = [&](const Array& a, const std::string& indent, bool field) {
    xml << indent << "<DataArray type=\"" << a.type << "\"";
    if (!a.name.empty()) xml << " Name=\"" << xml_escape(a.name) << "\"";
    if (a.components != 1) xml << " NumberOfComponents=\"" << a.components << "\"";
    if (field) xml << " NumberOfTuples=\"" << a.tuples << "\"";
    xml << " format=\"appended\" offset=\"" << offset << "\"/>\n";
    offset += sizeof(std::uint64_t) + a.bytes;
  };
  for (Section& s : sections)
    if (s.tag == "FieldData") {
      xml << "    <FieldData>\n";
      for (const Array& a : s.arrays) array_xml(a, "      ", true);
      xml << "    </FieldData>\n";
    }
  xml << "    <Piece NumberOfPoints=\"" << points << "\" NumberOfVerts=\"" << verts
      << "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"" << polys << "\">\n";
  for (Section& s : sections) {
    if (s.tag == "FieldData") continue;
    xml << "      <" << s.tag << (s.attributes.empty() ? "" : " " + s.attributes) << ">\n";
    for (const Array& a : s.arrays) array_xml(a, "        ", false);
    xml << "      </" << s.tag << ">\n";
  }
  xml << "    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _";

  AtomicFileWriter w(path);
  w.write(xml.str());
  auto emit_all = [&](bool field) {
    for (Section& s : sections)
      if ((s.tag == "FieldData") == field)
        for (const Array& a : s.arrays) {
          std::uint64_t n = a.bytes;
          w.write(std::string_view(reinterpret_cast<const char*>(&n), sizeof n));
          a.emit(w);
        }
  };
  emit_all(true);   // field data first: that is the order of the offsets above
  emit_all(false);
  w.write("\n  </AppendedData>\n</VTKFile>\n");
  w.commit();
}

// Cells of one point each (0..n-1), or of `per_cell` points.
void add_cells(Section& s, std::size_t cells, std::size_t per_cell, std::function<std::int64_t(std::size_t)> conn) {
  s.arrays.push_back(generated_array<std::int64_t>("Int64", "connectivity", cells * per_cell, std::move(conn)));
  s.arrays.push_back(generated_array<std::int64_t>("Int64", "offsets", cells, [per_cell](std::size_t i) {
    return static_cast<std::int64_t>((i + 1) * per_cell);
  }));
}

}  // namespace

std::string xml_escape(const std::string& s) {
  std::string r;
  for (char c : s) {
    switch (c) {
      case '&': r += "&amp;"; break;
      case '<': r += "&lt;"; break;
      case '>': r += "&gt;"; break;
      case '"': r += "&quot;"; break;
      case '\'': r += "&apos;"; break;
      default: r += c;
    }
  }
  return r;
}

// ---- Granules ------------------------------------------------------------------------------------

void write_granules_vtp(const std::string& path, const Particles& p, double time_s,
                        const std::vector<std::string>& material_names) {
  const std::size_t n = p.size();

  // Every per-granule array must match the count (coordination and size class may be absent)
  auto check = [&](std::size_t size, const char* name, bool optional) {
    if (size != n && !(optional && size == 0))
      throw OutputError("cannot write '" + path + "': granule array `" + name + "` has " + std::to_string(size) +
                        " entries for " + std::to_string(n) + " granules");
  };
  check(p.v.size(), "v", false);
  check(p.w.size(), "w", false);
  check(p.radius.size(), "radius", false);
  check(p.material.size(), "material", false);
  check(p.id.size(), "id", false);
  check(p.size_class.size(), "size_class", true);
  check(p.coordination.size(), "coordination", true);

  std::vector<Section> sections;
  Section field{"FieldData", "", {}};
  field.arrays.push_back(generated_array<double>("Float64", "TimeValue", 1, [time_s](std::size_t) { return time_s; }));
  field.arrays.back().tuples = 1;
  field.arrays.push_back(string_array("material_names", material_names));
  sections.push_back(std::move(field));

  // `diameter` is the active scalar: ParaView colours the granules by size without a choice
  Section pd{"PointData", "Scalars=\"diameter\" Vectors=\"velocity\"", {}};
  pd.arrays.push_back(span_array("Float64", "radius", 1, p.radius.data(), n));
  pd.arrays.push_back(generated_array<double>("Float64", "diameter", n, [r = p.radius.data()](std::size_t i) { return 2 * r[i]; }));
  pd.arrays.push_back(span_array("Float64", "velocity", 3, reinterpret_cast<const double*>(p.v.data()), 3 * n));
  pd.arrays.back().tuples = n;
  pd.arrays.push_back(span_array("Float64", "angular_velocity", 3, reinterpret_cast<const double*>(p.w.data()), 3 * n));
  pd.arrays.back().tuples = n;
  auto int32_or_zero = [n](const std::vector<std::int32_t>& v, const char* name) {
    if (v.empty()) return generated_array<std::int32_t>("Int32", name, n, [](std::size_t) { return 0; });
    return span_array("Int32", name, 1, v.data(), n);
  };
  pd.arrays.push_back(int32_or_zero(p.size_class, "size_class"));
  pd.arrays.push_back(int32_or_zero(p.coordination, "coordination"));
  pd.arrays.push_back(span_array("Int64", "id", 1, p.id.data(), n));
  pd.arrays.push_back(span_array("Int32", "material", 1, p.material.data(), n));
  sections.push_back(std::move(pd));

  Section pts{"Points", "", {}};
  pts.arrays.push_back(span_array("Float64", "", 3, reinterpret_cast<const double*>(p.x.data()), 3 * n));
  sections.push_back(std::move(pts));

  Section verts{"Verts", "", {}};
  add_cells(verts, n, 1, [](std::size_t i) { return static_cast<std::int64_t>(i); });
  sections.push_back(std::move(verts));

  write_polydata(path, n, n, 0, sections);
}

// ---- Surfaces ------------------------------------------------------------------------------------

void write_surfaces_vtp(const std::string& path, const std::vector<SurfaceMesh>& surfaces, double time_s) {
  // Concatenate the surfaces, checking their indices
  std::vector<Vec3> points;
  std::vector<std::int64_t> conn;
  std::vector<std::int32_t> wall;
  std::vector<std::string> names;
  for (std::size_t s = 0; s < surfaces.size(); ++s) {
    const SurfaceMesh& m = surfaces[s];
    const std::int64_t base = static_cast<std::int64_t>(points.size());
    for (const auto& t : m.triangles) {
      for (int k : t) {
        if (k < 0 || static_cast<std::size_t>(k) >= m.vertices.size())
          throw OutputError("cannot write '" + path + "': surface `" + m.name + "` has a triangle with vertex " +
                            std::to_string(k) + " of " + std::to_string(m.vertices.size()));
        conn.push_back(base + k);
      }
      wall.push_back(static_cast<std::int32_t>(s));
    }
    points.insert(points.end(), m.vertices.begin(), m.vertices.end());
    names.push_back(m.name);
  }
  const std::size_t tris = wall.size();

  std::vector<Section> sections;
  Section field{"FieldData", "", {}};
  field.arrays.push_back(generated_array<double>("Float64", "TimeValue", 1, [time_s](std::size_t) { return time_s; }));
  field.arrays.push_back(string_array("wall_names", names));
  sections.push_back(std::move(field));

  Section cd{"CellData", "Scalars=\"wall\"", {}};
  cd.arrays.push_back(span_array("Int32", "wall", 1, wall.data(), tris));
  sections.push_back(std::move(cd));

  Section pts{"Points", "", {}};
  pts.arrays.push_back(span_array("Float64", "", 3, reinterpret_cast<const double*>(points.data()), 3 * points.size()));
  sections.push_back(std::move(pts));

  Section polys{"Polys", "", {}};
  add_cells(polys, tris, 3, [&conn](std::size_t i) { return conn[i]; });
  sections.push_back(std::move(polys));

  write_polydata(path, points.size(), 0, tris, sections);
}

SurfaceMesh box_surface(const std::string& name, const Vec3& lo, const Vec3& hi, bool open_top) {
  SurfaceMesh m;
  m.name = name;
  // Corner k has x from bit 0, y from bit 1, z from bit 2
  for (int k = 0; k < 8; ++k) m.vertices.push_back({k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z});
  // Faces as quads, counter-clockwise seen from inside the box (normals point inwards)
  const int quads[6][4] = {{0, 1, 3, 2},   // -z (floor): normal +z
                           {4, 6, 7, 5},   // +z (lid): normal -z
                           {0, 4, 5, 1},   // -y: normal +y
                           {2, 3, 7, 6},   // +y: normal -y
                           {0, 2, 6, 4},   // -x: normal +x
                           {1, 5, 7, 3}};  // +x: normal -x
  for (int f = 0; f < 6; ++f) {
    if (open_top && f == 1) continue;
    const int* q = quads[f];
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

SurfaceMesh plane_patch(const std::string& name, const Vec3& point, const Vec3& normal, double half_size_m) {
  // Two in-plane unit vectors u, v with u x v = n
  const Vec3 n = normalized(normal);
  const Vec3 helper = std::abs(n.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  const Vec3 u = normalized(cross(helper, n));
  const Vec3 v = cross(n, u);
  SurfaceMesh m;
  m.name = name;
  const double h = half_size_m;
  m.vertices = {point - h * u - h * v, point + h * u - h * v, point + h * u + h * v, point - h * u + h * v};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

SurfaceMesh to_world(SurfaceMesh surface, const RigidState& world_from_wall) {
  for (Vec3& p : surface.vertices) p = world_from_wall.to_world(p);
  return surface;
}

// ---- PVD collections -----------------------------------------------------------------------------

namespace {

std::string xml_unescape(const std::string& s) {
  static const std::pair<const char*, char> table[] = {{"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
  std::string r;
  for (std::size_t i = 0; i < s.size();) {
    bool done = false;
    for (const auto& [ent, c] : table) {
      std::size_t len = std::strlen(ent);
      if (s.compare(i, len, ent) == 0) {
        r += c, i += len, done = true;
        break;
      }
    }
    if (!done) r += s[i++];
  }
  return r;
}

// The value of attribute `name` in one XML start tag, or nullopt.
std::optional<std::string> attribute(const std::string& tag, const std::string& name) {
  std::size_t pos = 0;
  while ((pos = tag.find(name + "=\"", pos)) != std::string::npos) {
    if (pos == 0 || std::isspace(static_cast<unsigned char>(tag[pos - 1]))) {
      std::size_t start = pos + name.size() + 2, end = tag.find('"', start);
      if (end == std::string::npos) return std::nullopt;
      return xml_unescape(tag.substr(start, end - start));
    }
    pos += name.size();
  }
  return std::nullopt;
}

}  // namespace

PvdCollection::PvdCollection(std::string path, bool keep_existing) : path_(std::move(path)) {
  if (!keep_existing || !fs::exists(path_)) return;
  std::ifstream in(path_, std::ios::binary);
  if (!in) throw OutputError("cannot read '" + path_ + "'");
  std::ostringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  if (s.find("type=\"Collection\"") == std::string::npos)
    throw OutputError("'" + path_ + "' is not a .pvd collection");
  for (std::size_t pos = 0; (pos = s.find("<DataSet", pos)) != std::string::npos;) {
    std::size_t end = s.find('>', pos);
    if (end == std::string::npos) throw OutputError("'" + path_ + "' is truncated");
    const std::string tag = s.substr(pos, end - pos);
    auto t = attribute(tag, "timestep"), f = attribute(tag, "file"), p = attribute(tag, "part");
    if (!t || !f) throw OutputError("'" + path_ + "': a DataSet without timestep or file");
    Entry e;
    if (!parse_number(*t, e.time_s)) throw OutputError("'" + path_ + "': bad timestep '" + *t + "'");
    e.file = *f;
    e.part = p ? std::atoi(p->c_str()) : 0;
    entries_.push_back(e);
    pos = end;
  }
}

void PvdCollection::add(double time_s, const std::string& dataset_path, int part) {
  fs::path file(dataset_path);
  if (file.is_absolute()) {
    fs::path folder = fs::absolute(fs::path(path_)).parent_path();
    file = file.lexically_relative(folder);
  }
  entries_.push_back({time_s, file.generic_string(), part});
  write();
}

void PvdCollection::drop_after(double time_s) {
  entries_.erase(std::remove_if(entries_.begin(), entries_.end(), [time_s](const Entry& e) { return e.time_s > time_s; }),
                 entries_.end());
  write();
}

void PvdCollection::keep_first(std::size_t n) {
  if (entries_.size() > n) entries_.resize(n);
  write();
}

void PvdCollection::write() const {
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\"?>\n"
      << "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\""
      << (host_is_little_endian() ? "LittleEndian" : "BigEndian") << "\">\n  <Collection>\n";
  for (const Entry& e : entries_)
    xml << "    <DataSet timestep=\"" << exact(e.time_s) << "\" group=\"\" part=\"" << e.part << "\" file=\""
        << xml_escape(e.file) << "\"/>\n";
  xml << "  </Collection>\n</VTKFile>\n";
  write_file_atomic(path_, xml.str());
}

}  // namespace tiledem
