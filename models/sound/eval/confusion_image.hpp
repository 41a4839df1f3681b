// Renders a confusion matrix as a PNG: rows = true class, columns = predicted, cells shaded by the
// row-normalised share and labelled with the count.
#pragma once
#include <filesystem>

#include "models/sound/eval/metrics.hpp"

namespace startle::sound::eval {

void write_confusion_png(const Metrics& m, const std::filesystem::path& file);

}  // namespace startle::sound::eval
