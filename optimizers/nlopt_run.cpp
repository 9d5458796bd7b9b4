#include "nlopt_run.hpp"

#include <nlopt.h>

#include <cmath>
#include <compctl/core/error.hpp>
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

}  // namespace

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

  worker_ = std::thread([this] { work(); });
  try {
    await();
  } catch (...) {
    shut_down();
    throw;
  }
}

NloptRun::~NloptRun() { shut_down(); }

double NloptRun::objective(unsigned n, const double* x, double* /*gradient*/, void* self) noexcept {
  return static_cast<NloptRun*>(self)->on_point(n, x);
}

// Runs on the worker, inside nlopt_optimize(). Nothing may propagate out of here into NLopt's C frames:
// a failure is stored, NLopt is told to stop, and the caller's thread rethrows it.
double NloptRun::on_point(unsigned n, const double* x) noexcept {
  ++callbacks_;
  if (worker_error_) return give_up();
  try {
    std::unique_lock lock(mutex_);
    if (!abandon_) {
      request_ = Eigen::Map<const Eigen::VectorXd>(x, static_cast<Eigen::Index>(n));
      phase_ = Phase::asking;
      changed_.notify_all();
      changed_.wait(lock, [this] { return phase_ == Phase::answered || abandon_; });
    }
    if (abandon_) return give_up();
    phase_ = Phase::running;
    last_reply_ = reply_;
    return reply_;
  } catch (...) {
    worker_error_ = std::current_exception();
    return give_up();
  }
}

// Ends the run from the worker's own thread (force_stop is a plain int that NLopt reads between
// evaluations, so it is set here rather than from the destructor's thread). Two NLopt 2.7.1 defects shape
// this: GN_ORIG_DIRECT(_L) reads uninitialised memory and may crash when stopped during its very first
// evaluation, so the stop waits for the second one; and LN_NEWUOA_BOUND loops forever inside NLopt (no
// more callbacks) when the stopping evaluation returns HUGE_VAL, so the value returned is one NLopt has
// seen already (0 before any).
double NloptRun::give_up() noexcept {
  if (callbacks_ > 1) nlopt_force_stop(opt_.get());
  return last_reply_;
}

void NloptRun::work() noexcept {
  nlopt_result r = NLOPT_FAILURE;
  std::string message;
  try {
    // NLopt's Mersenne twister is thread-local (THREADLOCAL in mt19937ar.c): seeding here, on the thread
    // that runs the algorithm, makes the run reproducible and independent of every other thread.
    nlopt_srand(static_cast<unsigned long>(seed_));
    double minf = HUGE_VAL;
    r = nlopt_optimize(opt_.get(), x_.data(), &minf);
    const char* text = nlopt_get_errmsg(opt_.get());
    if (text != nullptr) message = text;
  } catch (...) {
    if (!worker_error_) worker_error_ = std::current_exception();
  }
  std::lock_guard lock(mutex_);
  shared_result_ = r;
  shared_message_ = std::move(message);
  shared_error_ = worker_error_;
  phase_ = Phase::finished;
  changed_.notify_all();
}

void NloptRun::await() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [this] { return phase_ == Phase::asking || phase_ == Phase::finished; });
  if (phase_ == Phase::asking) {
    point_ = request_;
    return;
  }
  result_ = shared_result_;
  message_ = shared_message_;
  const std::exception_ptr error = shared_error_;
  lock.unlock();
  worker_.join();
  finished_ = true;
  if (error) std::rethrow_exception(error);
}

void NloptRun::answer(double fitness) {
  if (finished_) throw std::logic_error("NloptRun::answer() after nlopt_optimize() returned");
  {
    std::lock_guard lock(mutex_);
    reply_ = fitness;
    phase_ = Phase::answered;
  }
  changed_.notify_all();
  await();
}

void NloptRun::shut_down() noexcept {
  if (!worker_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    abandon_ = true;
  }
  changed_.notify_all();
  worker_.join();
}

std::string NloptRun::result_name() const {
  const char* text = nlopt_result_to_string(static_cast<nlopt_result>(result_));
  return text != nullptr ? text : std::to_string(result_);
}

}  // namespace compctl
