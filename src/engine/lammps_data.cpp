#include "lammps_data.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <unordered_map>

namespace tiledem {

namespace {

std::string strip_comment(const std::string& s, std::string* comment = nullptr) {
  std::size_t h = s.find('#');
  if (comment) *comment = h == std::string::npos ? "" : s.substr(h + 1);
  return h == std::string::npos ? s : s.substr(0, h);
}

std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> w;
  std::string t;
  while (in >> t) w.push_back(t);
  return w;
}

std::string trim(const std::string& s) {
  std::size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

}  // namespace

LammpsData read_lammps_data(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DataFileError(path + ": cannot open the data file");
  LammpsData d;
  int line_no = 0;
  auto fail = [&](const std::string& what) -> DataFileError {
    return DataFileError(path + ":" + std::to_string(line_no) + ": " + what);
  };
  auto number = [&](const std::string& s, const char* what) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size() || !std::isfinite(v)) throw fail(std::string(what) + " '" + s + "' is not a finite number");
    return v;
  };
  auto integer = [&](const std::string& s, const char* what) {
    std::size_t used = 0;
    long long v = 0;
    try {
      v = std::stoll(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size()) throw fail(std::string(what) + " '" + s + "' is not an integer");
    return v;
  };

  std::string line;
  // The first line is the title; the header runs to the first section keyword.
  if (!std::getline(in, line)) throw DataFileError(path + ":1: empty file");
  line_no = 1;
  long long n_atoms = -1;
  bool box[3] = {false, false, false};
  enum class Sec { header, atoms, velocities } sec = Sec::header;
  std::unordered_map<std::int64_t, std::size_t> index;
  std::int64_t velocities_read = 0;
  bool atoms_seen = false, velocities_seen = false;
  while (std::getline(in, line)) {
    ++line_no;
    std::string comment;
    const std::string body = trim(strip_comment(line, &comment));
    if (body.empty()) continue;
    const std::vector<std::string> w = words(body);
    // Section keywords
    if (w.size() == 1 && (w[0] == "Atoms" || w[0] == "Velocities")) {
      if (n_atoms < 0) throw fail("section '" + w[0] + "' before the 'N atoms' header line");
      for (int k = 0; k < 3; ++k)
        if (!box[k]) {
          const std::string a(1, "xyz"[k]);
          throw fail("section '" + w[0] + "' before the box line 'lo hi " + a + "lo " + a + "hi'");
        }
      if (w[0] == "Atoms") {
        if (atoms_seen) throw fail("a second 'Atoms' section");
        const std::string style = trim(comment);
        if (!style.empty() && style != "sphere")
          throw fail("'Atoms # " + style + "': only atom_style sphere is read (id type diameter density x y z)");
        atoms_seen = true;
        sec = Sec::atoms;
      } else {
        if (!atoms_seen) throw fail("'Velocities' before 'Atoms'");
        if (velocities_seen) throw fail("a second 'Velocities' section");
        velocities_seen = true;
        sec = Sec::velocities;
      }
      continue;
    }
    if (!w.empty() && std::isalpha((unsigned char)w[0][0]))
      throw fail("unknown section '" + body + "' (read: Atoms # sphere, Velocities)");
    if (sec == Sec::header) {
      if (w.size() == 2 && w[1] == "atoms") {
        n_atoms = integer(w[0], "atom count");
        if (n_atoms < 0) throw fail("negative atom count");
      } else if (w.size() == 3 && w[1] == "atom" && w[2] == "types") {
        long long t = integer(w[0], "atom type count");
        if (t < 1) throw fail("atom type count must be >= 1");
        d.atom_types = (int)t;
      } else if (w.size() == 4 && w[2].size() == 3 && w[3].size() == 3 && w[2].substr(1) == "lo" &&
                 w[3].substr(1) == "hi" && w[2][0] == w[3][0] && (w[2][0] >= 'x' && w[2][0] <= 'z')) {
        const int k = w[2][0] - 'x';
        const double lo = number(w[0], "box bound"), hi = number(w[1], "box bound");
        if (!(hi > lo)) throw fail("box " + w[2] + " " + w[3] + ": hi must be above lo");
        (k == 0 ? d.lo.x : k == 1 ? d.lo.y : d.lo.z) = lo;
        (k == 0 ? d.hi.x : k == 1 ? d.hi.y : d.hi.z) = hi;
        box[k] = true;
      } else if (w.size() == 6 && w[3] == "xy") {
        throw fail("a triclinic box (xy xz yz) is not read");
      } else {
        throw fail("unknown header line '" + body + "'");
      }
      continue;
    }
    if (sec == Sec::atoms) {
      if (w.size() != 7 && w.size() != 10)
        throw fail("an atom_style sphere line has 7 or 10 columns (id type diameter density x y z [ix iy iz]), this one " +
                   std::to_string(w.size()));
      DataAtom a;
      a.id = integer(w[0], "atom id");
      long long t = integer(w[1], "atom type");
      if (t < 1 || t > d.atom_types) throw fail("atom type " + w[1] + " outside 1.." + std::to_string(d.atom_types));
      a.type = (int)t;
      a.diameter = number(w[2], "diameter");
      a.density = number(w[3], "density");
      if (!(a.diameter > 0)) throw fail("diameter " + w[2] + " m must be > 0 (a point particle is not a granule)");
      if (!(a.density > 0)) throw fail("density " + w[3] + " kg/m^3 must be > 0");
      a.x = {number(w[4], "x"), number(w[5], "y"), number(w[6], "z")};
      if (w.size() == 10)
        for (int k = 7; k < 10; ++k)
          if (integer(w[k], "image flag") != 0) throw fail("image flag " + w[k] + ": periodic images are not read");
      if (a.x.x < d.lo.x || a.x.x > d.hi.x || a.x.y < d.lo.y || a.x.y > d.hi.y || a.x.z < d.lo.z || a.x.z > d.hi.z)
        throw fail("atom " + w[0] + " lies outside the box");
      if (!index.emplace(a.id, d.atoms.size()).second) throw fail("atom id " + w[0] + " appears twice");
      if ((long long)d.atoms.size() >= n_atoms)
        throw fail("more atom lines than the " + std::to_string(n_atoms) + " atoms of the header");
      d.atoms.push_back(a);
      continue;
    }
    // Velocities
    if (w.size() != 7) throw fail("a Velocities line of atom_style sphere has 7 columns (id vx vy vz wx wy wz), this one " + std::to_string(w.size()));
    const std::int64_t id = integer(w[0], "atom id");
    auto it = index.find(id);
    if (it == index.end()) throw fail("velocity of atom id " + w[0] + ", which is not in the Atoms section");
    DataAtom& a = d.atoms[it->second];
    a.v = {number(w[1], "vx"), number(w[2], "vy"), number(w[3], "vz")};
    a.w = {number(w[4], "wx"), number(w[5], "wy"), number(w[6], "wz")};
    ++velocities_read;
  }
  if (!atoms_seen) throw DataFileError(path + ":" + std::to_string(line_no) + ": no 'Atoms' section");
  if ((long long)d.atoms.size() != n_atoms)
    throw DataFileError(path + ":" + std::to_string(line_no) + ": the header says " + std::to_string(n_atoms) +
                        " atoms, the Atoms section has " + std::to_string(d.atoms.size()));
  if (velocities_seen && velocities_read != n_atoms)
    throw DataFileError(path + ":" + std::to_string(line_no) + ": the Velocities section has " +
                        std::to_string(velocities_read) + " lines for " + std::to_string(n_atoms) + " atoms");
  d.has_velocities = velocities_seen;
  return d;
}

