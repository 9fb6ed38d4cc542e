#include "lamstar/network.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace headtrack::lamstar {

Network::Network(const WindowLayout& layout, const LamstarParams& params)
    : layout_(&layout), params_(params) {
  if (params.max_neurons < 1 || params.max_neurons > 256)
    throw std::invalid_argument("LAMSTAR: max_neurons must be in [1, 256]");
  if (!(params.tolerance > 0 && params.tolerance <= 2))
    throw std::invalid_argument("LAMSTAR: tolerance must be in (0, 2]");
  if (!(params.c_max >= 1) || !(params.beta > 0 && params.beta <= 1))
    throw std::invalid_argument("LAMSTAR: c_max >= 1 and beta in (0, 1]");
  if (!(params.reach > 0)) throw std::invalid_argument("LAMSTAR: reach must be positive");
  modules_.resize(layout.strips());
  for (size_t i = 0; i < modules_.size(); ++i) {
    modules_[i].offset = layout.strip_offset(i);
    modules_[i].length = layout.strip_length(i);
  }
  pairs_.resize(modules_.size() * (modules_.size() - 1) / 2);
}

size_t Network::pair_index(size_t i, size_t j) const {
  // Row-major upper triangle without the diagonal.
  const size_t m = modules_.size();
  return i * (2 * m - i - 1) / 2 + (j - i - 1);
}

double Network::strength(double distance) const {
  return std::max(0.0, 1.0 - distance / (params_.reach * params_.tolerance));
}

void Network::quantize(Module& m, size_t neuron) const {
  const float* w = m.weights.data() + neuron * m.length;
  int16_t* q = m.quantized.data() + neuron * m.length;
  double sq = 0;
  for (size_t i = 0; i < m.length; ++i) {
    const double v =
        std::clamp(std::nearbyint(static_cast<double>(w[i]) * kWeightScale), -kWeightScale, kWeightScale);
    q[i] = static_cast<int16_t>(v);
    sq += v * v;
  }
  m.qnorm[neuron] = std::sqrt(sq);
}

void Network::quantize() {
  for (Module& m : modules_) {
    m.quantized.assign(m.used * m.length, 0);
    m.qnorm.assign(m.used, 0.0);
    for (size_t k = 0; k < m.used; ++k) quantize(m, k);
  }
}

void Network::winners(const Preprocessor& window, const kernels::Table& k,
                      std::vector<ModuleWinner>& out) const {
  out.resize(modules_.size());
  const int16_t* q = window.query();
  const std::vector<double>& norms = window.norms();
  for (size_t i = 0; i < modules_.size(); ++i) {
    const Module& m = modules_[i];
    ModuleWinner& w = out[i];
    w = {};
    if (m.used == 0 || norms[i] == 0) continue;
    const kernels::DotWinner d = k.bank_dot_max(q + m.offset, m.quantized.data(), m.used, m.length, m.length);
    const double cosine = static_cast<double>(d.dot) / (m.qnorm[d.index] * norms[i]);
    w.neuron = static_cast<int32_t>(d.index);
    w.distance = std::sqrt(std::max(0.0, 2.0 - 2.0 * cosine));
    w.strength = strength(w.distance);
  }
}

Output Network::evaluate(const std::vector<ModuleWinner>& win) const {
  Output o;
  const size_t m = modules_.size();
  double a[2] = {0, 0}, pair[2] = {0, 0};
  for (size_t i = 0; i < m; ++i) {
    const Module& mod = modules_[i];
    const double s_i = win[i].strength;
    // The module's "no match" (its last link) counts for what the window is not.
    for (size_t c = 0; c < 2; ++c) a[c] += (1.0 - s_i) * mod.links[c][mod.used];
    if (s_i <= 0) continue;
    const auto ki = static_cast<size_t>(win[i].neuron);
    for (size_t c = 0; c < 2; ++c) a[c] += s_i * mod.links[c][ki];
    for (size_t j = i + 1; j < m; ++j) {
      if (win[j].strength <= 0) continue;
      const auto kj = static_cast<size_t>(win[j].neuron);
      const auto& p = pair_links(i, j);
      const size_t at = ki * modules_[j].used + kj;
      const double s = win[i].strength * win[j].strength;
      pair[0] += s * p[0][at];
      pair[1] += s * p[1][at];
    }
  }
  const double scale = m > 1 ? 2.0 / static_cast<double>(m - 1) : 0.0;
  o.face = a[0] + scale * pair[0];
  o.nonface = a[1] + scale * pair[1];
  o.margin = (o.face - o.nonface) / (2.0 * static_cast<double>(m) * params_.c_max);
  return o;
}

