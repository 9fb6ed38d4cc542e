// Training the three banks from the training set (thesis 5.2.2 steps 3-5 and 6.6): the recognizer by
// averaging the training vectors in pairs (512 -> 256), the detector (64) and the tracker (8) by Kohonen
// SOM training. The training set is a SomBank of the 512 face vectors in recording order (the training
// driver collects them; see the thesis's incremental training net).
#pragma once

#include <cstddef>
#include <cstdint>

#include "headtrack/kernels/kernels.hpp"
#include "net/som_bank.hpp"

namespace headtrack::net {

// Vectors 2i and 2i+1 averaged (rounded half up) into vector i; an odd last vector is kept as it is.
// Consecutive training vectors come from consecutive frames, so each pair is two very close views.
SomBank train_recognizer(const SomBank& training);

// Kohonen SOM training (thesis 6.5-6.6, eq. 6.6-6.7) of a 1-D map. The thesis gives the rule and the
// Gaussian hat neighbourhood exp(-|j - winner|^2 / (2 sigma^2)) but no schedule; ours:
// - the map starts as `k` training vectors picked at evenly spaced places along the recording (each
//   with a seeded offset inside its stretch), so neighbours on the map start as neighbours in time;
// - `epochs` passes over the training set, each in a seeded random order; the learning rate alpha and
//   the neighbourhood width sigma decay geometrically from the first to the last epoch;
// - the winner is found by SAD against the weights rounded to bytes (the metric the bank is used with,
//   and the fast bank kernel); weights are updated in floating point (kernels::Table::som_update, which
//   also rewrites the bytes and their sum in the same pass); the neighbourhood is cut off at
//   3 sigma where its weight is under 1.2 %;
// - a convergence phase after the epochs (centroid_passes): each vector becomes the mean of the
//   training vectors it wins.
struct SomParams {
  int epochs = 20;
  double alpha_start = 0.5;
  double alpha_end = 0.02;
  double sigma_start = 0;   // 0: k / 32, at least 1 (wider starts blurred the map more than they ordered it)
  double sigma_end = 0.3;   // below 0.5 the last epochs move the winner alone (plain competitive learning)
  int centroid_passes = 2;  // then each vector set to the mean of the training vectors it wins, repeated
};

// Deterministic for a given seed (and kernel level: any level gives the same winners).
// Throws std::invalid_argument for an empty training set, k == 0 or epochs < 1.
SomBank train_som(const SomBank& training, size_t k, const SomParams& params, uint64_t seed,
                  const kernels::Table& kernels = kernels::active());

// Continues the training of `map` on another training set with the same schedule (epochs, then the
// convergence phase), starting from map's vectors instead of an initialization from the set: the
// detector-only mode of thesis 5.3.3 trains one detector network on many people "not initializing the
// Detecting NN between training sessions". Deterministic for a seed. std::invalid_argument for an empty
// map or set, or a set of another face size.
SomBank continue_som(const SomBank& map, const SomBank& training, const SomParams& params, uint64_t seed,
                     const kernels::Table& kernels = kernels::active());

// Mean winner SAD of the samples against the bank, as a confidence percentage (0 % when every sample is
// in the bank). Both must have the same face size.
double quantization_error(const SomBank& bank, const SomBank& samples,
                          const kernels::Table& kernels = kernels::active());

}  // namespace headtrack::net
