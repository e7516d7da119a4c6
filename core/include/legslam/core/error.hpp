#pragma once
// The one error type legslam throws at its boundaries (files, topics, fields, config keys).
// Its message names the thing at fault and what was expected; the CLI prints it on one line.
#include <stdexcept>
#include <string>

namespace legslam {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace legslam