void Network::store(const Preprocessor& window, const kernels::Table& k) {
  const int16_t* q = window.query();
  const std::vector<double>& norms = window.norms();
  const auto reach = static_cast<ptrdiff_t>(std::ceil(3 * params_.sigma));
  for (size_t i = 0; i < modules_.size(); ++i) {
    Module& m = modules_[i];
    if (norms[i] == 0) continue;
    const double inv = 1.0 / norms[i];
    const int16_t* x = q + m.offset;
    size_t winner = 0;
    bool matched = false;
    if (m.used > 0) {
      const kernels::DotWinner d = k.bank_dot_max(x, m.quantized.data(), m.used, m.length, m.length);
      const double cosine = static_cast<double>(d.dot) / (m.qnorm[d.index] * norms[i]);
      const double dist = std::sqrt(std::max(0.0, 2.0 - 2.0 * cosine));
      winner = d.index;
      matched = dist <= params_.tolerance;
      if (!matched && m.used >= static_cast<size_t>(params_.max_neurons)) {
        ++m.overflow;  // the thesis's failure case: this sub-pattern is not stored
        continue;
      }
    }
    if (!matched) {
      // A new pattern in the first free neuron: x^i itself, as a unit vector.
      m.weights.resize((m.used + 1) * m.length);
      m.quantized.resize((m.used + 1) * m.length);
      m.qnorm.push_back(0);
      m.wins.push_back(1);
      float* w = m.weights.data() + m.used * m.length;
      for (size_t j = 0; j < m.length; ++j) w[j] = static_cast<float>(x[j] * inv);
      quantize(m, m.used);
      ++m.used;
      continue;
    }
    // Eq. 6.6-6.7: the winner and its neighbours move towards x, then back to unit length.
    const ptrdiff_t lo = std::max<ptrdiff_t>(0, static_cast<ptrdiff_t>(winner) - reach);
    const ptrdiff_t hi =
        std::min<ptrdiff_t>(static_cast<ptrdiff_t>(m.used) - 1, static_cast<ptrdiff_t>(winner) + reach);
    for (ptrdiff_t j = lo; j <= hi; ++j) {
      const double dj = static_cast<double>(j - static_cast<ptrdiff_t>(winner));
      const double hat = std::exp(-dj * dj / (2 * params_.sigma * params_.sigma));
      const auto ju = static_cast<size_t>(j);
      const double rate = hat * std::max(params_.alpha_min, params_.alpha / (1.0 + m.wins[ju]));
      float* w = m.weights.data() + ju * m.length;
      double sq = 0;
      for (size_t t = 0; t < m.length; ++t) {
        const double v = w[t] + rate * (x[t] * inv - w[t]);
        w[t] = static_cast<float>(v);
        sq += v * v;
      }
      const double len = std::sqrt(sq);
      if (len > 0) {
        for (size_t t = 0; t < m.length; ++t) w[t] = static_cast<float>(w[t] / len);
      }
      quantize(m, ju);
    }
    ++m.wins[winner];
  }
}

void Network::finish_storage() {
  for (size_t i = 0; i < modules_.size(); ++i) {
    for (auto& l : modules_[i].links) l.assign(modules_[i].used + 1, 0.f);
    for (size_t j = i + 1; j < modules_.size(); ++j) {
      for (auto& p : pair_links(i, j)) p.assign(modules_[i].used * modules_[j].used, 0.f);
    }
  }
}

void Network::link(const Preprocessor& window, Class c, double beta, const kernels::Table& k,
                   std::vector<ModuleWinner>& win) {
  winners(window, k, win);
  const auto reward = [&](float& link) {
    link = link != 0.f ? static_cast<float>(link - beta * (link - params_.c_max)) : 1.f;
  };
  // A win is a successful match: within the storage tolerance.
  const auto matched = [&](size_t i) { return win[i].neuron >= 0 && win[i].distance <= params_.tolerance; };
  for (size_t i = 0; i < modules_.size(); ++i) {
    if (!matched(i)) {
      reward(modules_[i].links[c][modules_[i].used]);
      continue;
    }
    const auto ki = static_cast<size_t>(win[i].neuron);
    reward(modules_[i].links[c][ki]);
    for (size_t j = i + 1; j < modules_.size(); ++j) {
      if (!matched(j)) continue;
      reward(pair_links(i, j)[c][ki * modules_[j].used + static_cast<size_t>(win[j].neuron)]);
    }
  }
}

}  // namespace headtrack::lamstar
