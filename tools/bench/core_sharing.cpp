// Do this machine's CPUs share one physical core? Three loops, timed on 1 and 2 threads:
//   sqrt/div   bound by the FP divide/square-root unit: 2x if the two CPUs are separate cores,
//              about 1x if they are SMT siblings (one divider per core)
//   fp-chain   eight independent multiply-add chains (latency bound): about 2x either way
//   pointer    a pointer chase through 32 MB (memory latency): 1.5-2x either way
// Build and run:  g++ -O2 -fopenmp tools/bench/core_sharing.cpp -o /tmp/core_sharing && /tmp/core_sharing
// Used in BENCHMARKS.md to explain the engine's 1 -> 2 thread speed-up on the project machine.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

int main() {
  for (int t : {1, 2}) {
    omp_set_num_threads(t);
    const double t0 = omp_get_wtime();
    double acc = 0;
    const long n = 400000000L;
#pragma omp parallel for reduction(+ : acc) schedule(static)
    for (long i = 0; i < n; ++i) {
      const double x = (double)i;
      acc += std::sqrt(x) / (x + 1.0);
    }
    std::printf("sqrt/div  %d thread(s): %.3f s   (%g)\n", t, omp_get_wtime() - t0, acc);
  }
  for (int t : {1, 2}) {
    omp_set_num_threads(t);
    const double t0 = omp_get_wtime();
    double tot = 0;
#pragma omp parallel reduction(+ : tot)
    {
      double a0 = 1, a1 = 1, a2 = 1, a3 = 1, a4 = 1, a5 = 1, a6 = 1, a7 = 1;
      const double m = 1.0000001, c = 1e-9;
      const long n = 400000000L / omp_get_num_threads();
      for (long i = 0; i < n; ++i) {
        a0 = a0 * m + c; a1 = a1 * m + c; a2 = a2 * m + c; a3 = a3 * m + c;
        a4 = a4 * m + c; a5 = a5 * m + c; a6 = a6 * m + c; a7 = a7 * m + c;
      }
      tot += a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7;
    }
    std::printf("fp-chain  %d thread(s): %.3f s   (%g)\n", t, omp_get_wtime() - t0, tot);
  }
  const std::size_t N = 8u << 20;
  std::vector<std::uint32_t> next(N), perm(N);
  for (std::size_t i = 0; i < N; ++i) perm[i] = (std::uint32_t)i;
  std::mt19937 g(1);
  std::shuffle(perm.begin(), perm.end(), g);
  for (std::size_t i = 0; i < N; ++i) next[perm[i]] = perm[(i + 1) % N];
  for (int t : {1, 2}) {
    omp_set_num_threads(t);
    const double t0 = omp_get_wtime();
    std::uint64_t tot = 0;
#pragma omp parallel reduction(+ : tot)
    {
      std::uint32_t p = (std::uint32_t)omp_get_thread_num() * 12345u;
      const long n = 20000000L / omp_get_num_threads();
      for (long i = 0; i < n; ++i) p = next[p];
      tot += p;
    }
    std::printf("pointer   %d thread(s): %.3f s   (%llu)\n", t, omp_get_wtime() - t0, (unsigned long long)tot);
  }
}
