#pragma once
// uvms/gains <-> control::GainSet, for the nodes (controller, observer, optimiser). Header-only
// so that the libraries never see the generated type.

#include <cstddef>

#include "controller/laws.hpp"
#include "dds/topics.hpp"

namespace uvms::node {

inline control::GainSet from_message(const uvms::Gains& m) {
  control::GainSet g;
  for (int i = 0; i < 12; ++i) {
    const auto k = static_cast<std::size_t>(i);
    g.p(i) = m.p()[k];
    g.v(i) = m.v()[k];
    g.x11(i) = m.x11()[k];
    g.x12(i) = m.x12()[k];
    g.x22(i) = m.x22()[k];
    g.w1(i) = m.w1()[k];
    g.w2(i) = m.w2()[k];
    g.lambda(i) = m.lambda()[k];
  }
  g.gamma = m.gamma();
  g.seq = m.seq();
  g.instance = m.instance();
  g.period = m.period_index();
  g.state_seq = m.state_seq();
  g.cost = m.cost();
  g.seed_cost = m.seed_cost();
  g.feasible = m.feasible();
  return g;
}

/// Fills the gain fields, seq, instance, period, state_seq, cost, seed_cost, feasible of m.
inline void to_message(const control::GainSet& g, uvms::Gains& m) {
  for (int i = 0; i < 12; ++i) {
    const auto k = static_cast<std::size_t>(i);
    m.p()[k] = g.p(i);
    m.v()[k] = g.v(i);
    m.x11()[k] = g.x11(i);
    m.x12()[k] = g.x12(i);
    m.x22()[k] = g.x22(i);
    m.w1()[k] = g.w1(i);
    m.w2()[k] = g.w2(i);
    m.lambda()[k] = g.lambda(i);
  }
  m.gamma(g.gamma);
  m.seq(g.seq);
  m.instance(g.instance);
  m.period_index(g.period);
  m.state_seq(g.state_seq);
  m.cost(g.cost);
  m.seed_cost(g.seed_cost);
  m.feasible(g.feasible);
}

}  // namespace uvms::node
