// How far two threads can speed up the memory-bound parts of a DEM step on this machine: the
// drift's update of per-particle arrays (nine arrays updated from nine others and the inverse
// mass), timed over N particles
//   - on one thread,
//   - on two threads, each over its half of arrays the first thread allocated and filled (as
//     the engine's arrays are: one std::vector per quantity, shared by the threads),
//   - on two threads, each over arrays it allocated and filled itself,
//   - on two threads over halves of the shared arrays that swap every step, so that each thread
//     works on what the other one wrote last (what a step pays wherever two phases split the
//     particles differently),
// and the cost of entering and leaving a parallel region (the step has two, and a barrier).
// Prints one JSON line per case (docs/performance.md, "Against the targets").
//
//   basalt_thread_stream [particles=5289] [steps=2000]
#include <omp.h>

#include <cstdio>
#include <algorithm>
#include <cstdlib>
#include <vector>

namespace {

constexpr int kArrays = 19;

using Arrays = std::vector<std::vector<double>>;

Arrays make_arrays(std::size_t n) { return Arrays(kArrays, std::vector<double>(n, 1.0)); }

void drift_like(Arrays& a, std::size_t b, std::size_t e) {
  for (std::size_t i = b; i < e; ++i) {
    const double im = a[18][i];
    for (int c = 0; c < 9; ++c) a[static_cast<std::size_t>(c)][i] += 1e-9 * a[static_cast<std::size_t>(c) + 9][i] * im;
  }
}

struct Times {
  double wall = 0, busy[2] = {0, 0};
};

Times shared_arrays(std::size_t n, int threads, int steps) {
  Arrays a = make_arrays(n);  // filled by the calling thread
  Times r;
  const double t0 = omp_get_wtime();
  for (int s = 0; s < steps; ++s) {
#pragma omp parallel num_threads(threads)
    {
      const int t = omp_get_thread_num();
      const double q = omp_get_wtime();
      drift_like(a, n * static_cast<std::size_t>(t) / static_cast<std::size_t>(threads),
                 n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(threads));
      r.busy[t] += omp_get_wtime() - q;  // (each thread its own element: written once a step)
    }
  }
  r.wall = omp_get_wtime() - t0;
  return r;
}

Times swapped_halves(std::size_t n, int steps) {
  Arrays a = make_arrays(n);
  Times r;
  const double t0 = omp_get_wtime();
  for (int s = 0; s < steps; ++s) {
#pragma omp parallel num_threads(2)
    {
      const int t = omp_get_thread_num();
      const std::size_t h = static_cast<std::size_t>((t + s) % 2);
      const double q = omp_get_wtime();
      drift_like(a, n * h / 2, n * (h + 1) / 2);
      r.busy[t] += omp_get_wtime() - q;
    }
  }
  r.wall = omp_get_wtime() - t0;
  return r;
}

Times own_arrays(std::size_t n, int steps) {
  Times r;
  std::vector<Arrays> own(2);
  const double t0 = omp_get_wtime();
#pragma omp parallel num_threads(2)
  {
    const int t = omp_get_thread_num();
    own[static_cast<std::size_t>(t)] = make_arrays(n / 2);  // allocated and filled by this thread
#pragma omp barrier
    const double q = omp_get_wtime();
    for (int s = 0; s < steps; ++s) drift_like(own[static_cast<std::size_t>(t)], 0, n / 2);
    r.busy[t] = omp_get_wtime() - q;
  }
  r.wall = omp_get_wtime() - t0;
  return r;
}

volatile int g_sink[32];  // something for each thread to do in a region, so it is not elided

double region_cost(int steps) {
  const double t0 = omp_get_wtime();
  for (int s = 0; s < steps; ++s) {
#pragma omp parallel num_threads(2)
    {
      g_sink[16 * omp_get_thread_num()] = s;
    }
  }
  return (omp_get_wtime() - t0) / steps;
}

}  // namespace

int main(int argc, char** argv) {
  const long n = argc > 1 ? std::strtol(argv[1], nullptr, 10) : 5289;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 2000;
  if (n < 2 || steps < 1) {
    std::fprintf(stderr, "usage: basalt_thread_stream [particles >= 2] [steps >= 1]\n");
    return 2;
  }
  const auto N = static_cast<std::size_t>(n);
  const double mb = static_cast<double>(N) * kArrays * sizeof(double) / 1e6;
  const Times one = shared_arrays(N, 1, steps);
  const Times two = shared_arrays(N, 2, steps);
  const Times own = own_arrays(N, steps);
  const Times swapped = swapped_halves(N, steps);
  std::printf("{\"case\": \"one thread\", \"particles\": %ld, \"MB\": %.2f, \"wall_s\": %.4f}\n", n, mb, one.wall);
  std::printf("{\"case\": \"two threads, shared arrays\", \"wall_s\": %.4f, \"busy_s\": [%.4f, %.4f], \"speed-up of the busiest\": %.3f}\n",
              two.wall, two.busy[0], two.busy[1], one.busy[0] / std::max(two.busy[0], two.busy[1]));
  std::printf("{\"case\": \"two threads, own arrays\", \"busy_s\": [%.4f, %.4f], \"speed-up of the busiest\": %.3f}\n",
              own.busy[0], own.busy[1], one.busy[0] / std::max(own.busy[0], own.busy[1]));
  std::printf("{\"case\": \"two threads, each on the half the other wrote last\", \"busy_s\": [%.4f, %.4f], \"speed-up of the busiest\": %.3f}\n",
              swapped.busy[0], swapped.busy[1], one.busy[0] / std::max(swapped.busy[0], swapped.busy[1]));
  std::printf("{\"case\": \"parallel region, enter and leave\", \"us\": %.2f}\n", 1e6 * region_cost(steps));
  return 0;
}
