// tiledem-meshgen: write the standard equipment meshes (binary STL, metres) into a folder.
//
//   tiledem-meshgen OUTDIR [--segments N]
//
// Every mesh is checked (check_and_repair with repair off: it must need no repair) before it is
// written; one line per file: name, triangles, closed/shell, bounding box in m. Exit status 0 when all
// were written, 1 on a failed check or write, 2 on a usage error.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>

#include "mesh_check.h"
#include "mesh_generate.h"
#include "mesh_io.h"

namespace {

int usage(const char* argv0) {
  std::fprintf(stderr,
               "usage: %s OUTDIR [--segments N]\n"
               "  writes the standard tiledem equipment meshes (binary STL, metres) into OUTDIR;\n"
               "  --segments N sets the polygon sides of every round part (default: per part, 96-192;\n"
               "  at least 36, or the punch's 0.1 mm clearance does not fit the polygonal bore)\n",
               argv0);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace tiledem;
  // Arguments
  std::string outdir;
  int segments = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") {
      usage(argv[0]);
      return 0;
    }
    if (a == "--segments") {
      if (i + 1 >= argc) return usage(argv[0]);
      char* end = nullptr;
      const long n = std::strtol(argv[++i], &end, 10);
      if (*end != '\0' || n < 3 || n > 100000) {
        std::fprintf(stderr, "%s: --segments needs an integer from 3 to 100000, got '%s'\n", argv[0], argv[i]);
        return 2;
      }
      segments = int(n);
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "%s: unknown option %s\n", argv[0], a.c_str());
      return usage(argv[0]);
    } else if (outdir.empty()) {
      outdir = a;
    } else {
      return usage(argv[0]);
    }
  }
  if (outdir.empty()) return usage(argv[0]);

  try {
    std::filesystem::create_directories(outdir);
    for (auto& asset : standard_assets(segments)) {
      // Check first (no repair allowed), then write
      MeshCheckOptions opt;
      opt.shell = asset.shell;
      opt.repair = false;
      const MeshReport rep = check_and_repair(asset.mesh, opt);
      const std::string path = (std::filesystem::path(outdir) / asset.file).string();
      save_stl(asset.mesh, path);
      std::printf("%-22s %6zu triangles  %-6s  bbox [%.4f, %.4f] x [%.4f, %.4f] x [%.4f, %.4f] m\n",
                  asset.file.c_str(), rep.triangles, rep.closed ? "closed" : "shell", rep.bbox_min_m.x,
                  rep.bbox_max_m.x, rep.bbox_min_m.y, rep.bbox_max_m.y, rep.bbox_min_m.z, rep.bbox_max_m.z);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", argv[0], e.what());
    return 1;
  }
  return 0;
}
