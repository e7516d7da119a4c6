// `legslam convert BAG OUT.mcap`: a ROS 1 bag as a ROS 2 recording.
#include <iostream>

#include "commands.hpp"
#include "legslam/io/bag_convert.hpp"

namespace legslam::apps {

int runConvert(const ConvertOptions& o) {
  const io::ConvertStats s = io::convertBagToMcap(o.bag, o.out, o.compress);
  std::cout << o.out << ": " << s.messages << " messages\n";
  for (const std::string& line : s.skipped) std::cerr << "legslam: skipped " << line << "\n";
  return 0;
}

}  // namespace legslam::apps
