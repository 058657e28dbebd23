#include "atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace tiledem {

namespace {

std::string system_error_text(int err) { return std::strerror(err); }

// fsync the folder holding `path` so that the rename itself survives a power cut. Best effort: some
// file systems refuse fsync on folders, which is not an error for us.
void sync_parent_folder(const std::string& path) {
  std::filesystem::path folder = std::filesystem::path(path).parent_path();
  if (folder.empty()) folder = ".";
  int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

void write_file_atomic(const std::string& path, std::string_view bytes) {
  AtomicFileWriter w(path);
  w.write(bytes);
  w.commit();
}

AtomicFileWriter::AtomicFileWriter(std::string path)
    : path_(std::move(path)), temp_path_(path_ + ".tmp." + std::to_string(::getpid())) {
  file_ = std::fopen(temp_path_.c_str(), "wb");
  if (!file_) {
    int err = errno;
    throw OutputError("cannot create '" + temp_path_ + "' (for '" + path_ +
                      "'): " + system_error_text(err));
  }
}

AtomicFileWriter::~AtomicFileWriter() {
  if (!done_) abandon();
}

void AtomicFileWriter::write(std::string_view bytes) {
  if (done_ || !file_) throw OutputError("write to '" + path_ + "' after commit or abandon");
  if (bytes.empty()) return;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    int err = errno;
    abandon();
    throw OutputError("cannot write '" + temp_path_ + "': " + system_error_text(err));
  }
  size_ += bytes.size();
}

void AtomicFileWriter::commit() {
  if (done_ || !file_) throw OutputError("commit of '" + path_ + "' after commit or abandon");

  // Flush the stdio buffer and the kernel's page cache to the disk
  if (std::fflush(file_) != 0 || ::fsync(::fileno(file_)) != 0) {
    int err = errno;
    abandon();
    throw OutputError("cannot flush '" + temp_path_ + "': " + system_error_text(err));
  }
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0) {
    int err = errno;
    abandon();
    throw OutputError("cannot close '" + temp_path_ + "': " + system_error_text(err));
  }

  // Publish: rename is atomic within one file system
  if (std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    int err = errno;
    abandon();
    throw OutputError("cannot rename '" + temp_path_ + "' to '" + path_ + "': " + system_error_text(err));
  }
  done_ = true;
  sync_parent_folder(path_);
}

void AtomicFileWriter::abandon() noexcept {
  if (file_) {
    std::fclose(file_);
    file_ = nullptr;
  }
  if (!done_) std::remove(temp_path_.c_str());
  done_ = true;
}

}  // namespace tiledem
