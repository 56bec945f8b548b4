// Loops of the fluid core on both cores, private to src/core/fluid. TBB (already linked through
// OpenVDB) rather than OpenMP: on a loaded machine an OpenMP region ends at a barrier that waits
// for every thread, so a descheduled worker stalls each of the hundreds of regions of a step
// (docs/fluid.md "Speed"), while a TBB loop only waits for the chunks that were taken; small fixed chunks (simple_partitioner) keep that wait short.
// Sums are taken per item and added in item order afterwards, so that results do not depend on
// the number of threads or on who ran which chunk (the solver is deterministic for a given input).
#pragma once

#include "fluid_in_video/fluid/mac_grid.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <cstddef>
#include <vector>

namespace fiv {
namespace fluid {
namespace detail {

// Items per chunk so that a loop of n items has about 64 chunks (at least min_grain items each).
inline std::ptrdiff_t grainFor(std::ptrdiff_t n, std::ptrdiff_t min_grain) {
  return std::max<std::ptrdiff_t>(min_grain, (n + 63) / 64);
}

// f(i) for i in [0, n); on the calling thread alone when n < 2 * min_grain.
template <typename F>
void parallelFor(std::ptrdiff_t n, F&& f, std::ptrdiff_t min_grain = 4) {
  if (n <= 0) return;
  if (n < 2 * min_grain) {
    for (std::ptrdiff_t i = 0; i < n; ++i) f(i);
    return;
  }
  tbb::parallel_for(
      tbb::blocked_range<std::ptrdiff_t>(0, n, grainFor(n, min_grain)),
      [&](const tbb::blocked_range<std::ptrdiff_t>& r) {
        for (std::ptrdiff_t i = r.begin(); i != r.end(); ++i) f(i);
      },
      tbb::simple_partitioner());
}

// Sum over i in [0, n) of f(i) (a double), in a fixed order: partial[i] = f(i) on the threads,
// then added in index order. partial is scratch (resized, kept between calls).
template <typename F>
double orderedSum(std::ptrdiff_t n, std::vector<double>* partial, F&& f, std::ptrdiff_t min_grain = 4) {
  partial->resize(std::size_t(std::max<std::ptrdiff_t>(n, 0)));
  double* s = partial->data();
  parallelFor(n, [&](std::ptrdiff_t i) { s[i] = f(i); }, min_grain);
  double t = 0;
  for (std::ptrdiff_t i = 0; i < n; ++i) t += s[i];
  return t;
}

// Max over i in [0, n) of f(i) and init; a max does not depend on the order.
template <typename F>
double parallelMax(std::ptrdiff_t n, double init, F&& f, std::ptrdiff_t min_grain = 4) {
  if (n <= 0) return init;
  if (n < 2 * min_grain) {
    double m = init;
    for (std::ptrdiff_t i = 0; i < n; ++i) m = std::max(m, double(f(i)));
    return m;
  }
  return tbb::parallel_reduce(
      tbb::blocked_range<std::ptrdiff_t>(0, n, grainFor(n, min_grain)), init,
      [&](const tbb::blocked_range<std::ptrdiff_t>& r, double m) {
        for (std::ptrdiff_t i = r.begin(); i != r.end(); ++i) m = std::max(m, double(f(i)));
        return m;
      },
      [](double a, double b) { return std::max(a, b); }, tbb::simple_partitioner());
}

// v holding n copies of x, written on the threads (std::vector::assign fills on one: a step
// clears some thirty grids and multigrid arrays).
template <typename T>
void parallelAssign(std::vector<T>* v, std::size_t n, T x) {
  if (v->size() != n) v->resize(n);
  T* d = v->data();
  constexpr std::size_t kBlock = 16384;
  parallelFor(std::ptrdiff_t((n + kBlock - 1) / kBlock), [&](std::ptrdiff_t b) {
    std::fill(d + std::size_t(b) * kBlock, d + std::min(n, std::size_t(b + 1) * kBlock), x);
  }, 1);
}

// a shaped nx x ny x nz with every entry x (Array3::resize, on the threads).
template <typename T>
void parallelAssign(Array3<T>* a, int nx, int ny, int nz, T x) {
  a->nx = nx, a->ny = ny, a->nz = nz;
  parallelAssign(&a->a, std::size_t(nx) * ny * nz, x);
}

// a shaped nx x ny x nz, its values left as they are (the caller writes every entry).
template <typename T>
void reshape(Array3<T>* a, int nx, int ny, int nz) {
  a->nx = nx, a->ny = ny, a->nz = nz;
  a->a.resize(std::size_t(nx) * ny * nz);
}

}  // namespace detail
}  // namespace fluid
}  // namespace fiv
