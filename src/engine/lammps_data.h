// LAMMPS data files of atom_style sphere (the format of LAMMPS's read_data / write_data), so that
// tiledem bench and LAMMPS can start from the same granules. What is read: the header counts
// ("N atoms", "N atom types"), the box ("lo hi xlo xhi", the same for y and z), the "Atoms" section
// (comment "# sphere" or none) with lines "id type diameter density x y z [ix iy iz]" and the optional
// "Velocities" section with "id vx vy vz wx wy wz". SI units (LAMMPS `units si`): m, kg/m^3, m/s,
// rad/s. A malformed file is refused with "file:line: what is wrong".
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "vec3.h"

namespace tiledem {

class DataFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DataAtom {
  std::int64_t id = 0;
  int type = 1;
  double diameter = 0;   // m
  double density = 0;    // kg/m^3
  Vec3 x;                // m
  Vec3 v, w;             // m/s, rad/s (zero when the file has no Velocities section)
};

struct LammpsData {
  Vec3 lo, hi;            // box bounds, m
  int atom_types = 1;
  std::vector<DataAtom> atoms;  // in file order
  bool has_velocities = false;
};

LammpsData read_lammps_data(const std::string& path);
// Writes every number with 17 significant digits, so that reading the file back gives the same doubles.
void write_lammps_data(const std::string& path, const LammpsData& d, const std::string& title);

}  // namespace tiledem
