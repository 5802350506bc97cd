#pragma once

#include <string_view>

namespace simip {

/// Process-wide settings that must come first in main(): glibc malloc trimming off (llvmpipe
/// and libtorch free and re-map megabytes per frame), thread counts for OpenCV, OpenMP/BLAS
/// and llvmpipe fixed to the machine's cores.
void ConfigureRuntime();

/// Whether a process should start again with glibc's `glibc.malloc.hugetlb=1` tunable: when
/// `tunables` (the `GLIBC_TUNABLES` value, or null) does not set it already, glibc is 2.35 or
/// newer (`glibc_version`, "2.36"), and the kernel's transparent huge pages are in `madvise`
/// mode (`thp_enabled`, the text of /sys/kernel/mm/transparent_hugepage/enabled). With
/// `always` the kernel gives huge pages without it; with `never` it cannot.
bool WantsHugePageRestart(const char* tunables, std::string_view glibc_version,
                          std::string_view thp_enabled);

/// A render touches some 300 MB of fresh memory; in 4 KiB pages that is about 60,000 page
/// faults, about half of `simip render`'s wall time. glibc madvises its heap for transparent
/// huge pages only when `glibc.malloc.hugetlb=1` is set before the process starts, so when
/// WantsHugePageRestart() says so this executes the program again (/proc/self/exe, the same
/// arguments, the environment plus the tunable) and does not return. Otherwise, or when exec
/// fails, it returns and the process goes on with 4 KiB pages. Outputs do not depend on it;
/// `GLIBC_TUNABLES=glibc.malloc.hugetlb=0` keeps a process from restarting. It restarts once at
/// most (`SIMIP_HUGE_PAGES_RESTARTED` marks the new process and its children), and never under
/// a sanitizer, valgrind or in a secure (setuid) process.
void RestartWithHugePages(char** argv);

}  // namespace simip
