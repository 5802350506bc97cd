#include "core/io.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/rng.h"
#include "core/runtime.h"
#include "core/sha256.h"

namespace simip {
namespace {

TEST(Io, Sha256KnownVectors) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex(std::string(1000, 'a')),
            "41edece42d63e8d9bf515a9ba6932e1c20cbc9f5a5d134645adb5db1b9737ea3");
}

// The SHA extensions' path and the portable one agree on every length around the block size
// and on data fed in odd pieces.
TEST(Io, Sha256WithTheShaExtensionsEqualsThePortableCode) {
  Rng rng(3);
  std::string data(5000, '\0');
  for (char& c : data) c = static_cast<char>(rng.Below(256));
  for (size_t len : {0u, 1u, 55u, 56u, 63u, 64u, 65u, 127u, 128u, 129u, 1000u, 4999u, 5000u}) {
    Sha256 fast, portable(true);
    size_t at = 0;
    while (at < len) {
      const size_t piece = std::min<size_t>(len - at, 1 + rng.Below(150));
      fast.Update(std::string_view(data).substr(at, piece));
      portable.Update(std::string_view(data).substr(at, piece));
      at += piece;
    }
    EXPECT_EQ(fast.HexDigest(), portable.HexDigest()) << len;
  }
}

TEST(Io, AtomicWriteLeavesNoTemporaryFile) {
  const auto dir = std::filesystem::temp_directory_path() / "simip_io_test";
  std::filesystem::remove_all(dir);
  WriteFileAtomic((dir / "a" / "b.txt").string(), "hello");
  EXPECT_EQ(ReadFile((dir / "a" / "b.txt").string()), "hello");
  WriteFileAtomic((dir / "a" / "b.txt").string(), "again");
  EXPECT_EQ(ReadFile((dir / "a" / "b.txt").string()), "again");
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir / "a")) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
  std::filesystem::remove_all(dir);
}

TEST(Runtime, RestartsForHugePagesOnlyWhereTheTunableIsMissingAndWouldWork) {
  const char* madvise = "always [madvise] never\n";
  EXPECT_TRUE(WantsHugePageRestart(nullptr, "2.36", madvise));
  EXPECT_TRUE(WantsHugePageRestart("glibc.malloc.arena_max=2", "2.35", madvise));
  // Set already (by the user, or by the restart itself): never again.
  EXPECT_FALSE(WantsHugePageRestart("glibc.malloc.hugetlb=1", "2.36", madvise));
  EXPECT_FALSE(
      WantsHugePageRestart("glibc.malloc.arena_max=2:glibc.malloc.hugetlb=0", "2.36", madvise));
  // glibc before 2.35 has no such tunable; the kernel gives huge pages anyway, or never.
  EXPECT_FALSE(WantsHugePageRestart(nullptr, "2.31", madvise));
  EXPECT_FALSE(WantsHugePageRestart(nullptr, "1.99", madvise));
  EXPECT_FALSE(WantsHugePageRestart(nullptr, "unknown", madvise));
  EXPECT_FALSE(WantsHugePageRestart(nullptr, "2.36", "[always] madvise never\n"));
  EXPECT_FALSE(WantsHugePageRestart(nullptr, "2.36", "always madvise [never]\n"));
  EXPECT_FALSE(WantsHugePageRestart(nullptr, "2.36", ""));  // no such file
}

TEST(Rng, SameSeedSameSequenceAndUniformInRange) {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const uint64_t x = a.Next();
    EXPECT_EQ(x, b.Next());
    differs |= x != c.Next();
  }
  EXPECT_TRUE(differs);
  Rng r(7);
  double sum = 0;
  for (int i = 0; i < 10000; ++i) {
    const double u = r.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    ASSERT_LT(r.Below(7), 7u);
  }
  EXPECT_NEAR(sum / 10000, 0.5, 0.02);
}

}  // namespace
}  // namespace simip
