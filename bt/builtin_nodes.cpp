// registerBuiltins: every built-in node family into a new Factory, then all marked built-in. The
// nodes live in control_nodes.cpp, decorator_nodes.cpp and leaf_nodes.cpp.
#include "bt/detail/builtin_nodes.h"

#include "bt/factory.h"

namespace evb::bt {

void registerBuiltins(Factory& f) {
  builtin::registerControlNodes(f);
  builtin::registerDecoratorNodes(f);
  builtin::registerLeafNodes(f);
  f.markAllBuiltin();
}

}  // namespace evb::bt
