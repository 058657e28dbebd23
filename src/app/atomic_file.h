// Atomic file replacement: write `path.tmp.<pid>`, fsync it, rename it over `path`, fsync the folder.
// A reader (ParaView polling a .pvd, a script reading summary.json) sees either the old complete file
// or the new complete file, never a half-written one; a crash or an exception midway leaves the old
// file untouched and removes the temporary.
#pragma once
#include <cstdio>
#include <stdexcept>
#include <string>
#include <string_view>

namespace tiledem {

// Any failure to write an output file; the message names the file and the system error.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Replace the file at `path` with `bytes` atomically (see the header comment). Throws OutputError.
// The folder of `path` must exist. Two writers of the same path in one process must not overlap
// (the temporary name is `path.tmp.<pid>`).
void write_file_atomic(const std::string& path, std::string_view bytes);

// RAII writer for content produced piece by piece (large VTK frames): write() any number of times,
// then commit() publishes the file. Destroying the writer without commit() (an exception, an early
// return) discards the temporary and leaves any previous file at `path` as it was.
class AtomicFileWriter {
 public:
  // Create `path.tmp.<pid>` for writing. Throws OutputError when it cannot be created.
  explicit AtomicFileWriter(std::string path);
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  ~AtomicFileWriter();

  // Append bytes to the temporary file. Throws OutputError (disk full, I/O error).
  void write(std::string_view bytes);
  // Flush, fsync, close and rename the temporary over the target, then fsync the folder.
  // Throws OutputError; after a failed commit the temporary is removed and the old file is intact.
  void commit();
  // Discard the temporary now (also done by the destructor when not committed). Never throws.
  void abandon() noexcept;

  const std::string& path() const { return path_; }
  const std::string& temp_path() const { return temp_path_; }
  // Bytes written so far.
  std::size_t size() const { return size_; }

 private:
  std::string path_, temp_path_;
  std::FILE* file_ = nullptr;
  std::size_t size_ = 0;
  bool done_ = false;
};

}  // namespace tiledem
