#include "net/training.hpp"

#include "net/rng.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace headtrack::net {

SomBank train_recognizer(const SomBank& training) {
  const size_t n = training.count();
  const size_t len = training.length();
  SomBank out(training.width(), training.height(), (n + 1) / 2);
  std::vector<uint8_t> avg(len);
  for (size_t i = 0; i + 1 < n; i += 2) {
    const uint8_t* a = training.vector(i);
    const uint8_t* b = training.vector(i + 1);
    for (size_t j = 0; j < len; ++j)
      avg[j] = static_cast<uint8_t>((unsigned{a[j]} + unsigned{b[j]} + 1u) >> 1);
    out.push_back(avg.data());
  }
  if (n % 2 == 1) out.push_back(training.vector(n - 1));
  return out;
}

namespace {

// The epochs and the convergence phase of train_som, from the map `weights` (floats) and `rounded` (its
// bytes) as they are.
void run_som(std::vector<float>& weights, SomBank& rounded, const SomBank& training, const SomParams& params,
             SplitMix64& rng, const kernels::Table& kernels) {
  const size_t n = training.count();
  const size_t len = training.length();
  const size_t k = rounded.count();
  const double sigma_start =
      params.sigma_start > 0 ? params.sigma_start : std::max(1.0, static_cast<double>(k) / 32);
  const double sigma_end = std::min(params.sigma_end, sigma_start);
  std::vector<size_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = i;

  for (int e = 0; e < params.epochs; ++e) {
    const double t = params.epochs == 1 ? 1.0 : static_cast<double>(e) / (params.epochs - 1);
    const double alpha = params.alpha_start * std::pow(params.alpha_end / params.alpha_start, t);
    const double sigma = sigma_start * std::pow(sigma_end / sigma_start, t);
    const auto reach = static_cast<ptrdiff_t>(std::ceil(3 * sigma));
    rng.shuffle(order);

    for (size_t s : order) {
      const uint8_t* x = training.vector(s);
      const auto win = static_cast<ptrdiff_t>(rounded.winner(x, kernels).index);
      const ptrdiff_t lo = std::max<ptrdiff_t>(0, win - reach);
      const ptrdiff_t hi = std::min<ptrdiff_t>(static_cast<ptrdiff_t>(k) - 1, win + reach);
      for (ptrdiff_t j = lo; j <= hi; ++j) {
        const double d = static_cast<double>(j - win);
        const auto rate = static_cast<float>(alpha * std::exp(-d * d / (2 * sigma * sigma)));
        float* w = weights.data() + static_cast<size_t>(j) * len;
        rounded.rewrite(static_cast<size_t>(j),
                        [&](uint8_t* bytes) { return kernels.som_update(w, x, rate, len, bytes); });
      }
    }
  }
  // Convergence phase: each vector becomes the mean of the training vectors it wins (the limit of
  // eq. 6.6 with a per-vector rate of 1 / wins and no neighbours), which removes the noise the last
  // online updates leave in the weights. Vectors that win nothing keep their place on the map.
  std::vector<double> acc(k * len);
  std::vector<size_t> wins(k);
  for (int pass = 0; pass < params.centroid_passes; ++pass) {
    std::fill(acc.begin(), acc.end(), 0.0);
    std::fill(wins.begin(), wins.end(), size_t{0});
    for (size_t s = 0; s < n; ++s) {
      const uint8_t* x = training.vector(s);
      const size_t win = rounded.winner(x, kernels).index;
      ++wins[win];
      double* a = acc.data() + win * len;
      for (size_t i = 0; i < len; ++i) a[i] += x[i];
    }
    for (size_t j = 0; j < k; ++j) {
      if (wins[j] == 0) continue;
      const double* a = acc.data() + j * len;
      const auto count = static_cast<double>(wins[j]);
      rounded.rewrite(j, [&](uint8_t* bytes) {
        uint32_t sum = 0;
        for (size_t i = 0; i < len; ++i) {
          bytes[i] = kernels::weight_to_byte(static_cast<float>(a[i] / count));
          sum += bytes[i];
        }
        return sum;
      });
    }
  }
}

}  // namespace

SomBank train_som(const SomBank& training, size_t k, const SomParams& params, uint64_t seed,
                  const kernels::Table& kernels) {
  const size_t n = training.count();
  const size_t len = training.length();
  if (n == 0) throw std::invalid_argument("SOM training: the training set is empty");
  if (k == 0) throw std::invalid_argument("SOM training: the map needs at least one vector");
  if (params.epochs < 1) throw std::invalid_argument("SOM training: epochs must be at least 1");

  SplitMix64 rng(seed);
  // Weights in floating point for the updates, and their rounded bytes (with sums) for the winner search.
  std::vector<float> weights(k * len);
  SomBank rounded(training.width(), training.height(), k);
  for (size_t j = 0; j < k; ++j) {
    const double pos =
        (static_cast<double>(j) + rng.unit()) * static_cast<double>(n) / static_cast<double>(k);
    const size_t src = std::min(n - 1, static_cast<size_t>(pos));
    const uint8_t* v = training.vector(src);
    for (size_t i = 0; i < len; ++i) weights[j * len + i] = v[i];
    rounded.push_back(v);
  }

  run_som(weights, rounded, training, params, rng, kernels);
  return rounded;
}

SomBank continue_som(const SomBank& map, const SomBank& training, const SomParams& params, uint64_t seed,
                     const kernels::Table& kernels) {
  if (training.count() == 0) throw std::invalid_argument("SOM training: the training set is empty");
  if (map.count() == 0) throw std::invalid_argument("SOM training: the map to continue is empty");
  if (map.width() != training.width() || map.height() != training.height())
    throw std::invalid_argument("SOM training: the map and the training set differ in face size");
  if (params.epochs < 1) throw std::invalid_argument("SOM training: epochs must be at least 1");
  SplitMix64 rng(seed);
  std::vector<float> weights(map.data().begin(), map.data().end());
  SomBank rounded = map;
  run_som(weights, rounded, training, params, rng, kernels);
  return rounded;
}

double quantization_error(const SomBank& bank, const SomBank& samples, const kernels::Table& kernels) {
  if (bank.width() != samples.width() || bank.height() != samples.height()) {
    throw std::invalid_argument("quantization error: the bank and the samples differ in face size");
  }
  if (samples.empty()) return 0.0;
  double total = 0;
  for (size_t i = 0; i < samples.count(); ++i) total += bank.winner(samples.vector(i), kernels).sad;
  return total / static_cast<double>(samples.count()) / (static_cast<double>(bank.length()) * 255.0) * 100.0;
}

}  // namespace headtrack::net
