// main() of the Google Benchmark binaries: the runtime settings of `simip` (malloc, threads),
// then the registered benchmarks.
#include <benchmark/benchmark.h>

#include "app/runtime.h"

int main(int argc, char** argv) {
  simip::app::ConfigureRuntime();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
