// Boykov-Kolmogorov max-flow on 4-grid-neighbour graphs; see the header. The steps follow
// Kolmogorov's maxflow.cpp (libmaxflow 3.0x): growth of the source and sink search trees from
// the active nodes, augmentation along the found path, adoption of the orphans with the
// timestamp / distance heuristics. Only the graph storage differs: four arc slots per node, the
// reverse of slot d of node i being slot (d + 2) % 4 of its neighbour.
#include "fluid_in_video/stereo/grid_maxflow.h"

#include <limits>

namespace fiv {
namespace stereo {

namespace {
constexpr int kInfiniteDist = std::numeric_limits<int>::max();
inline int opposite(int d) { return (d + 2) & 3; }
}  // namespace

void GridMaxflow::reset(int nodes) {
  node_.resize(static_cast<std::size_t>(nodes));
  for (Node& v : node_) {
    v.nbr[0] = v.nbr[1] = v.nbr[2] = v.nbr[3] = -1;
    v.cap[0] = v.cap[1] = v.cap[2] = v.cap[3] = 0;
    v.tr_cap = 0;
    v.next = -1;
    v.ts = v.dist = 0;
    v.parent = kFree;
    v.is_sink = 0;
  }
  orphans_.clear();
  orphan_head_ = 0;
  queue_first_[0] = queue_first_[1] = queue_last_[0] = queue_last_[1] = -1;
  time_ = 0;
  flow_ = 0;
}

void GridMaxflow::setActive(int i) {
  Node& v = node_[i];
  if (v.next >= 0) return;
  if (queue_last_[1] >= 0) node_[queue_last_[1]].next = i;
  else queue_first_[1] = i;
  queue_last_[1] = i;
  v.next = i;
}

int GridMaxflow::nextActive() {
  for (;;) {
    int i = queue_first_[0];
    if (i < 0) {
      queue_first_[0] = i = queue_first_[1];
      queue_last_[0] = queue_last_[1];
      queue_first_[1] = queue_last_[1] = -1;
      if (i < 0) return -1;
    }
    Node& v = node_[i];
    if (v.next == i) queue_first_[0] = queue_last_[0] = -1;
    else queue_first_[0] = v.next;
    v.next = -1;
    if (v.parent != kFree) return i;
  }
}

void GridMaxflow::augment(int s, int d) {
  const int t = node_[s].nbr[d];
  int bottleneck = node_[s].cap[d];
  int i = s;
  for (;;) {  // source tree: arcs parent -> i
    const Node& v = node_[i];
    if (v.parent == kTerminal) break;
    const int p = v.nbr[v.parent];
    const int c = node_[p].cap[opposite(v.parent)];
    if (bottleneck > c) bottleneck = c;
    i = p;
  }
  if (bottleneck > node_[i].tr_cap) bottleneck = node_[i].tr_cap;
  i = t;
  for (;;) {  // sink tree: arcs i -> parent
    const Node& v = node_[i];
    if (v.parent == kTerminal) break;
    const int c = v.cap[v.parent];
    if (bottleneck > c) bottleneck = c;
    i = v.nbr[v.parent];
  }
  if (bottleneck > -node_[i].tr_cap) bottleneck = -node_[i].tr_cap;

  node_[t].cap[opposite(d)] += bottleneck;
  node_[s].cap[d] -= bottleneck;
  i = s;
  for (;;) {
    Node& v = node_[i];
    if (v.parent == kTerminal) break;
    const int a = v.parent, p = v.nbr[a];
    v.cap[a] += bottleneck;
    int& back = node_[p].cap[opposite(a)];
    back -= bottleneck;
    if (back == 0) orphan(i);
    i = p;
  }
  node_[i].tr_cap -= bottleneck;
  if (node_[i].tr_cap == 0) orphan(i);
  i = t;
  for (;;) {
    Node& v = node_[i];
    if (v.parent == kTerminal) break;
    const int a = v.parent, p = v.nbr[a];
    node_[p].cap[opposite(a)] += bottleneck;
    v.cap[a] -= bottleneck;
    if (v.cap[a] == 0) orphan(i);
    i = p;
  }
  node_[i].tr_cap += bottleneck;
  if (node_[i].tr_cap == 0) orphan(i);
  flow_ += bottleneck;
}

// Re-attaches orphan i to its tree (the source tree when kSinkTree is false) through the
// neighbour with the shortest path to the terminal, or frees it (BK 2004, section 3.2.3).
// The two trees differ only in the arc direction: j -> i for the source tree, i -> j for the sink.
template <bool kSinkTree>
void GridMaxflow::processOrphan(int i) {
  Node& v = node_[i];
  const auto tree_arc = [&](int d) { return kSinkTree ? v.cap[d] : node_[v.nbr[d]].cap[opposite(d)]; };
  int d_min = kInfiniteDist, a_min = -1;
  for (int d = 0; d < 4; ++d) {
    const int j = v.nbr[d];
    if (j < 0 || tree_arc(d) == 0) continue;
    const Node& w = node_[j];
    if ((w.is_sink != 0) != kSinkTree || w.parent == kFree) continue;
    int dist = 0, k = j;
    for (;;) {  // origin of j
      Node& u = node_[k];
      if (u.ts == time_) {
        dist += u.dist;
        break;
      }
      const int a = u.parent;
      ++dist;
      if (a == kTerminal) {
        u.ts = time_;
        u.dist = 1;
        break;
      }
      if (a == kOrphan) {
        dist = kInfiniteDist;
        break;
      }
      k = u.nbr[a];
    }
    if (dist < kInfiniteDist) {
      if (dist < d_min) {
        a_min = d;
        d_min = dist;
      }
      for (k = j; node_[k].ts != time_; k = node_[k].nbr[node_[k].parent]) {
        node_[k].ts = time_;
        node_[k].dist = dist--;
      }
    }
  }
  if (a_min >= 0) {
    v.parent = static_cast<std::uint8_t>(a_min);
    v.ts = time_;
    v.dist = d_min + 1;
    return;
  }
  v.parent = kFree;
  for (int d = 0; d < 4; ++d) {
    const int j = v.nbr[d];
    if (j < 0) continue;
    Node& w = node_[j];
    if ((w.is_sink != 0) != kSinkTree || w.parent == kFree) continue;
    if (tree_arc(d)) setActive(j);
    if (w.parent != kTerminal && w.parent != kOrphan && w.nbr[w.parent] == i) orphan(j);
  }
}

long long GridMaxflow::maxflow() {
  const int n = static_cast<int>(node_.size());
  queue_first_[0] = queue_first_[1] = queue_last_[0] = queue_last_[1] = -1;
  orphans_.clear();
  orphan_head_ = 0;
  time_ = 0;
  // Greedy pre-pass (not in libmaxflow): push along every path source -> i -> j -> sink of two
  // grid nodes before the trees are grown. Any feasible flow is a valid start for BK, so the
  // max-flow value and the min cut are unchanged (test_stereo_core); on the expansion graphs
  // most of the flow goes along such paths, which BK finds one tree step at a time, each
  // saturation making an orphan to adopt.
  for (int i = 0; i < n; ++i) {
    Node& v = node_[i];
    for (int d = 0; d < 4 && v.tr_cap > 0; ++d) {
      const int j = v.nbr[d];
      if (j < 0 || v.cap[d] == 0) continue;
      Node& w = node_[j];
      if (w.tr_cap >= 0) continue;
      int f = v.tr_cap < v.cap[d] ? v.tr_cap : v.cap[d];
      if (f > -w.tr_cap) f = -w.tr_cap;
      v.tr_cap -= f;
      v.cap[d] -= f;
      w.cap[opposite(d)] += f;
      w.tr_cap += f;
      flow_ += f;
    }
  }
  for (int i = 0; i < n; ++i) {
    Node& v = node_[i];
    v.next = -1;
    v.ts = 0;
    if (v.tr_cap > 0) {
      v.is_sink = 0;
      v.parent = kTerminal;
      setActive(i);
      v.dist = 1;
    } else if (v.tr_cap < 0) {
      v.is_sink = 1;
      v.parent = kTerminal;
      setActive(i);
      v.dist = 1;
    } else {
      v.parent = kFree;
    }
  }
  int current = -1;
  for (;;) {
    int i = current;
    if (i >= 0) {
      node_[i].next = -1;
      if (node_[i].parent == kFree) i = -1;
    }
    if (i < 0) {
      i = nextActive();
      if (i < 0) break;
    }
    Node& v = node_[i];
    // w (v's neighbour in direction d) hangs from v in v's tree, one step further from the terminal.
    const auto adopt = [&v](Node& w, int d) {
      w.parent = static_cast<std::uint8_t>(opposite(d));
      w.ts = v.ts;
      w.dist = v.dist + 1;
    };
    int hit = -1;
    if (!v.is_sink) {  // grow the source tree along arcs i -> j
      for (int d = 0; d < 4; ++d) {
        const int j = v.nbr[d];
        if (j < 0 || v.cap[d] == 0) continue;
        Node& w = node_[j];
        if (w.parent == kFree) {
          w.is_sink = 0;
          adopt(w, d);
          setActive(j);
        } else if (w.is_sink) {
          hit = d;
          break;
        } else if (w.ts <= v.ts && w.dist > v.dist) {
          adopt(w, d);
        }
      }
    } else {  // grow the sink tree along arcs j -> i
      for (int d = 0; d < 4; ++d) {
        const int j = v.nbr[d];
        if (j < 0) continue;
        Node& w = node_[j];
        if (w.cap[opposite(d)] == 0) continue;
        if (w.parent == kFree) {
          w.is_sink = 1;
          adopt(w, d);
          setActive(j);
        } else if (!w.is_sink) {
          hit = d;
          break;
        } else if (w.ts <= v.ts && w.dist > v.dist) {
          adopt(w, d);
        }
      }
    }
    ++time_;
    if (hit < 0) {
      current = -1;
      continue;
    }
    v.next = i;  // keeps i flagged active while it is processed
    current = i;
    if (!v.is_sink) augment(i, hit);
    else augment(v.nbr[hit], opposite(hit));
    while (orphan_head_ < orphans_.size()) {
      const int o = orphans_[orphan_head_++];
      if (node_[o].is_sink) processOrphan<true>(o);
      else processOrphan<false>(o);
    }
    orphans_.clear();
    orphan_head_ = 0;
  }
  return flow_;
}

}  // namespace stereo
}  // namespace fiv
