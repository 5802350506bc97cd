#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace simip {

/// Incremental SHA-256 (FIPS 180-4), so large files hash in constant memory; with the CPU's
/// SHA extensions where it has them.
class Sha256 {
 public:
  /// `portable`: never the SHA extensions (the tests compare the two).
  explicit Sha256(bool portable = false);
  void Update(std::string_view bytes);
  /// Lower-case hex digest; the object must not be updated afterwards.
  std::string HexDigest();

 private:
  void Blocks(const unsigned char* p, size_t n);
  void Block(const unsigned char* p);
  bool portable_ = false;
  uint32_t h_[8];
  unsigned char buf_[64];
  size_t buf_len_ = 0;
  uint64_t total_ = 0;
};

/// SHA-256 of a file read in chunks; throws InputError if it cannot be read.
std::string Sha256File(const std::string& path, uint64_t* bytes = nullptr);

}  // namespace simip
