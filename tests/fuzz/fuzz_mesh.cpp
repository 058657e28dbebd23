// libFuzzer target: the mesh loader and checker. The input bytes are written to a file (the first byte
// picks the extension: .stl, .obj, .ply, .off, so that assimp's importer for each format is reached) and
// loaded with load_mesh; a mesh that loads is then checked and repaired with check_and_repair, both as
// a closed solid and as a shell. The contract (mesh_io.h, mesh_check.h): a mesh or a MeshError, nothing
// else. Build: tools/fuzz.sh (clang, -fsanitize=fuzzer).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "mesh.h"
#include "mesh_check.h"
#include "mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const char* ext[] = {".stl", ".obj", ".ply", ".off"};
  const std::string path = "/tmp/tiledem-fuzz-" + std::to_string(getpid()) + ext[data[0] % 4];
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) return 0;
    std::fwrite(data + 1, 1, size - 1, f);
    std::fclose(f);
  }
  try {
    tiledem::TriMesh m = tiledem::load_mesh(path);
    for (bool shell : {false, true}) {
      tiledem::TriMesh copy = m;
      tiledem::MeshCheckOptions opt;
      opt.shell = shell;
      try {
        tiledem::check_and_repair(copy, opt);
      } catch (const tiledem::MeshError&) {
      }
    }
  } catch (const tiledem::MeshError&) {
  }
  std::remove(path.c_str());
  return 0;
}
