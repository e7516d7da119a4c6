// Fuzz target: readPcd (ascii, binary, binary_compressed with LZF) on arbitrary file contents.
#include <cstdint>

#include "fuzz_input_file.hpp"
#include "legslam/core/error.hpp"
#include "legslam/io/point_cloud_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  legslam::fuzz::InputFile file(data, size);
  if (!file.ok()) return 0;
  try {
    size_t dropped = 0;
    legslam::io::readPcd(file.path(), &dropped);
  } catch (const legslam::Error&) {
  }
  return 0;
}
