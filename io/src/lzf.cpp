// LZF decompression (the format of liblzf, used by PCD binary_compressed). Format: a control byte c;
// c < 32 starts a literal run of c + 1 bytes; otherwise it is a back reference of length (c >> 5) + 2
// (length 7 + 2 takes an extra length byte) at distance ((c & 31) << 8 | next byte) + 1 behind the output.
#include "legslam/core/error.hpp"
#include "legslam/io/point_cloud_files.hpp"

namespace legslam::io {

std::vector<uint8_t> lzfDecompress(const uint8_t* data, size_t size, size_t expected_size,
                                   const std::string& source) {
  std::vector<uint8_t> out(expected_size);
  size_t ip = 0, op = 0;
  const auto fail = [&](const std::string& why) {
    throw Error(source + ": corrupt LZF data at compressed byte " + std::to_string(ip) + ": " + why);
  };
  while (ip < size) {
    const unsigned ctrl = data[ip++];
    if (ctrl < 32) {
      const size_t len = ctrl + 1;
      if (size - ip < len) fail("literal run past the end of the input");
      if (expected_size - op < len)
        fail("output larger than the declared " + std::to_string(expected_size) + " bytes");
      std::copy(data + ip, data + ip + len, out.begin() + static_cast<std::ptrdiff_t>(op));
      ip += len;
      op += len;
    } else {
      size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= size) fail("back reference length cut off");
        len += data[ip++];
      }
      len += 2;
      if (ip >= size) fail("back reference distance cut off");
      const size_t dist = ((ctrl & 31u) << 8 | data[ip++]) + 1;
      if (dist > op) fail("back reference before the start of the output");
      if (expected_size - op < len)
        fail("output larger than the declared " + std::to_string(expected_size) + " bytes");
      for (size_t k = 0; k < len; ++k, ++op) out[op] = out[op - dist];  // may overlap: byte by byte
    }
  }
  if (op != expected_size)
    throw Error(source + ": LZF data decompresses to " + std::to_string(op) + " bytes, the header declares " +
                std::to_string(expected_size));
  return out;
}

}  // namespace legslam::io
