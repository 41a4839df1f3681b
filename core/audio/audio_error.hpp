// The one exception type of core/audio: a bad file, a bad buffer or a bad parameter, with a
// message that says which and why.
#pragma once
#include <stdexcept>
#include <string>

namespace startle::audio {

class AudioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace startle::audio
