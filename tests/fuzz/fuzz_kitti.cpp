// Fuzz target: readKittiBin (float32 x y z intensity records) on arbitrary file contents.
#include <cstdint>

#include "fuzz_input_file.hpp"
#include "legslam/core/error.hpp"
#include "legslam/io/point_cloud_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  legslam::fuzz::InputFile file(data, size);
  if (!file.ok()) return 0;
  try {
    const legslam::Scan scan = legslam::io::readKittiBin(file.path());
    if (scan.points.size() > size / 16) __builtin_trap();
  } catch (const legslam::Error&) {
  }
  return 0;
}
