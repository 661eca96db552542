#include "reports/run_directory.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace lyapac::reports {

namespace fs = std::filesystem;

namespace {
std::string RandomSuffix() {
  std::random_device rd;
  return std::to_string(::getpid()) + "-" + std::to_string(rd() % 1000000);
}
}  // namespace

std::string ReadFileOrEmpty(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string ReadInputFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument("cannot read '" + path.string() + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteFileAtomic(const fs::path& path, const std::string& content) {
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  // Built with += rather than "." + …: GCC 12 warns falsely (-Wrestrict) on the latter.
  std::string tmp_name = ".";
  tmp_name += path.filename().string();
  tmp_name += ".tmp-";
  tmp_name += RandomSuffix();
  const fs::path tmp = dir / tmp_name;
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw std::runtime_error("cannot write '" + path.string() + "': " + std::strerror(errno));
  }
  size_t off = 0;
  while (off < content.size()) {
    const ssize_t n = ::write(fd, content.data() + off, content.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error("cannot write '" + path.string() + "': " + std::strerror(err));
    }
    off += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write '" + path.string() + "': " + std::strerror(err));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot rename into '" + path.string() + "': " + std::strerror(err));
  }
}

RunDirectory::RunDirectory(fs::path final_dir) : final_dir_(std::move(final_dir)) {
  if (final_dir_.empty()) throw std::runtime_error("--out: expected a directory path, got ''");
  std::error_code ec;
  if (fs::exists(final_dir_, ec) && !fs::is_directory(final_dir_, ec)) {
    throw std::runtime_error("--out: '" + final_dir_.string() + "' exists and is not a directory");
  }
  fs::path parent = fs::absolute(final_dir_).parent_path();
  fs::create_directories(parent, ec);
  if (ec) {
    throw std::runtime_error("--out: cannot create '" + parent.string() + "': " + ec.message());
  }
  std::string staging_name = ".";
  staging_name += fs::absolute(final_dir_).filename().string();
  staging_name += ".partial-";
  staging_name += RandomSuffix();
  staging_ = parent / staging_name;
  fs::create_directories(staging_, ec);
  if (ec) {
    throw std::runtime_error("--out: cannot create '" + staging_.string() + "': " + ec.message());
  }
}

RunDirectory::~RunDirectory() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

void RunDirectory::Write(const std::string& name, const std::string& content) {
  const fs::path p = staging_ / name;
  std::error_code ec;
  fs::create_directories(p.parent_path(), ec);
  WriteFileAtomic(p, content);
}

fs::path RunDirectory::StagedPath(const std::string& name) const { return staging_ / name; }

void RunDirectory::Commit() {
  std::error_code ec;
  if (!fs::exists(final_dir_, ec)) {
    fs::rename(staging_, final_dir_, ec);
    if (ec) {
      throw std::runtime_error("cannot publish '" + final_dir_.string() + "': " + ec.message());
    }
    committed_ = true;
    return;
  }
  // The directory exists: move each staged file in, one rename each.
  for (const auto& entry : fs::recursive_directory_iterator(staging_)) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), staging_);
    const fs::path dst = final_dir_ / rel;
    fs::create_directories(dst.parent_path(), ec);
    fs::rename(entry.path(), dst, ec);
    if (ec) throw std::runtime_error("cannot publish '" + dst.string() + "': " + ec.message());
  }
  fs::remove_all(staging_, ec);
  committed_ = true;
}

}  // namespace lyapac::reports
