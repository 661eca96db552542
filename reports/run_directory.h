#pragma once
/// Atomic outputs: files are written to a temporary name and renamed into place; a run
/// directory is assembled under a temporary sibling and renamed (or its files moved) at the
/// end, so a failure leaves no half-written result.

#include <filesystem>
#include <string>

namespace lyapac::reports {

/// Writes content to path atomically (temp file in the same directory, fsync, rename).
/// Throws std::runtime_error naming the path on failure.
void WriteFileAtomic(const std::filesystem::path& path, const std::string& content);

/// The bytes of a file; "" if it cannot be opened (a figure a plotting tool did not write).
std::string ReadFileOrEmpty(const std::filesystem::path& path);
/// The bytes of a file. Throws std::invalid_argument "cannot read 'path'" if it cannot be
/// opened (an input named on the command line).
std::string ReadInputFile(const std::filesystem::path& path);

/// A run directory being written. Files go to a staging directory; Commit() publishes them.
/// If the object is destroyed without Commit(), the staging directory is removed.
class RunDirectory {
 public:
  /// Throws std::runtime_error if the parent of `final_dir` cannot be created or `final_dir`
  /// exists and is not a directory.
  explicit RunDirectory(std::filesystem::path final_dir);
  ~RunDirectory();
  RunDirectory(const RunDirectory&) = delete;
  RunDirectory& operator=(const RunDirectory&) = delete;

  /// Writes one file (name relative to the run directory) into staging.
  void Write(const std::string& name, const std::string& content);
  /// Path of a staged file (for tools, e.g. gnuplot, that write files themselves).
  std::filesystem::path StagedPath(const std::string& name) const;
  /// Publishes every staged file into the final directory (each by rename).
  void Commit();
  const std::filesystem::path& final_dir() const { return final_dir_; }

 private:
  std::filesystem::path final_dir_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

}  // namespace lyapac::reports
