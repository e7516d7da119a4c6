// Fuzz target: the YAML config loader (parseConfig) on arbitrary text. A loaded config must dump to YAML
// that loads again (dumpConfig's contract).
#include <cstdint>
#include <string>

#include "legslam/core/error.hpp"
#include "legslam/io/config_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  legslam::io::RunConfig config;
  try {
    config = legslam::io::parseConfig(text, "fuzz.yaml");
  } catch (const legslam::Error&) {
    return 0;
  }
  try {
    legslam::io::parseConfig(legslam::io::dumpConfig(config), "dump.yaml");
  } catch (const legslam::Error&) {
    __builtin_trap();  // a config that loaded must survive its own dump
  }
  return 0;
}
