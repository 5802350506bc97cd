// main() of the Google Benchmark binaries: the runtime settings of `simip` (malloc, threads),
// then the registered benchmarks.
#include <benchmark/benchmark.h>

#include "core/runtime.h"

int main(int argc, char** argv) {
  simip::ConfigureRuntime();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
