// A separate project using an installed legslam through find_package(legslam).
#include <iostream>
#include "legslam/io/config_loader.hpp"
#include "legslam/core/estimator/estimator.hpp"
int main() {
  auto c = legslam::io::parseConfig("kinematic: {mode: off}", "inline");
  legslam::Estimator e(c.estimator);
  std::cout << legslam::toString(c.estimator.kinematic.mode) << " " << e.diagnostics().scans << "\n";
}
