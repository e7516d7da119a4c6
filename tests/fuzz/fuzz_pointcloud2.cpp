// Fuzz target: decodePointCloud2 on an arbitrary field layout and bytes. Input layout:
//   [0]      number of fields n (mod 9)
//   n x 4    field: name index (mod the list below), offset, datatype, count (mod 4)
//   2+2+1+2  width (uint16), height (uint16), point_step (uint8), row_step (uint16), little endian
//   1        flags: bit 0 big endian
//   rest     point data
// Any input must either decode or throw legslam::Error; everything else (crash, other exception,
// sanitizer report) is a bug.
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "legslam/core/error.hpp"
#include "legslam/io/pointcloud2.hpp"

namespace {
const char* const kNames[] = {"x", "y", "z", "intensity", "ring", "time", "t", "timestamp", "i",
                              "reflectivity", "channel", "laser_id", "time_stamp", "offset_time", "rgb", ""};
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  size_t at = 0;
  auto byte = [&]() -> uint8_t { return at < size ? data[at++] : 0; };
  auto u16 = [&]() -> uint16_t {
    const uint16_t lo = byte();
    return static_cast<uint16_t>(lo | (byte() << 8));
  };
  std::vector<legslam::io::PointFieldDesc> fields(byte() % 9);
  for (auto& f : fields) {
    f.name = kNames[byte() % (sizeof(kNames) / sizeof(kNames[0]))];
    f.offset = byte();
    f.datatype = byte();
    f.count = byte() % 4;
  }
  const uint32_t width = u16(), height = u16(), point_step = byte(), row_step = u16();
  const bool big_endian = byte() & 1;
  const uint8_t* points = data + std::min(at, size);
  const size_t points_size = size - std::min(at, size);
  try {
    size_t dropped = 0;
    const legslam::Scan scan = legslam::io::decodePointCloud2(fields, points, points_size, width, height, point_step,
                                                              row_step, big_endian, 1000.0, "fuzz", &dropped);
    if (scan.points.size() + dropped > static_cast<size_t>(width) * height) __builtin_trap();
    for (const auto& p : scan.points)
      if (!(p.time >= 0)) __builtin_trap();  // the contract: offsets from the earliest kept point
  } catch (const legslam::Error&) {
  }
  return 0;
}
