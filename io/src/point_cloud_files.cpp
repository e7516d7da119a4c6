#include "legslam/io/point_cloud_files.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "legslam/core/error.hpp"
#include "legslam/io/pointcloud2.hpp"

namespace legslam::io {
namespace {

std::vector<uint8_t> readWholeFile(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(std::string(what) + " file '" + path + "' cannot be opened: " + std::strerror(errno));
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(std::string(what) + " file '" + path + "': read error");
  return bytes;
}

std::vector<std::string> splitWords(const std::string& line) {
  std::istringstream ss(line);
  std::vector<std::string> words;
  for (std::string w; ss >> w;) words.push_back(w);
  return words;
}

// Reads one text line starting at `pos` (without the newline); advances `pos` past it.
bool nextLine(const std::vector<uint8_t>& bytes, size_t& pos, std::string* line) {
  if (pos >= bytes.size()) return false;
  const auto begin = bytes.begin() + static_cast<std::ptrdiff_t>(pos);
  const auto nl = std::find(begin, bytes.end(), '\n');
  line->assign(begin, nl);
  if (!line->empty() && line->back() == '\r') line->pop_back();
  pos = static_cast<size_t>(nl - bytes.begin()) + (nl == bytes.end() ? 0 : 1);
  return true;
}

uint64_t parseCount(const std::string& s, const std::string& source, const std::string& key) {
  try {
    size_t used = 0;
    const long long v = std::stoll(s, &used);
    if (used == s.size() && v >= 0) return static_cast<uint64_t>(v);
  } catch (const std::exception&) {
  }
  throw Error(source + ": header key " + key + " has value '" + s + "', expected a non-negative integer");
}

template <typename T>
void storeAs(uint8_t* p, double v) {
  T t = static_cast<T>(v);
  std::memcpy(p, &t, sizeof(T));
}

// Writes `v` into `p` in the field's datatype (host byte order); integers saturate, NaN becomes 0.
void storeValue(uint8_t* p, uint8_t datatype, double v) {
  const auto clampTo = [v](double lo, double hi) { return std::isnan(v) ? 0.0 : std::clamp(v, lo, hi); };
  switch (datatype) {
    case kPointInt8:
      storeAs<int8_t>(p, clampTo(-128, 127));
      break;
    case kPointUint8:
      storeAs<uint8_t>(p, clampTo(0, 255));
      break;
    case kPointInt16:
      storeAs<int16_t>(p, clampTo(-32768, 32767));
      break;
    case kPointUint16:
      storeAs<uint16_t>(p, clampTo(0, 65535));
      break;
    case kPointInt32:
      storeAs<int32_t>(p, clampTo(-2147483648.0, 2147483647.0));
      break;
    case kPointUint32:
      storeAs<uint32_t>(p, clampTo(0, 4294967295.0));
      break;
    case kPointFloat32:
      storeAs<float>(p, v);
      break;
    case kPointFloat64:
      storeAs<double>(p, v);
      break;
    default:
      break;
  }
}

struct PcdHeader {
  std::vector<std::string> names;
  std::vector<size_t> sizes;
  std::vector<char> types;
  std::vector<size_t> counts;
  uint64_t width = 0, height = 1, points = 0;
  bool has_points = false;
  std::string data;
  size_t data_offset = 0;  // first byte after the DATA line
};

PcdHeader parsePcdHeader(const std::vector<uint8_t>& bytes, const std::string& source) {
  PcdHeader h;
  size_t pos = 0;
  std::string line;
  bool have_width = false;
  while (nextLine(bytes, pos, &line)) {
    const auto words = splitWords(line);
    if (words.empty() || words[0][0] == '#') continue;
    const std::string& key = words[0];
    const std::vector<std::string> vals(words.begin() + 1, words.end());
    if (key == "VERSION" || key == "VIEWPOINT") {
      continue;
    } else if (key == "FIELDS" || key == "COLUMNS") {
      h.names = vals;
    } else if (key == "SIZE") {
      for (const auto& v : vals) h.sizes.push_back(parseCount(v, source, "SIZE"));
    } else if (key == "TYPE") {
      for (const auto& v : vals) {
        if (v.size() != 1 || (v[0] != 'F' && v[0] != 'I' && v[0] != 'U'))
          throw Error(source + ": header TYPE has '" + v + "', expected F, I or U");
        h.types.push_back(v[0]);
      }
    } else if (key == "COUNT") {
      for (const auto& v : vals) h.counts.push_back(parseCount(v, source, "COUNT"));
    } else if (key == "WIDTH" && vals.size() == 1) {
      h.width = parseCount(vals[0], source, "WIDTH");
      have_width = true;
    } else if (key == "HEIGHT" && vals.size() == 1) {
      h.height = parseCount(vals[0], source, "HEIGHT");
    } else if (key == "POINTS" && vals.size() == 1) {
      h.points = parseCount(vals[0], source, "POINTS");
      h.has_points = true;
    } else if (key == "DATA" && vals.size() == 1) {
      h.data = vals[0];
      h.data_offset = pos;
      break;
    } else {
      throw Error(source + ": unexpected PCD header line '" + line + "'");
    }
  }
  if (h.data.empty()) throw Error(source + ": not a PCD file (no DATA line in the header)");
  if (h.names.empty()) throw Error(source + ": PCD header has no FIELDS");
  if (h.counts.empty()) h.counts.assign(h.names.size(), 1);
  if (h.sizes.size() != h.names.size() || h.types.size() != h.names.size() ||
      h.counts.size() != h.names.size())
    throw Error(source + ": PCD header FIELDS, SIZE, TYPE and COUNT have different lengths");
  if (!have_width) throw Error(source + ": PCD header has no WIDTH");
  if (!h.has_points) h.points = h.width * h.height;
  if (h.points != h.width * h.height)
    throw Error(source + ": PCD header POINTS " + std::to_string(h.points) + " differs from WIDTH x HEIGHT " +
                std::to_string(h.width * h.height));
  return h;
}

uint8_t pcdDatatype(char type, size_t size) {
  if (type == 'F' && size == 4) return kPointFloat32;
  if (type == 'F' && size == 8) return kPointFloat64;
  if (type == 'U' && size == 1) return kPointUint8;
  if (type == 'U' && size == 2) return kPointUint16;
  if (type == 'U' && size == 4) return kPointUint32;
  if (type == 'I' && size == 1) return kPointInt8;
  if (type == 'I' && size == 2) return kPointInt16;
  if (type == 'I' && size == 4) return kPointInt32;
  return 0;
}

}  // namespace

Scan readPcd(const std::string& path, size_t* dropped_points) {
  const std::string source = "PCD file '" + path + "'";
  const std::vector<uint8_t> bytes = readWholeFile(path, "PCD");
  const PcdHeader h = parsePcdHeader(bytes, source);

  // PCD fields as a packed point record (the layout of DATA binary).
  std::vector<PointFieldDesc> fields;
  std::vector<uint32_t> offsets;
  uint32_t point_step = 0;
  for (size_t i = 0; i < h.names.size(); ++i) {
    const uint8_t dt = pcdDatatype(h.types[i], h.sizes[i]);
    offsets.push_back(point_step);
    if (dt != 0) {
      fields.push_back({h.names[i], point_step, dt, static_cast<uint32_t>(h.counts[i])});
    } else {
      const PointFieldRoles probe = selectPointFields({{h.names[i], 0, kPointFloat32, 1}});
      if (probe.x >= 0 || probe.y >= 0 || probe.z >= 0 || probe.ring >= 0 || probe.time >= 0 ||
          probe.intensity >= 0)
        throw Error(source + ": field '" + h.names[i] + "' has TYPE " + h.types[i] + " SIZE " +
                    std::to_string(h.sizes[i]) + ", which legslam cannot decode");
      // Other fields of unsupported types (e.g. 8-byte integers) are skipped as padding.
    }
    // A field of more than kMaxPointStep bytes is no point field (a fuzzed COUNT of 1e13 wrapped the step).
    constexpr size_t kMaxPointStep = size_t{1} << 20;
    if (h.sizes[i] > kMaxPointStep || h.counts[i] > kMaxPointStep ||
        point_step + h.sizes[i] * h.counts[i] > kMaxPointStep)
      throw Error(source + ": implausible point layout (field '" + h.names[i] + "' of SIZE " +
                  std::to_string(h.sizes[i]) + " x COUNT " + std::to_string(h.counts[i]) + ")");
    point_step += static_cast<uint32_t>(h.sizes[i] * h.counts[i]);
  }
  const uint64_t n = h.points;
  if (point_step == 0 || n > (uint64_t{1} << 32) / std::max<uint32_t>(point_step, 1))
    throw Error(source + ": implausible point layout (" + std::to_string(n) + " points of " +
                std::to_string(point_step) + " bytes)");
  const size_t expected = static_cast<size_t>(n) * point_step;
  std::vector<uint8_t> packed;

  if (h.data == "binary") {
    if (bytes.size() - h.data_offset < expected)
      throw Error(source + ": DATA binary holds " + std::to_string(bytes.size() - h.data_offset) +
                  " bytes, expected " + std::to_string(expected) + " (" + std::to_string(n) + " points x " +
                  std::to_string(point_step) + " bytes): the file is truncated");
    packed.assign(bytes.begin() + static_cast<std::ptrdiff_t>(h.data_offset),
                  bytes.begin() + static_cast<std::ptrdiff_t>(h.data_offset + expected));
  } else if (h.data == "binary_compressed") {
    if (bytes.size() - h.data_offset < 8) throw Error(source + ": DATA binary_compressed is truncated");
    uint32_t compressed_size, uncompressed_size;
    std::memcpy(&compressed_size, &bytes[h.data_offset], 4);
    std::memcpy(&uncompressed_size, &bytes[h.data_offset + 4], 4);
    if (uncompressed_size != expected)
      throw Error(source + ": binary_compressed declares " + std::to_string(uncompressed_size) +
                  " uncompressed bytes, the header's fields need " + std::to_string(expected));
    if (bytes.size() - h.data_offset - 8 < compressed_size)
      throw Error(source + ": binary_compressed data is truncated (" + std::to_string(compressed_size) +
                  " bytes declared, " + std::to_string(bytes.size() - h.data_offset - 8) + " present)");
    const std::vector<uint8_t> planar =
        lzfDecompress(&bytes[h.data_offset + 8], compressed_size, uncompressed_size, source);
    // Decompressed data is field-major (all x, then all y, ...); interleave into point records.
    packed.resize(expected);
    size_t plane = 0;
    for (size_t f = 0; f < h.names.size(); ++f) {
      const size_t fsize = h.sizes[f] * h.counts[f];
      for (uint64_t p = 0; p < n; ++p)
        std::memcpy(&packed[p * point_step + offsets[f]], &planar[plane + p * fsize], fsize);
      plane += static_cast<size_t>(n) * fsize;
    }
  } else if (h.data == "ascii") {
    packed.assign(expected, 0);
    size_t pos = h.data_offset;
    std::string line;
    uint64_t p = 0;
    while (p < n && nextLine(bytes, pos, &line)) {
      const auto words = splitWords(line);
      if (words.empty()) continue;
      size_t w = 0;
      for (size_t f = 0; f < h.names.size(); ++f) {
        const uint8_t dt = pcdDatatype(h.types[f], h.sizes[f]);
        for (size_t c = 0; c < h.counts[f]; ++c, ++w) {
          if (w >= words.size())
            throw Error(source + ": ascii point " + std::to_string(p) + " has " +
                        std::to_string(words.size()) + " values, expected one per field element");
          char* end = nullptr;
          const double v = std::strtod(words[w].c_str(), &end);
          if (end == words[w].c_str())
            throw Error(source + ": ascii point " + std::to_string(p) + " field '" + h.names[f] + "' has '" +
                        words[w] + "', expected a number");
          if (dt != 0) storeValue(&packed[p * point_step + offsets[f] + c * h.sizes[f]], dt, v);
        }
      }
      ++p;
    }
    if (p != n)
      throw Error(source + ": ascii data has " + std::to_string(p) + " points, the header declares " +
                  std::to_string(n));
  } else {
    throw Error(source + ": DATA '" + h.data +
                "' is not supported (expected ascii, binary or binary_compressed)");
  }
  return decodePointCloud2(fields, packed.data(), packed.size(), static_cast<uint32_t>(h.width),
                           static_cast<uint32_t>(h.height), point_step,
                           static_cast<uint32_t>(point_step * h.width), false, 0.0, source, dropped_points);
}

Scan readKittiBin(const std::string& path) {
  const std::vector<uint8_t> bytes = readWholeFile(path, "KITTI scan");
  if (bytes.size() % 16 != 0)
    throw Error("KITTI scan file '" + path + "' has " + std::to_string(bytes.size()) +
                " bytes, not a multiple of 16 (float32 x y z intensity per point)");
  Scan scan;
  const size_t n = bytes.size() / 16;
  scan.points.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    float v[4];
    std::memcpy(v, &bytes[i * 16], 16);
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) continue;
    LidarPoint p;
    p.x = v[0];
    p.y = v[1];
    p.z = v[2];
    p.intensity = std::isfinite(v[3]) ? v[3] : 0.0f;
    scan.points.push_back(p);
  }
  return scan;
}

