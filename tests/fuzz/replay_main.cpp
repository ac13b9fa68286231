// The fuzz harnesses' main() outside libFuzzer: feeds every file named on the command line (a
// folder: every file under it) to LLVMFuzzerTestOneInput once. With it the seed corpora and the
// crash files found so far replay in the ordinary build, as the `fuzz-smoke` tests, so a fixed
// crash stays fixed without clang. An input that crashes ends the process, failing the test.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

int replay(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "cannot read %s\n", file.c_str());
    return 1;
  }
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int replayed = 0;
  int unreadable = 0;
  for (int i = 1; i < argc; ++i) {
    const std::filesystem::path path = argv[i];
    std::error_code error;
    if (std::filesystem::is_directory(path, error)) {
      std::vector<std::filesystem::path> files;
      for (const auto& entry : std::filesystem::recursive_directory_iterator(path)) {
        // Dot files (.gitkeep of an empty crash folder) are not inputs.
        if (entry.is_regular_file() && entry.path().filename().string().rfind('.', 0) != 0) {
          files.push_back(entry.path());
        }
      }
      std::sort(files.begin(), files.end());  // the same order on every machine
      for (const auto& file : files) {
        unreadable += replay(file);
        ++replayed;
      }
    } else if (std::filesystem::exists(path, error)) {
      unreadable += replay(path);
      ++replayed;
    } else {
      std::fprintf(stderr, "no such file or folder: %s\n", path.c_str());
      ++unreadable;
    }
  }
  std::printf("replayed %d inputs, none crashed\n", replayed);
  return unreadable == 0 ? 0 : 1;
}
