// Fuzz target: the script language (the Script node's and the pre/post conditions' code). Any
// text either parses or throws BtError; a parsed script evaluates (twice, so that the keys the
// first run created are read back) or throws BtError.
#include <cstdint>
#include <string>

#include "bt/blackboard.h"
#include "bt/error.h"
#include "bt/script.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string code(reinterpret_cast<const char*>(data), size);
  try {
    const evb::bt::Script script = evb::bt::Script::parse(code);
    auto blackboard = evb::bt::Blackboard::create();
    for (int run = 0; run < 2; ++run) {
      try {
        const evb::bt::Any value = script.evaluate(*blackboard);
        try {
          (void)evb::bt::Script::truth(value);
        } catch (const evb::bt::BtError&) {
          // Not every value is a condition.
        }
      } catch (const evb::bt::BtError&) {
      }
    }
  } catch (const evb::bt::BtError&) {
  }
  return 0;
}
