#pragma once
/// The optimisers that ship with compctl, added to the registry of core/optimizer_registry.hpp.
#include <compctl/core/optimizer_registry.hpp>

namespace compctl {

/// Registers random-search, the CMA-ES variants, NLopt's algorithms and RBM-ES; the second and later calls do
/// nothing. Programs call it once before make_optimizer() (tasks/ finds optimisers by name but does not link
/// optimizers/, and a static library's self-registering object would be dropped by the linker).
void register_builtin_optimizers();

}  // namespace compctl
