#pragma once
// The dataset folder's layout and files, shared by generate (generator.cc) and merge and verify
// (merge.cc). Not part of the interface.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "core/errors.h"
#include "core/io.h"
#include "core/json_doc.h"
#include "core/sha256.h"

namespace simip::sim {

/// Keep in step with project(VERSION) in the top-level CMakeLists.txt.
inline constexpr const char* kSimipVersion = "0.1.0";

inline std::string CaptureId(int c) {
  char b[16];
  std::snprintf(b, sizeof b, "%06d", c);
  return b;
}

inline std::string FragmentPath(const std::string& dir, int c) {
  return dir + "/fragments/" + CaptureId(c) + ".json";
}

inline Json ReadJsonFile(const std::string& path) {
  const std::string text = ReadFile(path);
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {
    throw InputError(path, 0, "", std::string("malformed JSON: ") + e.what());
  }
}

/// Writes a file through a temporary and a rename, hashing it on the way.
class AtomicStream {
 public:
  explicit AtomicStream(std::string path)
      : path_(std::move(path)), tmp_(path_ + ".tmp." + std::to_string(::getpid())) {
    out_.open(tmp_, std::ios::binary | std::ios::trunc);
    if (!out_) throw std::runtime_error("cannot write " + path_);
  }
  void Write(std::string_view s) {
    out_.write(s.data(), static_cast<std::streamsize>(s.size()));
    hash_.Update(s);
    bytes_ += s.size();
  }
  /// Renames into place; returns the sha256.
  std::string Commit() {
    out_.close();
    if (!out_ || std::rename(tmp_.c_str(), path_.c_str()) != 0) {
      std::remove(tmp_.c_str());
      throw std::runtime_error("cannot write " + path_);
    }
    return hash_.HexDigest();
  }
  uint64_t bytes() const { return bytes_; }
  void Abort() {
    out_.close();
    std::remove(tmp_.c_str());
  }

 private:
  std::string path_, tmp_;
  std::ofstream out_;
  Sha256 hash_;
  uint64_t bytes_ = 0;
};

inline bool SameDir(const std::string& a, const std::string& b) {
  std::error_code ec;
  return std::filesystem::exists(a, ec) && std::filesystem::exists(b, ec) &&
         std::filesystem::equivalent(a, b, ec);
}

}  // namespace simip::sim
