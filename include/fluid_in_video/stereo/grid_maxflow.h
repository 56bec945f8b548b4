// Boykov-Kolmogorov max-flow (PAMI 2004, the algorithm of Debian's libmaxflow) specialised to
// graphs whose non-terminal arcs join 4-grid neighbours: every node has four arc slots
// (right, down, left, up); slot d of node i and slot (d + 2) % 4 of its neighbour j are each
// other's reverse arc, so no arc lists, sister pointers or per-arc allocation are needed (the
// layout GridCut uses). The search trees, timestamps / distance heuristics and the orphan
// adoption are BK's. Integer capacities. ROS-free.
//
// Why our own: on the expansion-move graphs of graph_cut_stereo.cpp it is faster than
// libmaxflow's Graph<int,int,int> for the same min cuts (docs/stereo.md), and building the
// moves' graphs is cheaper too (no add_edge, no arc lists).
// test_stereo_core checks the flow value and the cut against libmaxflow on random grid graphs.
//
//   GridMaxflow g;
//   g.reset(n);                       // nodes 0..n-1, no arcs, zero terminal capacities
//   g.setPair(i, d, j, cap_ij, cap_ji);  // j is i's neighbour in direction d (0 right, 1 down, 2 left, 3 up)
//   g.addTerminal(i, cap_source, cap_sink);
//   long long f = g.maxflow();
//   bool t = g.inSinkSet(i);          // as libmaxflow's what_segment(i) == SINK (free nodes: source)
#pragma once

#include <cstdint>
#include <vector>

namespace fiv {
namespace stereo {

class GridMaxflow {
 public:
  void reset(int nodes);
  void setPair(int i, int d, int j, int cap_ij, int cap_ji) {
    Node& a = node_[i];
    Node& b = node_[j];
    a.nbr[d] = j;
    a.cap[d] = cap_ij;
    b.nbr[(d + 2) & 3] = i;
    b.cap[(d + 2) & 3] = cap_ji;
  }
  // Adds source -> i and i -> sink capacities (both >= 0), as libmaxflow's add_tweights.
  void addTerminal(int i, int cap_source, int cap_sink) {
    const int delta = node_[i].tr_cap;
    if (delta > 0) cap_source += delta;
    else cap_sink -= delta;
    flow_ += cap_source < cap_sink ? cap_source : cap_sink;
    node_[i].tr_cap = cap_source - cap_sink;
  }
  long long maxflow();
  bool inSinkSet(int i) const { return node_[i].parent != kFree && node_[i].is_sink; }
  int size() const { return static_cast<int>(node_.size()); }

 private:
  static constexpr std::uint8_t kTerminal = 4, kOrphan = 5, kFree = 6;  // parent: 0-3 = arc slot
  struct Node {
    int nbr[4];          // neighbour node per slot, -1 = none
    int cap[4];          // residual capacity of the arc to that neighbour
    int tr_cap;          // > 0: residual from the source, < 0: to the sink
    int next;            // active list: next node, itself when last, -1 = not active
    int ts, dist;        // BK's timestamp and distance-to-terminal heuristics
    std::uint8_t parent; // slot of the arc to the parent, or kTerminal / kOrphan / kFree
    std::uint8_t is_sink;
  };
  void setActive(int i);
  int nextActive();
  void augment(int i, int d);  // path through arc (i, slot d), i in the source tree
  template <bool kSinkTree>
  void processOrphan(int i);
  void orphan(int i) {
    node_[i].parent = kOrphan;
    orphans_.push_back(i);
  }

  std::vector<Node> node_;
  std::vector<int> orphans_;
  std::size_t orphan_head_ = 0;
  int queue_first_[2] = {-1, -1}, queue_last_[2] = {-1, -1};
  int time_ = 0;
  long long flow_ = 0;
};

}  // namespace stereo
}  // namespace fiv
