// How this machine charges CPU time to a thread: runs short chunks of pure arithmetic (about
// 0.1 ms each) for a while and prints every chunk charged more than a threshold of thread CPU
// time (CLOCK_THREAD_CPUTIME_ID), with its wall-clock time (CLOCK_MONOTONIC).
//
// On a virtual machine without steal-time accounting, the time the host takes the virtual CPU
// away is charged to whichever thread was running: a chunk that did 0.1 ms of work then shows
// ~100 ms of "CPU". The control loop's max_cycle_cpu_ms (mission/runner.h) has the same
// artefact; this probe tells it from real work.
//
// usage: cpu_clock_probe [seconds = 60] [threshold_ms = 20]
#include <time.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace {
double clock_ms(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 60.0;
  const double threshold_ms = argc > 2 ? std::atof(argv[2]) : 20.0;
  if (!(seconds > 0) || !(threshold_ms > 0)) {
    std::fprintf(stderr, "usage: cpu_clock_probe [seconds > 0] [threshold_ms > 0]\n");
    return 2;
  }
  volatile double sink = 0.0;
  long chunks = 0, charged = 0;
  double cpu_max_ms = 0.0, cpu_sum_ms = 0.0;
  const double t_end_ms = clock_ms(CLOCK_MONOTONIC) + 1e3 * seconds;
  while (clock_ms(CLOCK_MONOTONIC) < t_end_ms) {
    const double cpu0 = clock_ms(CLOCK_THREAD_CPUTIME_ID), wall0 = clock_ms(CLOCK_MONOTONIC);
    for (int i = 0; i < 20000; ++i) sink = sink + std::sqrt(static_cast<double>(i) + sink * 1e-9);
    const double cpu = clock_ms(CLOCK_THREAD_CPUTIME_ID) - cpu0, wall = clock_ms(CLOCK_MONOTONIC) - wall0;
    ++chunks;
    cpu_sum_ms += cpu;
    if (cpu > cpu_max_ms) cpu_max_ms = cpu;
    if (cpu > threshold_ms) {
      ++charged;
      std::printf("chunk %ld: %.2f ms of CPU in %.2f ms of wall-clock time\n", chunks, cpu, wall);
      std::fflush(stdout);
    }
  }
  std::printf("%ld chunks, %.3f ms of CPU each on average, slowest %.2f ms; %ld charged more than %.0f ms\n",
              chunks, cpu_sum_ms / static_cast<double>(chunks), cpu_max_ms, charged, threshold_ms);
  return 0;
}
