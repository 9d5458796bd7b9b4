#include "nlopt_run.hpp"

#include <link.h>
#include <nlopt.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <compctl/core/error.hpp>
#include <cstddef>
#include <cstring>
#include <stdexcept>
#include <system_error>
#include <utility>

#if defined(__SANITIZE_ADDRESS__)
#define COMPCTL_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define COMPCTL_ASAN 1
#endif
#endif
#if defined(__SANITIZE_THREAD__)
#define COMPCTL_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define COMPCTL_TSAN 1
#endif
#endif
#ifdef COMPCTL_ASAN
#include <sanitizer/common_interface_defs.h>
#endif
#ifdef COMPCTL_TSAN
#include <sanitizer/tsan_interface.h>
#endif
#ifndef __x86_64__
#include <ucontext.h>
#endif

// How the hand-over works. nlopt_optimize() runs on a coroutine: a stack of its own (mmap'ed, with a guard
// page below it) entered from the caller's thread by a context switch: on x86-64 a few instructions that
// save the callee-saved registers and swap stack pointers (swapcontext() also saves the signal mask, a
// system call each way: measured here, 610 ns a round trip against 34), elsewhere swapcontext(). The
// objective callback stores its point and switches back; answer() switches in again. Exceptions never
// cross a switch: the callback and work() catch everything, the caller rethrows. Sanitizers are told about
// every switch (ASan's fiber annotations, TSan's fibers), or they would take the other stack for a
// corrupted one.
//
// NLopt's random numbers (a Mersenne twister, and whether it was seeded) live in libnlopt's thread-local
// storage. When each run had a worker thread, each had its own copy. Now that runs share the caller's
// thread, each run keeps its own copy of libnlopt's whole thread-local block (about 2.5 kB, found with
// dl_iterate_phdr) and swaps it in while its coroutine runs and out when it yields. A run starts from the
// block's initial image, as a new thread would, and calls nlopt_srand(seed) on its coroutine, so its numbers
// are a pure function of its seed however runs interleave, and the caller's own NLopt state is never touched.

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

// libnlopt's thread-local block on the calling thread, and its initial image.
struct NloptTls {
  std::byte* live = nullptr;
  std::size_t size = 0;
  const std::byte* image = nullptr;
  std::size_t image_size = 0;
};

int find_module_of_nlopt(dl_phdr_info* info, std::size_t /*size*/, void* data) {
  auto& tls = *static_cast<NloptTls*>(data);
  const auto probe = reinterpret_cast<std::uintptr_t>(&nlopt_srand);
  bool contains = false;
  const ElfW(Phdr)* segment = nullptr;
  for (ElfW(Half) i = 0; i < info->dlpi_phnum; ++i) {
    const ElfW(Phdr)& ph = info->dlpi_phdr[i];
    const std::uintptr_t start = info->dlpi_addr + ph.p_vaddr;
    if (ph.p_type == PT_LOAD && probe >= start && probe < start + ph.p_memsz) contains = true;
    if (ph.p_type == PT_TLS) segment = &ph;
  }
  if (!contains) return 0;
  // In the program itself (NLopt linked statically) the block would be the program's own thread-locals.
  if (segment != nullptr && info->dlpi_name != nullptr && info->dlpi_name[0] != '\0') {
    tls.live = static_cast<std::byte*>(info->dlpi_tls_data);
    tls.size = segment->p_memsz;
    tls.image = reinterpret_cast<const std::byte*>(info->dlpi_addr + segment->p_vaddr);
    tls.image_size = segment->p_filesz;
  }
  return 1;
}

const NloptTls& nlopt_tls() {
  thread_local const NloptTls tls = [] {
    NloptTls found;
    dl_iterate_phdr(find_module_of_nlopt, &found);
    if (found.live == nullptr)
      throw std::runtime_error(
          "NloptRun: libnlopt's thread-local random state was not found (NLopt must be a shared library)");
    return found;
  }();
  return tls;
}