void write_lammps_data(const std::string& path, const LammpsData& d, const std::string& title) {
  std::ofstream out(path);
  if (!out) throw DataFileError(path + ": cannot write the data file");
  char b[512];
  out << title << "\n\n" << d.atoms.size() << " atoms\n" << d.atom_types << " atom types\n\n";
  std::snprintf(b, sizeof b, "%.17g %.17g xlo xhi\n%.17g %.17g ylo yhi\n%.17g %.17g zlo zhi\n\n", d.lo.x, d.hi.x,
                d.lo.y, d.hi.y, d.lo.z, d.hi.z);
  out << b << "Atoms # sphere\n\n";
  for (const DataAtom& a : d.atoms) {
    std::snprintf(b, sizeof b, "%lld %d %.17g %.17g %.17g %.17g %.17g\n", (long long)a.id, a.type, a.diameter,
                  a.density, a.x.x, a.x.y, a.x.z);
    out << b;
  }
  if (d.has_velocities) {
    out << "\nVelocities\n\n";
    for (const DataAtom& a : d.atoms) {
      std::snprintf(b, sizeof b, "%lld %.17g %.17g %.17g %.17g %.17g %.17g\n", (long long)a.id, a.v.x, a.v.y, a.v.z,
                    a.w.x, a.w.y, a.w.z);
      out << b;
    }
  }
  out.flush();
  if (!out) throw DataFileError(path + ": write failed");
}

}  // namespace tiledem
