#include "core/runtime.h"

#include <gnu/libc-version.h>
#include <malloc.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <string>

namespace simip {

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
#if defined(__SANITIZE_ADDRESS__)
  return;  // the sanitizer's allocator, not glibc's, serves malloc
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  return;
#endif
#endif
  if (argv == nullptr || argv[0] == nullptr) return;
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/enabled");
  const std::string thp{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (!WantsHugePageRestart(tunables, gnu_get_libc_version(), thp)) return;
  std::string value = "glibc.malloc.hugetlb=1";
  if (tunables != nullptr && *tunables != '\0') value = std::string(tunables) + ":" + value;
  if (setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);
  // exec failed: go on as we are, without leaving the tunable for children to restart on.
  if (tunables != nullptr) {
    setenv("GLIBC_TUNABLES", tunables, 1);
  } else {
    unsetenv("GLIBC_TUNABLES");
  }
}

}  // namespace simip