// The calling thread's own NLopt state while a run's is swapped in.
std::vector<std::byte>& outside_state() {
  thread_local std::vector<std::byte> state;
  return state;
}

// Enough for every NLopt algorithm (a thread's default stack; pages are only touched as used).
constexpr std::size_t kStackBytes = std::size_t{8} << 20;

using Entry = void (*)(NloptRun*) noexcept;

#ifdef __x86_64__
// compctl_nlopt_switch(save, next): pushes the callee-saved registers and the SSE and x87 control words,
// stores the stack pointer in *save, loads next and pops the same from there. compctl_nlopt_start is where a
// fresh stack "returns" to: it calls the entry (in r13) with the run (in r12).
extern "C" void compctl_nlopt_switch(void** save, void* next);
extern "C" void compctl_nlopt_start();
asm(R"(
  .text
  .p2align 4
  .globl compctl_nlopt_switch
  .hidden compctl_nlopt_switch
  .type compctl_nlopt_switch, @function
compctl_nlopt_switch:
  pushq %rbp
  pushq %rbx
  pushq %r12
  pushq %r13
  pushq %r14
  pushq %r15
  subq $16, %rsp
  stmxcsr 8(%rsp)
  fnstcw 12(%rsp)
  movq %rsp, (%rdi)
  movq %rsi, %rsp
  ldmxcsr 8(%rsp)
  fldcw 12(%rsp)
  addq $16, %rsp
  popq %r15
  popq %r14
  popq %r13
  popq %r12
  popq %rbx
  popq %rbp
  ret
  .size compctl_nlopt_switch, .-compctl_nlopt_switch
  .p2align 4
  .globl compctl_nlopt_start
  .hidden compctl_nlopt_start
  .type compctl_nlopt_start, @function
compctl_nlopt_start:
  movq %r12, %rdi
  callq *%r13
  ud2
  .size compctl_nlopt_start, .-compctl_nlopt_start
)");

struct Context {
  void* sp = nullptr;
};

// A frame on top of the fresh stack that compctl_nlopt_switch pops as if it had pushed it: the return
// address 8 bytes below the 16-aligned top, so that the entry starts with the stack aligned as the ABI wants.
void make_context(Context& context, std::byte* stack, std::size_t size, Entry entry, NloptRun* run) {
  auto* top = reinterpret_cast<std::uintptr_t*>(stack + size);
  std::uintptr_t* sp = top - 9;
  std::memset(sp, 0, 9 * sizeof *sp);
  std::uint32_t mxcsr = 0;
  std::uint16_t fpcw = 0;
  asm volatile("stmxcsr %0" : "=m"(mxcsr));
  asm volatile("fnstcw %0" : "=m"(fpcw));
  std::memcpy(reinterpret_cast<std::byte*>(sp) + 8, &mxcsr, sizeof mxcsr);
  std::memcpy(reinterpret_cast<std::byte*>(sp) + 12, &fpcw, sizeof fpcw);
  top[-1] = reinterpret_cast<std::uintptr_t>(&compctl_nlopt_start);  // return address
  top[-2] = 0;                                                       // rbp: the end of frame-pointer walks
  top[-4] = reinterpret_cast<std::uintptr_t>(run);                   // r12
  top[-5] = reinterpret_cast<std::uintptr_t>(entry);                 // r13
  context.sp = sp;
}

void switch_context(Context& from, Context& to) { compctl_nlopt_switch(&from.sp, to.sp); }
#else
struct Context {
  ucontext_t context{};
};

// makecontext passes int arguments only: the entry and the run come in halves.
void start_context(unsigned entry_high, unsigned entry_low, unsigned run_high, unsigned run_low) {
  const auto entry = reinterpret_cast<Entry>((std::uintptr_t{entry_high} << 32) | entry_low);
  entry(reinterpret_cast<NloptRun*>((std::uintptr_t{run_high} << 32) | run_low));
}

