#include "core/runtime.h"

#include <gnu/libc-version.h>
#include <malloc.h>
#include <sys/auxv.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <string>

namespace simip {
namespace {

// Set in the restarted process's environment (and so its children's): never restart twice.
constexpr const char* kRestartedMarker = "SIMIP_HUGE_PAGES_RESTARTED";

}  // namespace

void ConfigureRuntime() {
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  mallopt(M_TOP_PAD, 64 << 20);
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  const long cores = std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
  const std::string n = std::to_string(std::min(cores, 2L));
  setenv("LP_NUM_THREADS", n.c_str(), 0);
  setenv("OMP_NUM_THREADS", n.c_str(), 0);
  setenv("OPENBLAS_NUM_THREADS", n.c_str(), 0);
  // Image work inside the planner runs on small ROIs: threads cost more than they give, and
  // one thread keeps results independent of scheduling.
  cv::setNumThreads(1);
}

bool WantsHugePageRestart(const char* tunables, std::string_view glibc_version,
                          std::string_view thp_enabled) {
  if (tunables != nullptr && std::strstr(tunables, "glibc.malloc.hugetlb") != nullptr) return false;
  int major = 0, minor = 0;
  const std::string version(glibc_version);
  if (std::sscanf(version.c_str(), "%d.%d", &major, &minor) != 2) return false;
  if (major < 2 || (major == 2 && minor < 35)) return false;
  return thp_enabled.find("[madvise]") != std::string_view::npos;
}

void RestartWithHugePages(char** argv) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  return;  // the sanitizer's allocator, not glibc's, serves malloc
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
  return;
#endif
#endif
  if (argv == nullptr || argv[0] == nullptr) return;
  // Once only, whatever glibc makes of the tunable: a secure (setuid, capabilities) process
  // has GLIBC_TUNABLES filtered, and would otherwise restart for ever.
  if (std::getenv(kRestartedMarker) != nullptr || getauxval(AT_SECURE) != 0) return;
  // Under valgrind the restarted program would run outside it.
  if (const char* preload = std::getenv("LD_PRELOAD");
      preload != nullptr && std::strstr(preload, "vgpreload") != nullptr) {
    return;
  }
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  const std::string thp{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (!WantsHugePageRestart(tunables, gnu_get_libc_version(), thp)) return;
  std::string value = "glibc.malloc.hugetlb=1";
  if (tunables != nullptr && *tunables != '\0') value = std::string(tunables) + ":" + value;
  const std::string before = tunables != nullptr ? tunables : "";
  if (setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
  setenv(kRestartedMarker, "1", 1);
  execv("/proc/self/exe", argv);
  // exec failed: go on as we are, with the environment as it was.
  unsetenv(kRestartedMarker);
  if (tunables != nullptr) {
    setenv("GLIBC_TUNABLES", before.c_str(), 1);
  } else {
    unsetenv("GLIBC_TUNABLES");
  }
}

}  // namespace simip
