#include "core/runtime.h"

#include <malloc.h>
#include <unistd.h>

#include <cstdlib>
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

}  // namespace simip