void make_context(Context& context, std::byte* stack, std::size_t size, Entry entry, NloptRun* run) {
  if (getcontext(&context.context) != 0) throw std::system_error(errno, std::generic_category(), "getcontext");
  context.context.uc_stack.ss_sp = stack;
  context.context.uc_stack.ss_size = size;
  context.context.uc_link = nullptr;  // the entry never returns: its last act is to switch back for good
  const auto e = reinterpret_cast<std::uintptr_t>(entry);
  const auto r = reinterpret_cast<std::uintptr_t>(run);
  makecontext(&context.context, reinterpret_cast<void (*)()>(&start_context), 4, static_cast<unsigned>(e >> 32),
              static_cast<unsigned>(e & 0xffffffffU), static_cast<unsigned>(r >> 32),
              static_cast<unsigned>(r & 0xffffffffU));
}

void switch_context(Context& from, Context& to) { swapcontext(&from.context, &to.context); }
#endif

}  // namespace

struct NloptRun::Coroutine {
  std::byte* mapping = nullptr;  // guard page, then the stack
  std::size_t mapping_size = 0;
  std::byte* stack = nullptr;
  Context caller;
  Context callee;
  std::vector<std::byte> nlopt_state;  // this run's copy of libnlopt's thread-local block
#ifdef COMPCTL_ASAN
  void* fake_stack = nullptr;
  const void* caller_stack = nullptr;
  std::size_t caller_stack_size = 0;
#endif
#ifdef COMPCTL_TSAN
  void* caller_fiber = nullptr;
  void* fiber = nullptr;
#endif

  Coroutine() {
    const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
    mapping_size = kStackBytes + page;
    void* m = mmap(nullptr, mapping_size, PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE | MAP_STACK, -1, 0);
    if (m == MAP_FAILED) throw std::system_error(errno, std::generic_category(), "NloptRun: mmap of the stack");
    mapping = static_cast<std::byte*>(m);
    if (mprotect(mapping, page, PROT_NONE) != 0) {
      const int e = errno;
      munmap(mapping, mapping_size);
      throw std::system_error(e, std::generic_category(), "NloptRun: guard page");
    }
    stack = mapping + page;
    const NloptTls& tls = nlopt_tls();
    nlopt_state.assign(tls.size, std::byte{0});
    std::memcpy(nlopt_state.data(), tls.image, tls.image_size);
#ifdef COMPCTL_TSAN
    fiber = __tsan_create_fiber(0);
#endif
  }
  ~Coroutine() {
#ifdef COMPCTL_TSAN
    __tsan_destroy_fiber(fiber);
#endif
    munmap(mapping, mapping_size);
  }
  Coroutine(const Coroutine&) = delete;
  Coroutine& operator=(const Coroutine&) = delete;
};

NloptRun::NloptRun(const NloptRunSettings& s)
    : opt_(nullptr, [](nlopt_opt_s* opt) { nlopt_destroy(opt); }), seed_(s.seed) {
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

  coroutine_ = std::make_unique<Coroutine>();
  make_context(coroutine_->callee, coroutine_->stack, kStackBytes, &NloptRun::entry, this);
  resume();  // to the first point, or to the end
}

NloptRun::~NloptRun() { shut_down(); }

void NloptRun::entry(NloptRun* self) noexcept {
#ifdef COMPCTL_ASAN
  __sanitizer_finish_switch_fiber(nullptr, &self->coroutine_->caller_stack, &self->coroutine_->caller_stack_size);
#endif
  self->work();
}

double NloptRun::objective(unsigned n, const double* x, double* /*gradient*/, void* self) noexcept {
  return static_cast<NloptRun*>(self)->on_point(n, x);
}

// Runs on the coroutine, inside nlopt_optimize(). Nothing may propagate out of here into NLopt's C frames:
// a failure is stored, NLopt is told to stop, and the caller rethrows it.
double NloptRun::on_point(unsigned n, const double* x) noexcept {
  ++callbacks_;
  if (error_ || abandon_) return give_up();
  try {
    point_ = Eigen::Map<const Eigen::VectorXd>(x, static_cast<Eigen::Index>(n));
  } catch (...) {
    error_ = std::current_exception();
    return give_up();
  }
  yield(false);
  if (abandon_) return give_up();
  last_reply_ = reply_;
  return reply_;
}

