#pragma once

namespace simip {

/// Process-wide settings that must come first in main(): glibc malloc trimming off (llvmpipe
/// and libtorch free and re-map megabytes per frame), thread counts for OpenCV, OpenMP/BLAS
/// and llvmpipe fixed to the machine's cores.
void ConfigureRuntime();

}  // namespace simip
