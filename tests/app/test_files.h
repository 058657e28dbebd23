// File helpers shared by the app tests: a fresh scratch folder under the build tree, whole-file reads.
#pragma once
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace tiledem::test {

// An empty folder build/test_app_out/<name> (removed and recreated).
inline std::filesystem::path scratch(const std::string& name) {
  std::filesystem::path d = std::filesystem::path(TILEDEM_BINARY_DIR) / "test_app_out" / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// The bytes of a file ("" if it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace tiledem::test
