// GridMaxflow (our grid-specialised Boykov-Kolmogorov) against Debian's libmaxflow on random
// 4-grid graphs: the same max-flow value, and the cut it returns has exactly that capacity
// (so it is a minimum cut, not only the right number).
#include "fluid_in_video/stereo/grid_maxflow.h"

#include <maxflow.h>

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace {

struct RandomGridGraph {
  int n = 0;
  std::vector<int> src, snk;          // terminal capacities per node
  struct Pair { int i, d, j, cap_ij, cap_ji; };
  std::vector<Pair> pairs;
};

// Nodes on a w x h grid where each pixel is a node with probability `fill` (the expansion
// graphs are bands of pixels with holes); capacities uniform in [0, max_cap], some zero.
RandomGridGraph makeGraph(std::mt19937* rng, int w, int h, double fill, int max_cap) {
  std::uniform_real_distribution<double> u(0, 1);
  std::uniform_int_distribution<int> cap(0, max_cap);
  RandomGridGraph g;
  std::vector<int> id(static_cast<std::size_t>(w) * h, -1);
  for (int k = 0; k < w * h; ++k)
    if (u(*rng) < fill) id[k] = g.n++;
  g.src.resize(g.n);
  g.snk.resize(g.n);
  for (int k = 0; k < g.n; ++k) {
    g.src[k] = u(*rng) < 0.5 ? cap(*rng) : 0;
    g.snk[k] = u(*rng) < 0.5 ? cap(*rng) : 0;
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int i = id[y * w + x];
      if (i < 0) continue;
      if (x + 1 < w && id[y * w + x + 1] >= 0) g.pairs.push_back({i, 0, id[y * w + x + 1], cap(*rng), cap(*rng)});
      if (y + 1 < h && id[(y + 1) * w + x] >= 0) g.pairs.push_back({i, 1, id[(y + 1) * w + x], cap(*rng), cap(*rng)});
    }
  return g;
}

TEST(GridMaxflow, SameMinCutAsLibmaxflowOnRandomGridGraphs) {
  std::mt19937 rng(20081215);
  fiv::stereo::GridMaxflow grid;  // reused across graphs, as in the stereo moves
  int nontrivial = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int w = 2 + trial % 37, h = 2 + (trial * 7) % 29;
    const double fill = trial % 3 == 0 ? 1.0 : 0.6 + 0.1 * (trial % 4);
    const int max_cap = trial % 2 ? 10 : 1000;
    const RandomGridGraph rg = makeGraph(&rng, w, h, fill, max_cap);
    if (rg.n == 0) continue;
    maxflow::Graph<int, int, int> bk(rg.n, 2 * static_cast<int>(rg.pairs.size()) + 1);
    bk.add_node(rg.n);
    grid.reset(rg.n);
    for (int k = 0; k < rg.n; ++k) {
      bk.add_tweights(k, rg.src[k], rg.snk[k]);
      grid.addTerminal(k, rg.src[k], rg.snk[k]);
    }
    for (const auto& p : rg.pairs) {
      bk.add_edge(p.i, p.j, p.cap_ij, p.cap_ji);
      grid.setPair(p.i, p.d, p.j, p.cap_ij, p.cap_ji);
    }
    const long long f_bk = bk.maxflow();
    const long long f_grid = grid.maxflow();
    ASSERT_EQ(f_grid, f_bk) << "trial " << trial << " (" << w << "x" << h << ", " << rg.n << " nodes)";
    // Capacity of the returned cut: source side S (not in the sink set), sink side T.
    long long cut = 0;
    for (int k = 0; k < rg.n; ++k) {
      if (grid.inSinkSet(k)) cut += rg.src[k];  // source -> k cut
      else cut += rg.snk[k];                    // k -> sink cut
    }
    for (const auto& p : rg.pairs) {
      const bool ti = grid.inSinkSet(p.i), tj = grid.inSinkSet(p.j);
      if (!ti && tj) cut += p.cap_ij;
      if (ti && !tj) cut += p.cap_ji;
    }
    EXPECT_EQ(cut, f_bk) << "trial " << trial;
    if (f_bk > 0) ++nontrivial;
  }
  EXPECT_GT(nontrivial, 250);  // the graphs are not trivially cut
}

TEST(GridMaxflow, RepeatedTerminalCapacitiesAddUp) {
  // Node 0 -- node 1 (right), capacities 5 / 5; source 3 + 4 into node 0, sink 2 + 6 out of 1.
  fiv::stereo::GridMaxflow g;
  g.reset(2);
  g.setPair(0, 0, 1, 5, 5);
  g.addTerminal(0, 3, 0);
  g.addTerminal(0, 4, 1);  // net source 6 after the 1 to the sink is paid (flow 1)
  g.addTerminal(1, 0, 2);
  g.addTerminal(1, 0, 6);
  // Flow: 1 (node 0's own s-t) + min(6, 5, 8) = 6.
  EXPECT_EQ(g.maxflow(), 6);
  EXPECT_FALSE(g.inSinkSet(0));
  EXPECT_TRUE(g.inSinkSet(1));
}

}  // namespace
