#include "nlopt_run.hpp"

#include <dlfcn.h>
#include <link.h>
#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <compctl/core/error.hpp>
#include <cstring>
#include <stdexcept>

namespace compctl {
namespace {

// nlopt_algorithm_from_string() does not say how it reports an unknown name across versions; a scan of
// the enum does.
nlopt_algorithm algorithm_from_name(const std::string& name, const char* field) {
  for (int a = 0; a < NLOPT_NUM_ALGORITHMS; ++a) {
    const char* text = nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(a));
    if (text != nullptr && name == text) return static_cast<nlopt_algorithm>(a);
  }
  throw ConfigError(field, "'" + name + "'", "not an NLopt algorithm");
}

void check(nlopt_result r, nlopt_opt opt, const std::string& algorithm, const char* what, const std::string& value) {
  if (r > 0) return;
  const char* message = nlopt_get_errmsg(opt);
  std::string why = "NLopt rejected it (";
  why += nlopt_result_to_string(r) != nullptr ? nlopt_result_to_string(r) : "error";
  if (message != nullptr && *message != '\0') {
    why += ": ";
    why += message;
  }
  why += ')';
  throw ConfigError("nlopt:" + algorithm + "." + what, value, why);
}

// Tolerances and limits shared by the main and (for MLSL) the local optimiser.
void set_stopping(nlopt_opt opt, const NloptRunSettings& s) {
  check(nlopt_set_xtol_rel(opt, s.xtol_rel), opt, s.algorithm, "xtol_rel", std::to_string(s.xtol_rel));
  check(nlopt_set_xtol_abs1(opt, s.xtol_abs), opt, s.algorithm, "xtol_abs", std::to_string(s.xtol_abs));
  check(nlopt_set_ftol_rel(opt, s.ftol_rel), opt, s.algorithm, "ftol_rel", std::to_string(s.ftol_rel));
  check(nlopt_set_ftol_abs(opt, s.ftol_abs), opt, s.algorithm, "ftol_abs", std::to_string(s.ftol_abs));
}

// NLopt keeps its random generator in thread-local variables (mt19937ar.c: THREADLOCAL; in Debian's build
// the library's PT_TLS segment, 2548 bytes). A run's NLopt code runs on whichever thread resumes it, so each
// run keeps its own copy of that block and puts it in the thread's for every stretch it runs: runs are then
// independent of each other and of the thread, as if each had a thread of its own. NLopt reads those
// variables only in its random-number functions, which never call the objective, so no address of them is
// held across a switch.
struct NloptThreadLocals {
  const unsigned char* image = nullptr;  // the initialisation image: what a new thread starts with
  std::size_t image_bytes = 0;
  std::size_t bytes = 0;   // the whole block (the rest starts as zeros)
  std::size_t module = 0;  // dl_iterate_phdr's dlpi_tls_modid
};

// Which module holds NLopt's code, and whether it has thread-locals of its own. Found once.
const NloptThreadLocals& nlopt_thread_locals() {
  static const NloptThreadLocals found = [] {
    struct Search {
      std::uintptr_t nlopt_code;
      std::uintptr_t own_code;
      NloptThreadLocals result;
      bool with_own_code = false;
    } search{
        reinterpret_cast<std::uintptr_t>(&nlopt_srand), reinterpret_cast<std::uintptr_t>(&nlopt_thread_locals), {}};
    dl_iterate_phdr(
        [](dl_phdr_info* info, std::size_t, void* data) {
          auto& s = *static_cast<Search*>(data);
          const auto contains = [info](std::uintptr_t a) {
            for (ElfW(Half) i = 0; i < info->dlpi_phnum; ++i) {
              const ElfW(Phdr)& p = info->dlpi_phdr[i];
              if (p.p_type == PT_LOAD && a >= info->dlpi_addr + p.p_vaddr &&
                  a < info->dlpi_addr + p.p_vaddr + p.p_memsz)
                return true;
            }
            return false;
          };
          if (!contains(s.nlopt_code)) return 0;
          s.with_own_code = contains(s.own_code);
          for (ElfW(Half) i = 0; i < info->dlpi_phnum; ++i) {
            const ElfW(Phdr)& p = info->dlpi_phdr[i];
            if (p.p_type != PT_TLS) continue;
            s.result.image = reinterpret_cast<const unsigned char*>(info->dlpi_addr + p.p_vaddr);
            s.result.image_bytes = p.p_filesz;
            s.result.bytes = p.p_memsz;
            s.result.module = info->dlpi_tls_modid;
          }
          return 1;
        },
        &search);
    // NLopt linked into our own module would share its thread-local block with ours; without thread-locals
    // its random state would be one for the whole process. Either way runs could not keep theirs apart.
    if (search.with_own_code || search.result.bytes == 0)
      throw std::runtime_error(
          "compctl needs NLopt as a shared library with thread-local random state (as Debian's libnlopt0); " +
          std::string(search.with_own_code ? "its code is in compctl's own module (a static libnlopt?)"
                                           : "it has no thread-locals"));
    return search.result;
  }();
  return found;
}

// This thread's instance of NLopt's thread-local block. A library loaded by dlopen() (the Python module's
// case) gets it on a thread's first use: nlopt_srand() makes that use, and the block is then reset to the
// initialisation image, as the thread had never used it.
unsigned char* nlopt_thread_block() {
  thread_local unsigned char* block = nullptr;
  if (block != nullptr) return block;
  const NloptThreadLocals& layout = nlopt_thread_locals();
  const auto find = [&layout] {
    std::pair<std::size_t, void*> wanted{layout.module, nullptr};
    dl_iterate_phdr(
        [](dl_phdr_info* info, std::size_t, void* data) {
          auto& w = *static_cast<std::pair<std::size_t, void*>*>(data);
          if (info->dlpi_tls_modid != w.first) return 0;
          w.second = info->dlpi_tls_data;
          return 1;
        },
        &wanted);
    return static_cast<unsigned char*>(wanted.second);
  };
  block = find();
  if (block == nullptr) {
    nlopt_srand(0);
    block = find();
    if (block == nullptr) throw std::runtime_error("NLopt's thread-local block was not found after its first use");
    std::memcpy(block, layout.image, layout.image_bytes);
    std::memset(block + layout.image_bytes, 0, layout.bytes - layout.image_bytes);
  }
  return block;
}

// For the lifetime of one of these, the thread's NLopt thread-locals are the run's: copied in on entry and
// back out on exit. The thread's own are not kept: NLopt called directly on a thread that also steps runs
// starts from what the last run left. Swapping instead would keep them, but cost the adapter a third more
// (bench_nlopt_optimizer, LN_SBPLX: 10.1 ms of CPU per 20000 evaluations against 7.5 ms).
class RunThreadLocals {
 public:
  explicit RunThreadLocals(std::vector<unsigned char>& run) : run_(run), block_(nlopt_thread_block()) {
    std::memcpy(block_, run_.data(), run_.size());
  }
  ~RunThreadLocals() { std::memcpy(run_.data(), block_, run_.size()); }
  RunThreadLocals(const RunThreadLocals&) = delete;
  RunThreadLocals& operator=(const RunThreadLocals&) = delete;

