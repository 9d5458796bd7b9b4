// Linked into every test binary: the built-in optimisers are registered before main(), as the compctl program
// registers them first thing (an object file named on the link line always runs its static initialisers).
#include <compctl/optimizers/registry.hpp>

namespace {
const bool registered = (compctl::register_builtin_optimizers(), true);
}  // namespace