namespace {

enum class PlyFormat { kAscii, kBinaryLittle, kBinaryBig };

struct PlyProperty {
  std::string name;
  std::string type;        // scalar type, or the item type of a list
  std::string count_type;  // non-empty for list properties
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

size_t plyTypeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

// Reads PLY values one by one from a binary or ascii body, with bounds checks.
class PlyBodyReader {
 public:
  PlyBodyReader(const std::vector<uint8_t>& bytes, size_t pos, PlyFormat format, const std::string& source)
      : bytes_(bytes), pos_(pos), format_(format), source_(source) {}

  double read(const std::string& type) {
    if (format_ == PlyFormat::kAscii) return readAscii();
    const size_t n = plyTypeSize(type);
    if (bytes_.size() - pos_ < n) throw Error(source_ + ": the file ends inside the vertex data (truncated)");
    uint8_t b[8];
    std::memcpy(b, &bytes_[pos_], n);
    pos_ += n;
    if (format_ == PlyFormat::kBinaryBig) std::reverse(b, b + n);
    return decode(type, b);
  }

 private:
  static double decode(const std::string& t, const uint8_t* b) {
    const auto as = [b](auto v) {
      std::memcpy(&v, b, sizeof(v));
      return static_cast<double>(v);
    };
    if (t == "char" || t == "int8") return as(int8_t{});
    if (t == "uchar" || t == "uint8") return as(uint8_t{});
    if (t == "short" || t == "int16") return as(int16_t{});
    if (t == "ushort" || t == "uint16") return as(uint16_t{});
    if (t == "int" || t == "int32") return as(int32_t{});
    if (t == "uint" || t == "uint32") return as(uint32_t{});
    if (t == "float" || t == "float32") return as(float{});
    return as(double{});
  }
  double readAscii() {
    while (pos_ < bytes_.size() && std::isspace(bytes_[pos_])) ++pos_;
    if (pos_ >= bytes_.size()) throw Error(source_ + ": the file ends inside the vertex data (truncated)");
    const size_t start = pos_;
    while (pos_ < bytes_.size() && !std::isspace(bytes_[pos_])) ++pos_;
    const std::string word(bytes_.begin() + static_cast<std::ptrdiff_t>(start),
                           bytes_.begin() + static_cast<std::ptrdiff_t>(pos_));
    char* end = nullptr;
    const double v = std::strtod(word.c_str(), &end);
    if (end != word.c_str() + word.size())
      throw Error(source_ + ": '" + word + "' in the vertex data is not a number");
    return v;
  }

