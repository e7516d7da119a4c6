// `legslam config show [FILE]`: the effective configuration (defaults merged with FILE) as loadable YAML.
#include <cstdio>

#include "commands.hpp"
#include "legslam/io/config_loader.hpp"

namespace legslam::apps {

int runConfigShow(const ConfigShowOptions& o) {
  const io::RunConfig config = o.config.empty() ? io::RunConfig{} : io::loadConfig(o.config);
  std::printf("%s", io::dumpConfig(config).c_str());
  return 0;
}

}  // namespace legslam::apps
