// The one error type of trial-video making: a trial that cannot be shown (unknown, unfinished,
// without views), unusable media, or an encoder that is missing or fails. Messages say why.
#pragma once
#include <stdexcept>

namespace startle::video {

class VideoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace startle::video