 private:
  std::vector<unsigned char>& run_;
  unsigned char* block_;
};

}  // namespace

NloptRun::NloptRun(const NloptRunSettings& s)
    : opt_(nullptr, [](nlopt_opt_s* opt) { nlopt_destroy(opt); }), seed_(s.seed), fiber_([this] { work(); }) {
  const auto n = static_cast<unsigned>(s.start.size());
  if (s.lower.size() != s.start.size() || s.upper.size() != s.start.size() || s.initial_step.size() != s.start.size())
    throw std::invalid_argument("NloptRun: bounds, start and initial_step must have the same dimension");
  opt_.reset(nlopt_create(algorithm_from_name(s.algorithm, "nlopt.algorithm"), n));
  if (!opt_) throw std::bad_alloc();
  nlopt_opt opt = opt_.get();
  check(nlopt_set_lower_bounds(opt, s.lower.data()), opt, s.algorithm, "lower", "(bounds)");
  check(nlopt_set_upper_bounds(opt, s.upper.data()), opt, s.algorithm, "upper", "(bounds)");
  check(nlopt_set_initial_step(opt, s.initial_step.data()), opt, s.algorithm, "initial_step", "(steps)");
  set_stopping(opt, s);
  check(nlopt_set_maxeval(opt, s.maxeval), opt, s.algorithm, "maxeval", std::to_string(s.maxeval));
  check(nlopt_set_population(opt, s.population), opt, s.algorithm, "population", std::to_string(s.population));
  if (s.algorithm.find("MLSL") != std::string::npos) {
    std::unique_ptr<nlopt_opt_s, void (*)(nlopt_opt_s*)> local(
        nlopt_create(algorithm_from_name(s.local_algorithm, "nlopt.local_algorithm"), n),
        [](nlopt_opt_s* o) { nlopt_destroy(o); });
    if (!local) throw std::bad_alloc();
    set_stopping(local.get(), s);
    // NLopt copies the local optimiser, so ours can go right away.
    check(nlopt_set_local_optimizer(opt, local.get()), opt, s.algorithm, "local_algorithm", s.local_algorithm);
  }
  check(nlopt_set_min_objective(opt, &NloptRun::objective, this), opt, s.algorithm, "objective", "");
  x_.assign(s.start.data(), s.start.data() + s.start.size());
  const NloptThreadLocals& locals = nlopt_thread_locals();
  thread_locals_.assign(locals.bytes, 0);
  std::copy_n(locals.image, locals.image_bytes, thread_locals_.begin());
  step();  // throws only once the run has finished: nothing is left suspended
}

