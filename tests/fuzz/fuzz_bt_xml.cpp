// Fuzz target: the behaviour-tree XML loader, then a few bounded ticks of whatever loads. The
// contract under test: any text either builds a tree or throws BtError; a built tree runs without
// crashing within the tick limits. Any other exception escapes and counts as a finding.
#include <cstdint>
#include <string>

#include "bt/error.h"
#include "bt/factory.h"
#include "bt/tree.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static evb::bt::Factory& factory = *[] {
    auto* f = new evb::bt::Factory;  // lives as long as the fuzzing process
    evb::bt::registerBuiltins(*f);
    return f;
  }();
  const std::string xml(reinterpret_cast<const char*>(data), size);
  try {
    evb::bt::Tree tree = factory.createTreeFromText(xml);
    tree.runToCompletion(/*max_root_ticks=*/20, /*max_node_ticks=*/20000);
  } catch (const evb::bt::BtError&) {
    // A clear error naming what and where: the expected answer to a broken tree.
  }
  return 0;
}