// Ends the run from inside NLopt (force_stop is a plain int that NLopt reads between evaluations). Two
// NLopt 2.7.1 defects shape this: GN_ORIG_DIRECT(_L) reads uninitialised memory and may crash when stopped
// during its very first evaluation, so the stop waits for the second one; and LN_NEWUOA_BOUND loops forever
// inside NLopt (no more callbacks) when the stopping evaluation returns HUGE_VAL, so the value returned is
// one NLopt has seen already (0 before any).
double NloptRun::give_up() noexcept {
  if (callbacks_ > 1) nlopt_force_stop(opt_.get());
  return last_reply_;
}

void NloptRun::work() noexcept {
  nlopt_result r = NLOPT_FAILURE;
  try {
    nlopt_srand(static_cast<unsigned long>(seed_));  // into this run's own copy of NLopt's random state
    double minf = HUGE_VAL;
    r = nlopt_optimize(opt_.get(), x_.data(), &minf);
    const char* text = nlopt_get_errmsg(opt_.get());
    if (text != nullptr) message_ = text;
  } catch (...) {
    if (!error_) error_ = std::current_exception();
  }
  result_ = r;
  returned_ = true;
  yield(true);
}

// The caller's side of a switch: this run's NLopt state in, run until the coroutine yields, state out.
void NloptRun::resume() {
  Coroutine& c = *coroutine_;
  const NloptTls& tls = nlopt_tls();
  std::vector<std::byte>& outside = outside_state();
  outside.resize(tls.size);
  std::memcpy(outside.data(), tls.live, tls.size);
  std::memcpy(tls.live, c.nlopt_state.data(), tls.size);
#ifdef COMPCTL_TSAN
  c.caller_fiber = __tsan_get_current_fiber();
  __tsan_switch_to_fiber(c.fiber, 0);
#endif
#ifdef COMPCTL_ASAN
  void* fake_stack = nullptr;
  __sanitizer_start_switch_fiber(&fake_stack, c.stack, kStackBytes);
#endif
  switch_context(c.caller, c.callee);
#ifdef COMPCTL_ASAN
  __sanitizer_finish_switch_fiber(fake_stack, nullptr, nullptr);
#endif
  std::memcpy(c.nlopt_state.data(), tls.live, tls.size);
  std::memcpy(tls.live, outside.data(), tls.size);
  if (!returned_) return;
  finished_ = true;
  coroutine_.reset();  // the stack is not needed any more
  if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
}

// The coroutine's side: back to the caller; last: for good (ASan may then drop the coroutine's fake stack).
void NloptRun::yield(bool last) noexcept {
  Coroutine& c = *coroutine_;
#ifdef COMPCTL_TSAN
  __tsan_switch_to_fiber(c.caller_fiber, 0);
#endif
#ifdef COMPCTL_ASAN
  __sanitizer_start_switch_fiber(last ? nullptr : &c.fake_stack, c.caller_stack, c.caller_stack_size);
#else
  (void)last;
#endif
  switch_context(c.callee, c.caller);
#ifdef COMPCTL_ASAN
  __sanitizer_finish_switch_fiber(c.fake_stack, &c.caller_stack, &c.caller_stack_size);
#endif
}

void NloptRun::answer(double fitness) {
  if (finished_) throw std::logic_error("NloptRun::answer() after nlopt_optimize() returned");
  reply_ = fitness;
  resume();
}

void NloptRun::shut_down() noexcept {
  if (finished_ || !coroutine_) return;
  abandon_ = true;
  try {
    resume();  // every callback from now on returns at once, so this runs NLopt to its end
  } catch (...) {
    // the error of a run being abandoned has nobody to go to
  }
}

std::string NloptRun::result_name() const {
  const char* text = nlopt_result_to_string(static_cast<nlopt_result>(result_));
  return text != nullptr ? text : std::to_string(result_);
}

}  // namespace compctl