// Ends a suspended run: with abandon_ set, the callback returns without suspending, so one stretch runs
// nlopt_optimize() to its end.
NloptRun::~NloptRun() {
  abandon_ = true;
  while (fiber_.started() && !fiber_.finished()) {
    const RunThreadLocals run_locals(thread_locals_);
    fiber_.resume();  // work() lets nothing out
  }
}

double NloptRun::objective(unsigned n, const double* x, double* /*gradient*/, void* self) noexcept {
  return static_cast<NloptRun*>(self)->on_point(n, x);
}

// Runs on the fiber, inside nlopt_optimize(). Nothing may propagate out of here into NLopt's C frames:
// a failure is stored, NLopt is told to stop, and the caller's side rethrows it.
double NloptRun::on_point(unsigned n, const double* x) noexcept {
  ++callbacks_;
  if (error_ || abandon_) return give_up();
  try {
    point_ = Eigen::Map<const Eigen::VectorXd>(x, static_cast<Eigen::Index>(n));
  } catch (...) {
    error_ = std::current_exception();
    return give_up();
  }
  fiber_.suspend();  // the caller reads point_, then sets reply_ (answer) or abandon_ (destructor)
  if (abandon_) return give_up();
  last_reply_ = reply_;
  return reply_;
}

// Ends the run from inside NLopt (force_stop is a plain int that NLopt reads between evaluations). Two NLopt
// 2.7.1 defects shape this: GN_ORIG_DIRECT(_L) reads uninitialised memory and may crash when stopped during
// its very first evaluation, so the stop waits for the second one; and LN_NEWUOA_BOUND loops forever inside
// NLopt (no more callbacks) when the stopping evaluation returns HUGE_VAL, so the value returned is one NLopt
// has seen already (0 before any).
double NloptRun::give_up() noexcept {
  if (callbacks_ > 1) nlopt_force_stop(opt_.get());
  return last_reply_;
}

void NloptRun::work() noexcept {
  nlopt_result r = NLOPT_FAILURE;
  try {
    // In this run's own copy of NLopt's thread-locals (step()): the run is reproducible and independent of
    // every other run and thread.
    nlopt_srand(static_cast<unsigned long>(seed_));
    double minf = HUGE_VAL;
    r = nlopt_optimize(opt_.get(), x_.data(), &minf);
    const char* text = nlopt_get_errmsg(opt_.get());
    if (text != nullptr) message_ = text;
  } catch (...) {
    if (!error_) error_ = std::current_exception();
  }
  result_ = r;
}

// One stretch of nlopt_optimize() on the fiber, until it asks for a point or returns.
void NloptRun::step() {
  {
    const RunThreadLocals run_locals(thread_locals_);
    fiber_.resume();  // work() lets nothing out
  }
  if (!fiber_.finished()) return;
  finished_ = true;
  if (error_) std::rethrow_exception(error_);
}

void NloptRun::answer(double fitness) {
  if (finished_) throw std::logic_error("NloptRun::answer() after nlopt_optimize() returned");
  reply_ = fitness;
  step();
}

std::string NloptRun::result_name() const {
  const char* text = nlopt_result_to_string(static_cast<nlopt_result>(result_));
  return text != nullptr ? text : std::to_string(result_);
}

}  // namespace compctl
