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

// Fig. 5: epochs per function and scenario, bars at the median, error bars from q1 to q3, and the epoch limit
// drawn across: a bar that ends on it is a median trial that never reached the threshold.
void epochs_bars(const std::string& out, const std::vector<ScenarioResult>& results,
                 const std::vector<std::string>& names, const nlohmann::json& epoch_limit) {
  std::ostringstream data;
  data << "# function scratch_median q1 q3 pretrained_median q1 q3 (epochs; NaN where the scenario lacks it)\n";
  for (const auto& name : names) {
    data << name;
    for (const std::string scenario : {"scratch", "pretrained"}) {
      std::vector<double> epochs;
      for (const auto& r : results)
        if (r.scenario == scenario)
          for (const auto& t : r.tasks)
            if (t.name == name) epochs.push_back(static_cast<double>(t.epochs));
      data << ' ' << data_number(median(epochs)) << ' '
           << data_number(quantile(epochs.empty() ? std::vector<double>{NAN} : epochs, 0.25)) << ' '
           << data_number(quantile(epochs.empty() ? std::vector<double>{NAN} : epochs, 0.75));
    }
    data << '\n';
  }
  write_output(out, "fig5_epochs.dat", data.str());
  std::ostringstream script;
  script << "set title 'epochs to reach the threshold: median, bars from q1 to q3'\nset style data histogram\n"
            "set style histogram errorbars gap 2 lw 1\nset style fill solid 0.6 border -1\nset logscale y\n"
            "set ylabel 'epochs'\nset grid ytics\nset key top left\n";
  if (epoch_limit.is_number() && epoch_limit.get<double>() > 0.0) {
    const std::string limit = data_number(epoch_limit.get<double>());
    // Up to the next power of ten with room for the label, so that the log axis keeps its decade labels.
    const double top = std::pow(10.0, std::ceil(std::log10(epoch_limit.get<double>() * 1.5)));
    script << "set yrange [*:" << data_number(top) << "]\n"
           << "set arrow from graph 0, first " << limit << " to graph 1, first " << limit
           << " nohead dt 2 lw 2 lc rgb '#d62728' front\n"
           << "set label 'epoch limit " << limit
           << ": a bar up to it did not reach the threshold' at graph 0.99, first " << limit
           << " * 1.25 right tc rgb '#d62728' front\n";
  }
  // Only the scenarios that ran: gnuplot refuses a histogram column of NaN alone.
  const auto ran = [&](const std::string& scenario) {
    return std::any_of(results.begin(), results.end(), [&](const ScenarioResult& r) { return r.scenario == scenario; });
  };
  std::vector<std::string> plots;
  if (ran("scratch")) plots.push_back("using 2:3:4:xtic(1) title 'scratch' lc rgb '#1f77b4'");
  if (ran("pretrained"))
    plots.push_back(std::string("using 5:6:7") + (plots.empty() ? ":xtic(1)" : "") +
                    " title 'pretrained on B1-B3' lc rgb '#2ca02c'");
  if (plots.empty()) return;
  script << "plot 'fig5_epochs.dat' " << plots[0];
  for (std::size_t i = 1; i < plots.size(); ++i) script << ", '' " << plots[i];
  script << '\n';
  render_figure(out, "fig5_epochs", script.str());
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
  const nlohmann::json::json_pointer limit("/experiment/learner/max_epochs");
  epochs_bars(out, results, names, report.contains(limit) ? report.at(limit) : nlohmann::json());
  gating_table(out, report);
  forgetting(out, report);
}

}  // namespace compctl
