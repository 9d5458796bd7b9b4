#pragma once
/// The save/load check the RBM-ES tests share: a run saved mid-run continues bit for bit after a load.
#include <gtest/gtest.h>

#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/test_functions.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "make_function.hpp"

namespace compctl::test {

/// Runs optimiser `name` 40 generations on rastrigin-3, saves it between tell and ask and between ask and tell
/// (through text, into optimisers built with other seeds), and expects all three to continue alike for 40 more.
inline void expect_save_and_load_continue_bit_for_bit(const std::string& name, const nlohmann::json& params) {
  SCOPED_TRACE(name + " " + params.dump());
  const TestFunction task = make_function(TestFunctionKind::rastrigin, 3, -5.12, 5.12, true);
  auto evaluate = [&](const Population& pop) {
    std::vector<double> f;
    for (const Genotype& x : pop) f.push_back(TestFunction::value(TestFunctionKind::rastrigin, x));
    return f;
  };
  auto a = make_optimizer(name, task.search_space(), params, 21);
  for (int g = 0; g < 40; ++g) {
    const Population pop = a->ask();
    a->tell(pop, evaluate(pop));
  }
  // Saved between tell and ask, through text, into an optimiser built with another seed.
  auto b = make_optimizer(name, task.search_space(), params, 999);
  b->load_state(nlohmann::json::parse(a->save_state().dump()));
  // And saved between ask and tell (the asked offspring are part of the state).
  const Population pending = a->ask();
  auto c = make_optimizer(name, task.search_space(), params, 5);
  c->load_state(nlohmann::json::parse(a->save_state().dump()));
  EXPECT_EQ(b->ask(), pending);
  a->tell(pending, evaluate(pending));
  b->tell(pending, evaluate(pending));
  c->tell(pending, evaluate(pending));
  for (int g = 0; g < 40; ++g) {
    const Population pa = a->ask(), pb = b->ask(), pc = c->ask();
    ASSERT_EQ(pa, pb) << "generation " << g;
    ASSERT_EQ(pa, pc) << "generation " << g;
    a->tell(pa, evaluate(pa));
    b->tell(pb, evaluate(pb));
    c->tell(pc, evaluate(pc));
  }
  // Everything but the construction seed, which the state records and load does not overwrite.
  nlohmann::json sa = a->save_state(), sb = b->save_state(), sc = c->save_state();
  sa.erase("seed");
  sb.erase("seed");
  sc.erase("seed");
  EXPECT_EQ(sa, sb);
  EXPECT_EQ(sa, sc);
  EXPECT_EQ(a->best().fitness, b->best().fitness);
}

}  // namespace compctl::test
