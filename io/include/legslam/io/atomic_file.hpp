#pragma once
// Writing an output file so that its final name only ever holds a complete file: write to path.tmp, then
// rename. A failed write removes the temporary and throws legslam::Error naming the file.
#include <functional>
#include <ostream>
#include <string>

namespace legslam::io {

void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

}  // namespace legslam::io
