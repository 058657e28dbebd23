// Triangle meshes: indexed triangles in a body frame (m). Loading goes through assimp (mesh_io.cpp);
// checking and repair through CGAL (mesh_check.h); distance fields through OpenVDB (distance_field.h).
#pragma once
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "vec3.h"

namespace tiledem {

struct TriMesh {
  std::vector<Vec3> vertices;                  // m, body frame
  std::vector<std::array<int, 3>> triangles;   // vertex indices, counter-clockwise seen from outside
  std::string source;                          // file it came from (for messages), may be empty
};

// Any failure to load or accept a mesh: the message names the file and the defect.
class MeshError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace tiledem
