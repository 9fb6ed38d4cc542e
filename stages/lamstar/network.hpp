// The modified LAMSTAR network of thesis chapter 6 (6.4-6.8) for one camera: ten Kohonen SOM modules,
// one per strip of the pre-processed window (layout.hpp, preprocess.hpp), correlation links (C-links)
// between the winners of every two modules and from each module's winner to the output layer of two
// neurons, face and non-face.
//
// Modules (6.5-6.6). Sub-patterns and weights are unit vectors (6.9: mapped to [-1, 1], lengths set to
// 1). The winner is the neuron of the largest output k_j = w_j . x (eq. 6.1-6.2), which for unit vectors
// is the one at the least Euclidean distance (eq. 6.4-6.5, d^2 = 2 - 2 w.x). The outputs are computed on
// the project's kernels (kernels::Table::bank_dot_max): weights quantized to int16 (round(w * 16384)),
// the query as 2e - 255, exact integer dot products, the cosine from the two lengths.
//
// Storage (6.7). For each training sub-pattern the module's winner is found; within the tolerance
// epsilon (Euclidean distance between unit vectors) the winner and its neighbours move towards it
// (eq. 6.6-6.7, Gaussian hat exp(-|j - winner|^2 / (2 sigma^2)) over the neurons' indices, in order of
// creation; each moved weight renormalized); otherwise the sub-pattern is stored as a new neuron, the
// first free one. The thesis gives no learning schedule; ours: neuron j's rate is
// max(alpha_min, alpha / (1 + wins_j)) times the hat, so a neuron is about the mean of what it won.
// Where the thesis's module "fails" (no free neuron left: raise the tolerance or add neurons), ours
// moves the nearest neuron as if it had matched and counts it (Module::overflow), so a training always
// ends; the counts are reported. Faces are stored first, then the background (6.9's order: the user's
// training, then the background training), each set in a seeded random order.
//
// C-links (6.7, eq. 6.8). A separate pass over every training pattern with the modules fixed: a module
// whose winner matches (within the tolerance: "a win (successful match)") links its winner to the
// output neuron of the pattern's class, and every two such modules link their winners for that class;
// a module without a match links its "no match" to that class instead ("a nose or not"); each time
// C <- C - beta (C - C_max) if C != 0, else C <- 1 (the reward of eq. 6.8: a link strengthens towards
// C_max with every co-activation). Where the modules' winners sit far from every stored pattern (most
// background windows), that "no match" is what speaks for the non-face neuron.
//
// Detection (6.8). For a window, each module's winner k_i and its match strength
// m_i = max(0, 1 - d_i / (reach * epsilon)) (1 for a perfect match, 0 beyond the reach).
// The output layer's two neurons sum the links of the winners:
//   A_c = sum_i (m_i L^i_c[k_i] + (1 - m_i) L^i_c[none]) + 2 / (M - 1) sum_{i<j} m_i m_j C^{ij}_c[k_i, k_j]
// (the pair term scaled to the module term's range), and the larger wins (winner-take-all). The margin
// (A_face - A_nonface) / (2 M C_max), in [-1, 1], ranks windows; a window is a face when its margin is
// above the threshold (0: the face neuron wins).
#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "headtrack/kernels/kernels.hpp"
#include "lamstar/layout.hpp"
#include "lamstar/preprocess.hpp"

namespace headtrack::lamstar {

enum Class : uint8_t { kFace = 0, kNonFace = 1 };

// The network's parameters (the thesis gives the structure, not these values: each says where it
// comes from). Stored with the model.
struct LamstarParams {
  cv::Size window{kThesisWindowW, kThesisWindowH};  // 6.9: 64 x 85
  int max_neurons = 30;                             // 6.9: "five to thirty" outputs per module
  double tolerance = 0.55;  // epsilon of 6.7: Euclidean distance between unit sub-vectors
  double alpha = 1.0;       // eq. 6.6 (see the schedule above)
  double alpha_min = 0.01;
  double sigma = 1.0;      // eq. 6.7, in neuron indices
  double c_max = 10.0;     // eq. 6.8
  double beta = 0.1;       // eq. 6.8, the reward coefficient
  double reach = 1.5;      // retrieval: a winner counts up to reach * tolerance
  double threshold = 0.0;  // a face: margin above it
  uint64_t seed = 1;       // the presentation order
};

struct Module {
  size_t offset = 0, length = 0;   // the strip in the gathered window
  size_t used = 0;                 // neurons stored (<= max_neurons)
  std::vector<float> weights;      // used x length, unit vectors
  std::vector<int16_t> quantized;  // round(weights * 16384), for the kernel
  std::vector<double> qnorm;       // the length of each quantized vector
  std::vector<uint32_t> wins;      // storage wins per neuron
  uint32_t overflow = 0;           // sub-patterns merged into the nearest neuron of a full module
  // [class][neuron]: the C-links to the output layer; [class][used]: the "no match" link.
  std::array<std::vector<float>, 2> links;
};

// The winner of one module for one window.
struct ModuleWinner {
  int32_t neuron = -1;  // -1: no neuron, or a window strip without contrast
  double distance = 2;  // Euclidean, between unit vectors
  double strength = 0;  // m of the comment above
};

struct Output {
  double face = 0, nonface = 0;  // A_face, A_nonface
  double margin = -1;            // (A_face - A_nonface) / (2 M C_max)
  bool is_face(double threshold) const { return face > nonface && margin > threshold; }
};

class Network {
 public:
  Network(const WindowLayout& layout, const LamstarParams& params);

  const LamstarParams& params() const { return params_; }
  const WindowLayout& layout() const { return *layout_; }
  const std::vector<Module>& modules() const { return modules_; }
  std::vector<Module>& modules() { return modules_; }
  // Pair links of modules i < j: [class][k * used_j + l].
  const std::array<std::vector<float>, 2>& pair_links(size_t i, size_t j) const {
    return pairs_[pair_index(i, j)];
  }
  std::array<std::vector<float>, 2>& pair_links(size_t i, size_t j) { return pairs_[pair_index(i, j)]; }

  // Each module's winner for a pre-processed window.
  void winners(const Preprocessor& window, const kernels::Table& k, std::vector<ModuleWinner>& out) const;
  Output evaluate(const std::vector<ModuleWinner>& winners) const;
  Output evaluate(const Preprocessor& window, const kernels::Table& k,
                  std::vector<ModuleWinner>& scratch) const {
    winners(window, k, scratch);
    return evaluate(scratch);
  }

  // Training, in this order: store() every pattern, then finish_storage(), then link() every pattern.
  void store(const Preprocessor& window, const kernels::Table& k);
  void finish_storage();
  // beta: the reward coefficient for this pattern's class (see Trainer::train).
  void link(const Preprocessor& window, Class c, double beta, const kernels::Table& k,
            std::vector<ModuleWinner>& scratch);

  void set_threshold(double t) { params_.threshold = t; }
  // For a copied network: the layout it refers to (the same strips as its own).
  void set_layout(const WindowLayout& layout) { layout_ = &layout; }

  // Rebuilds the quantized weights and their lengths from the float weights (after loading).
  void quantize();

 private:
  size_t pair_index(size_t i, size_t j) const;  // i < j
  void quantize(Module& m, size_t neuron) const;
  double strength(double distance) const;

  const WindowLayout* layout_;
  LamstarParams params_;
  std::vector<Module> modules_;
  std::vector<std::array<std::vector<float>, 2>> pairs_;
};

inline constexpr double kWeightScale = 16384.0;  // |w_i| <= 1 -> |q_i| <= 16384

}  // namespace headtrack::lamstar
