// k-fold assignment that never splits a recording: every clip of one group gets the same fold.
// Groups are dealt per class, largest first, to the fold with the fewest clips of that class, so
// each fold holds a similar share of every class (stratified) as far as whole recordings allow.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace startle::sound::eval {

// labels[i], groups[i] per clip; returns fold[i] in 0..k-1. A group that spans several labels is
// placed once (by its first clip's label). Deterministic for a given seed.
std::vector<int> grouped_folds(const std::vector<int>& labels, const std::vector<std::string>& groups, int k, std::uint64_t seed);

}  // namespace startle::sound::eval
