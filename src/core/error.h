// mrid's one exception type. Every message names the file (and the line, column,
// variable or manifest key) it is about, because users read it on a terminal
// while looking at a folder of bench files.
#pragma once
#include <stdexcept>
#include <string>

namespace mrid {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace mrid