  const std::vector<uint8_t>& bytes_;
  size_t pos_;
  PlyFormat format_;
  const std::string& source_;
};

}  // namespace

std::vector<Eigen::Vector3f> readPly(const std::string& path) {
  const std::string source = "PLY file '" + path + "'";
  const std::vector<uint8_t> bytes = readWholeFile(path, "PLY");
  size_t pos = 0;
  std::string line;
  if (!nextLine(bytes, pos, &line) || line != "ply")
    throw Error(source + ": not a PLY file (no 'ply' magic line)");
  PlyFormat format = PlyFormat::kAscii;
  bool have_format = false, have_end = false;
  std::vector<PlyElement> elements;
  while (nextLine(bytes, pos, &line)) {
    const auto w = splitWords(line);
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      have_end = true;
      break;
    }
    if (w[0] == "format" && w.size() >= 2) {
      have_format = true;
      if (w[1] == "ascii")
        format = PlyFormat::kAscii;
      else if (w[1] == "binary_little_endian")
        format = PlyFormat::kBinaryLittle;
      else if (w[1] == "binary_big_endian")
        format = PlyFormat::kBinaryBig;
      else
        throw Error(source + ": unknown PLY format '" + w[1] + "'");
    } else if (w[0] == "element" && w.size() == 3) {
      elements.push_back({w[1], parseCount(w[2], source, "element " + w[1]), {}});
    } else if (w[0] == "property" && !elements.empty()) {
      PlyProperty p;
      if (w.size() == 5 && w[1] == "list") {
        p.count_type = w[2];
        p.type = w[3];
        p.name = w[4];
        if (plyTypeSize(p.count_type) == 0) throw Error(source + ": unknown PLY type '" + p.count_type + "'");
      } else if (w.size() == 3) {
        p.type = w[1];
        p.name = w[2];
      } else {
        throw Error(source + ": malformed header line '" + line + "'");
      }
      if (plyTypeSize(p.type) == 0)
        throw Error(source + ": unknown PLY type '" + p.type + "' of '" + p.name + "'");
      elements.back().properties.push_back(p);
    } else {
      throw Error(source + ": unexpected header line '" + line + "'");
    }
  }
  if (!have_format || !have_end) throw Error(source + ": PLY header without 'format' or 'end_header'");

