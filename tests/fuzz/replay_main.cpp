// Runs a fuzz target without libFuzzer (any compiler, also under ASan+UBSan): every corpus file given on
// the command line (files or directories), then `--mutations N` deterministic mutations of each (byte
// flips, inserted and erased blocks, truncations; fixed seed). Exit 0 when no input crashed.
// --save-last FILE writes each input to FILE before running it (after a crash, FILE is the culprit).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

std::vector<uint8_t> readFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

const char* g_save_path = nullptr;  // --save-last: each input is written here first, to find a crashing one

void run(const std::vector<uint8_t>& bytes) {
  if (g_save_path) std::ofstream(g_save_path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                                      static_cast<std::streamsize>(bytes.size()));
  LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
}

std::vector<uint8_t> mutate(std::vector<uint8_t> b, std::mt19937& rng) {
  const int kind = static_cast<int>(rng() % 5);
  if (b.empty()) b.push_back(0);
  const size_t at = rng() % b.size();
  switch (kind) {
    case 0:  // flip a few bytes
      for (int i = 0; i < 1 + static_cast<int>(rng() % 4); ++i) b[rng() % b.size()] ^= static_cast<uint8_t>(1u << (rng() % 8));
      break;
    case 1:  // random bytes over a block
      for (size_t i = at; i < std::min(b.size(), at + 1 + rng() % 16); ++i) b[i] = static_cast<uint8_t>(rng());
      break;
    case 2:  // truncate
      b.resize(at);
      break;
    case 3:  // erase a block
      b.erase(b.begin() + static_cast<std::ptrdiff_t>(at),
              b.begin() + static_cast<std::ptrdiff_t>(std::min(b.size(), at + 1 + rng() % 32)));
      break;
    default:  // duplicate a block
      b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(at),
               b.begin() + static_cast<std::ptrdiff_t>(std::min(b.size(), at + 1 + rng() % 32)));
  }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  size_t mutations = 0;
  std::vector<std::filesystem::path> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--mutations" && i + 1 < argc) {
      mutations = std::strtoul(argv[++i], nullptr, 10);
    } else if (a == "--save-last" && i + 1 < argc) {
      g_save_path = argv[++i];
    } else if (std::filesystem::is_directory(a)) {
      for (const auto& e : std::filesystem::directory_iterator(a))
        if (e.is_regular_file()) files.push_back(e.path());
    } else {
      files.push_back(a);
    }
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    std::fprintf(stderr, "usage: %s [--mutations N] CORPUS_DIR_OR_FILE...\n", argv[0]);
    return 2;
  }
  std::mt19937 rng(12345);
  size_t inputs = 0;
  for (const auto& f : files) {
    const std::vector<uint8_t> seed = readFile(f);
    run(seed);
    ++inputs;
    for (size_t m = 0; m < mutations; ++m, ++inputs) run(mutate(seed, rng));
  }
  std::printf("%zu inputs from %zu corpus files, no crash\n", inputs, files.size());
  return 0;
}
