// Fuzz target: readG2o on arbitrary file contents.
#include <cstdint>

#include "fuzz_input_file.hpp"
#include "legslam/core/error.hpp"
#include "legslam/io/g2o.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  legslam::fuzz::InputFile file(data, size);
  if (!file.ok()) return 0;
  try {
    legslam::io::readG2o(file.path());
  } catch (const legslam::Error&) {
  }
  return 0;
}
