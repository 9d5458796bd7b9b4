#include "fit_figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <compctl/core/json.hpp>
#include <compctl/core/statistics.hpp>

#include "format.hpp"
#include "gnuplot.hpp"
#include "output.hpp"

namespace compctl {
namespace {

// Fig. 4: every function of the first pretrained trial (or the first scratch trial), target dashed.
void learned_vs_target(const std::string& out, const FunctionFitting& objective,
                       const std::vector<ScenarioResult>& results) {
  const ScenarioResult* trial = nullptr;
  for (const auto& r : results)
    if (!trial || (r.scenario == "pretrained" && trial->scenario != "pretrained")) trial = &r;
  if (!trial || trial->tasks.empty()) return;
  std::ostringstream data;
  data << "# t phase, then per function: target learned (" << trial->scenario << " trial, seed " << trial->seed
       << ")\n";
  const Eigen::VectorXd& phases = objective.phases();
  for (Eigen::Index t = 0; t < phases.size(); ++t) {
    data << t << ' ' << data_number(phases[t]);
    for (const auto& task : trial->tasks)
      data << ' ' << data_number(objective.target(task.task)[t]) << ' '
           << data_number(task.outputs.size() ? task.outputs(0, t) : NAN);
    data << '\n';
  }
  write_output(out, "fig4_learned_vs_target.dat", data.str());
  const std::size_t n = trial->tasks.size();
  const int columns = n > 4 ? 4 : static_cast<int>(n);
  const int rows = static_cast<int>((n + columns - 1) / columns);
  std::ostringstream script;
  script << "set multiplot layout " << rows << "," << columns << " title 'learned (solid) vs target (dashed), "
         << trial->scenario << " trial, seed " << trial->seed << "'\nset xlabel 'phase x (rad)'\nunset key\nset grid\n";
  for (std::size_t i = 0; i < n; ++i) {
    const auto& task = trial->tasks[i];
    script << "set title '" << task.name << " (error " << short_number(task.error) << ")'\n"
           << "plot 'fig4_learned_vs_target.dat' using 2:" << 3 + 2 * i << " with lines dt 2 lw 2 lc rgb '#888888', "
           << "'' using 2:" << 4 + 2 * i << " with lines lw 2 lc rgb '#1f77b4'\n";
  }
  script << "unset multiplot\n";
  render_figure(out, "fig4_learned_vs_target", script.str(), 300 * columns, 260 * rows);
}

// Fig. 5 as the paper draws it: per function and scenario a bar of the mean epochs over the trials (a trial that
// missed the threshold counts with the epochs it used, the whole limit), the median and quartiles marked on it,
// and every trial as a point, a miss as a red cross on the limit.
void epochs_bars(const std::string& out, const std::vector<ScenarioResult>& results,
                 const std::vector<std::string>& names, const nlohmann::json& report) {
  const nlohmann::json::json_pointer limit_at("/experiment/learner/max_epochs"), reading_at("/experiment/reading");
  const nlohmann::json epoch_limit = report.contains(limit_at) ? report.at(limit_at) : nlohmann::json();
  const std::string reading = report.contains(reading_at) ? report.at(reading_at).get<std::string>() : "custom";
  std::ostringstream bars, trials;
  bars << "# x function mean median q1 q3 scenario(0 scratch, 1 pretrained) misses trials (epochs)\n";
  trials << "# x epochs reached(1) or missed(0), one line per trial\n";
  bool any[2] = {false, false};
  for (std::size_t i = 0; i < names.size(); ++i)
    for (int k = 0; k < 2; ++k) {
      const std::string scenario = k == 0 ? "scratch" : "pretrained";
      std::vector<double> epochs;
      int misses = 0;
      const double x = static_cast<double>(i) + (k == 0 ? -0.2 : 0.2);
      for (const auto& r : results)
        if (r.scenario == scenario)
          for (const auto& t : r.tasks)
            if (t.name == names[i]) {
              epochs.push_back(static_cast<double>(t.epochs));
              misses += t.reached_threshold ? 0 : 1;
              trials << data_number(x) << ' ' << t.epochs << ' ' << (t.reached_threshold ? 1 : 0) << '\n';
            }
      if (epochs.empty()) continue;
      any[k] = true;
      double mean = 0.0;
      for (double e : epochs) mean += e / static_cast<double>(epochs.size());
      bars << data_number(x) << ' ' << names[i] << ' ' << data_number(std::max(mean, 1.0)) << ' '
           << data_number(std::max(median(epochs), 1.0)) << ' ' << data_number(std::max(quantile(epochs, 0.25), 1.0))
           << ' ' << data_number(std::max(quantile(epochs, 0.75), 1.0)) << ' ' << k << ' ' << misses << ' '
           << epochs.size() << '\n';
    }
  if (!any[0] && !any[1]) return;
  write_output(out, "fig5_epochs.dat", bars.str());
  write_output(out, "fig5_trials.dat", trials.str());
  std::ostringstream script, xtics;
  for (std::size_t i = 0; i < names.size(); ++i) xtics << (i ? ", " : "") << "'" << names[i] << "' " << i;
  script << "set title 'epochs to reach the threshold, reading " << reading
         << ": bar = mean over trials (a miss counts with the whole limit)'\n"
         << "set style fill solid 0.5 border -1\nset boxwidth 0.36\nset logscale y\nset ylabel 'epochs'\n"
         << "set grid ytics\nset key outside bottom center horizontal\nset xrange [-0.6:" << names.size()
         << "-0.4]\nset xtics (" << xtics.str() << ")\n";
  if (epoch_limit.is_number() && epoch_limit.get<double>() > 0.0) {
    const std::string limit = data_number(epoch_limit.get<double>());
    // Up to the next power of ten with room for the label, so that the log axis keeps its decade labels.
    const double top = std::pow(10.0, std::ceil(std::log10(epoch_limit.get<double>() * 1.5)));
    script << "set yrange [0.8:" << data_number(top) << "]\n"
           << "set arrow from graph 0, first " << limit << " to graph 1, first " << limit
           << " nohead dt 2 lw 2 lc rgb '#d62728' front\n"
           << "set label 'epoch limit " << limit << "' at graph 0.99, first " << limit
           << " * 1.25 right tc rgb '#d62728' front\n";
  }
  std::vector<std::string> plots;
  if (any[0])
    plots.push_back("'fig5_epochs.dat' using 1:($7 == 0 ? $3 : 1/0) with boxes lc rgb '#1f77b4' title 'scratch: mean'");
  if (any[1])
    plots.push_back(
        "'fig5_epochs.dat' using 1:($7 == 1 ? $3 : 1/0) with boxes lc rgb '#2ca02c' title 'pretrained on B1-B3: "
        "mean'");
  plots.push_back(
      "'fig5_epochs.dat' using 1:4:5:6 with yerrorbars pt 7 ps 1.2 lw 2 lc rgb 'black' title 'median, bar q1 to q3'");
  plots.push_back(
      "'fig5_trials.dat' using 1:($3 == 1 ? $2 : 1/0) with points pt 6 ps 0.6 lc rgb '#555555' title 'a trial "
      "that reached the threshold'");
  plots.push_back(
      "'fig5_trials.dat' using 1:($3 == 0 ? $2 : 1/0) with points pt 2 ps 1.5 lw 2 lc rgb '#d62728' title 'a trial "
      "that missed it (counted at the limit)'");
  script << "plot ";
  for (std::size_t i = 0; i < plots.size(); ++i) script << (i ? ", " : "") << plots[i];
  script << '\n';
  render_figure(out, "fig5_epochs", script.str(), 1000, 560);
}

// Fig. 6: the mean gating table of the pretrained scenario, one group per function, log scale.
void gating_table(const std::string& out, const nlohmann::json& report) {
  const auto& summary = report.at("summary");
  if (!summary.contains("pretrained") || !summary["pretrained"].contains("gating")) return;
  const Eigen::MatrixXd table = matrix_from_json(summary["pretrained"]["gating"], "gating");
  const auto& names = summary["pretrained"]["order"];
  std::ostringstream data;
  data << "# row function, then the mean gating weight of each sub-controller (NaN: not yet trained)\n";
  for (Eigen::Index r = 0; r < table.rows(); ++r) {
    data << names[static_cast<std::size_t>(r)].get<std::string>();
    for (Eigen::Index c = 0; c < table.cols(); ++c)
      data << ' ' << (c <= r ? data_number(std::max(table(r, c), 1e-12)) : "NaN");
    data << '\n';
  }
  write_output(out, "fig6_gating.dat", data.str());
  std::ostringstream script;
  script << "set title 'gating weights after all training (mean over trials), log scale'\nset style data histogram\n"
            "set style histogram cluster gap 1\nset style fill solid 0.8 border -1\nset logscale y\nset yrange "
            "[1e-4:1.5]\n"
            "set ylabel 'weight w_{ks}'\nset xlabel 'task (gating row)'\nset grid ytics\nset key outside right title "
            "'sub-controller'\nplot ";
  for (Eigen::Index c = 0; c < table.cols(); ++c)
    script << (c ? ", " : "") << "'fig6_gating.dat' using " << c + 2 << (c ? "" : ":xtic(1)") << " title '"
           << names[static_cast<std::size_t>(c)].get<std::string>() << "'";
  script << '\n';
  render_figure(out, "fig6_gating", script.str(), 1000, 500);
}

// Forgetting: each function's error after all training, per method (first baseline seed).
void forgetting(const std::string& out, const nlohmann::json& report) {
  if (!report.contains("forgetting") || report["forgetting"].empty()) return;
  const auto& table = report["forgetting"][0];
  std::ostringstream data;
  data << "# function, then the error after all training per method:";
  for (const auto& row : table["rows"]) data << ' ' << row["method"].get<std::string>();
  data << " (seed " << table["seed"] << ")\n";
  for (std::size_t j = 0; j < table["tasks"].size(); ++j) {
    data << table["tasks"][j].get<std::string>();
    for (const auto& row : table["rows"])
      data << ' ' << data_number(std::max(double_from_json(row["after_all"][j], "after_all"), 1e-6));
    data << '\n';
  }
  write_output(out, "forgetting.dat", data.str());
  std::ostringstream script;
  script << "set title 'error on each function after all training (seed " << table["seed"]
         << "): does it forget?'\nset style data histogram\nset style histogram cluster gap 1\n"
            "set style fill solid 0.8 border -1\nset logscale y\nset ylabel 'sum of squared errors'\nset grid "
            "ytics\nset key top left\nplot ";
  std::size_t i = 0;
  for (const auto& row : table["rows"]) {
    script << (i ? ", " : "") << "'forgetting.dat' using " << i + 2 << (i ? "" : ":xtic(1)") << " title '"
           << row["method"].get<std::string>() << " (" << row["parameters"] << " parameters)'";
    ++i;
  }
  script << '\n';
  render_figure(out, "forgetting", script.str());
}

}  // namespace

void write_fit_figures(const std::string& out, const FunctionFitting& objective,
                       const std::vector<ScenarioResult>& results, const nlohmann::json& report) {
  std::vector<std::string> names;
  for (std::size_t j = 0; j < objective.task_count(); ++j) names.push_back(objective.task_name(j));
  learned_vs_target(out, objective, results);
  epochs_bars(out, results, names, report);
  gating_table(out, report);
  forgetting(out, report);
}

}  // namespace compctl