  PlyBodyReader reader(bytes, pos, format, source);
  for (const PlyElement& e : elements) {
    int ix = -1, iy = -1, iz = -1;
    for (size_t k = 0; k < e.properties.size(); ++k) {
      if (!e.properties[k].count_type.empty()) continue;
      if (e.properties[k].name == "x") ix = static_cast<int>(k);
      if (e.properties[k].name == "y") iy = static_cast<int>(k);
      if (e.properties[k].name == "z") iz = static_cast<int>(k);
    }
    const bool is_vertex = e.name == "vertex";
    if (is_vertex && (ix < 0 || iy < 0 || iz < 0))
      throw Error(source + ": element 'vertex' lacks one of the properties x, y, z");
    std::vector<Eigen::Vector3f> out;
    if (is_vertex) out.reserve(static_cast<size_t>(e.count));
    std::vector<double> values(e.properties.size());
    for (uint64_t i = 0; i < e.count; ++i) {
      for (size_t k = 0; k < e.properties.size(); ++k) {
        const PlyProperty& p = e.properties[k];
        if (p.count_type.empty()) {
          values[k] = reader.read(p.type);
        } else {
          const double items = reader.read(p.count_type);
          if (!(items >= 0) || items > 1e6)
            throw Error(source + ": implausible list length in '" + p.name + "'");
          for (int j = 0; j < static_cast<int>(items); ++j) reader.read(p.type);
        }
      }
      if (is_vertex)
        out.emplace_back(static_cast<float>(values[static_cast<size_t>(ix)]),
                         static_cast<float>(values[static_cast<size_t>(iy)]),
                         static_cast<float>(values[static_cast<size_t>(iz)]));
    }
    if (is_vertex) return out;
  }
  throw Error(source + ": no 'vertex' element");
}

void writePcdBinary(const std::string& path, const std::vector<Eigen::Vector4f>& xyzi) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error("PCD file '" + tmp + "' cannot be created: " + std::strerror(errno));
    out << "# .PCD v0.7 - Point Cloud Data file format\n"
        << "VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
        << "WIDTH " << xyzi.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << xyzi.size()
        << "\nDATA binary\n";
    static_assert(sizeof(Eigen::Vector4f) == 16, "Vector4f must be four packed floats");
    if (!xyzi.empty())
      out.write(reinterpret_cast<const char*>(xyzi.data()), static_cast<std::streamsize>(xyzi.size() * 16));
    out.flush();
    if (!out) {
      out.close();
      std::remove(tmp.c_str());
      throw Error("PCD file '" + tmp + "': write failed (disk full?)");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw Error("PCD file '" + path + "' cannot be written (rename from .tmp failed: " + why + ")");
  }
}

}  // namespace legslam::io
