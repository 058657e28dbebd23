// Atomic replacement: the new content appears whole, a failure midway leaves the old file intact
// and no temporary behind.
#include <sys/stat.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "test_files.h"
#include "atomic_file.h"

using namespace tiledem;
using tiledem::test::scratch;
using tiledem::test::slurp;
namespace fs = std::filesystem;

namespace {

std::size_t files_in(const fs::path& d) {
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(d), fs::directory_iterator()));
}

}  // namespace

TEST_CASE("write_file_atomic creates and replaces whole files", "[atomic]") {
  const fs::path dir = scratch("atomic_basic");
  const fs::path f = dir / "summary.json";
  write_file_atomic(f.string(), "first");
  CHECK(slurp(f) == "first");
  std::string big(3 << 20, 'x');
  big[12345] = '\0';  // binary content survives
  write_file_atomic(f.string(), big);
  CHECK(slurp(f) == big);
  write_file_atomic(f.string(), "");
  CHECK(slurp(f).empty());
  CHECK(files_in(dir) == 1);  // no temporaries left
}

TEST_CASE("a writer abandoned midway leaves the old file intact", "[atomic]") {
  const fs::path dir = scratch("atomic_abandon");
  const fs::path f = dir / "frame.vtp";
  write_file_atomic(f.string(), "old complete content");

  // An exception between two writes: the destructor discards the temporary
  try {
    AtomicFileWriter w(f.string());
    w.write("new half");
    CHECK(fs::exists(w.temp_path()));
    CHECK(w.temp_path() == f.string() + ".tmp." + std::to_string(::getpid()));
    CHECK(slurp(f) == "old complete content");  // not visible before commit
    throw std::runtime_error("simulated failure while writing");
  } catch (const std::runtime_error&) {
  }
  CHECK(slurp(f) == "old complete content");
  CHECK(files_in(dir) == 1);

  // Explicit abandon, and commit after abandon refused
  AtomicFileWriter w(f.string());
  w.write("x");
  w.abandon();
  CHECK_THROWS_AS(w.commit(), OutputError);
  CHECK(slurp(f) == "old complete content");
  CHECK(files_in(dir) == 1);
}

TEST_CASE("a failing rename leaves the target intact and cleans up", "[atomic]") {
  const fs::path dir = scratch("atomic_rename");
  // The target is a non-empty folder: rename over it fails after all bytes were written
  const fs::path target = dir / "busy";
  fs::create_directories(target / "inside");
  AtomicFileWriter w(target.string());
  w.write("content");
  CHECK(w.size() == 7);
  CHECK_THROWS_WITH(w.commit(), Catch::Contains("cannot rename") && Catch::Contains("busy"));
  CHECK(fs::is_directory(target / "inside"));
  CHECK(files_in(dir) == 1);
}

TEST_CASE("errors name the file and the reason", "[atomic]") {
  CHECK_THROWS_WITH(write_file_atomic("/nonexistent-folder/x.json", "a"),
                    Catch::Contains("/nonexistent-folder/x.json") && Catch::Contains("No such file"));
  if (::geteuid() != 0) {  // root writes anywhere
    const fs::path dir = scratch("atomic_readonly");
    write_file_atomic((dir / "keep.txt").string(), "kept");
    ::chmod(dir.c_str(), 0555);
    CHECK_THROWS_AS(write_file_atomic((dir / "keep.txt").string(), "lost"), OutputError);
    ::chmod(dir.c_str(), 0755);
    CHECK(slurp(dir / "keep.txt") == "kept");
  }
}
