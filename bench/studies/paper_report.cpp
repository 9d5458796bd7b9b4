#include "paper_report.hpp"

#include "paper.hpp"

#include <algorithm>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/statistics.hpp>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <sstream>

#include "format.hpp"
#include "gnuplot.hpp"
#include "output.hpp"

namespace compctl {
namespace {

double number_of(const nlohmann::json& j, const std::string& field) { return double_from_json(j, field); }

nlohmann::json spread(const std::vector<double>& values) {
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  nlohmann::json all = nlohmann::json::array();
  for (double v : values) all.push_back(double_to_json(v));
  return {{"median", double_to_json(median(values))},
          {"q1", double_to_json(quantile(values, 0.25))},
          {"q3", double_to_json(quantile(values, 0.75))},
          {"min", double_to_json(*lo)},
          {"max", double_to_json(*hi)},
          {"all", all}};
}

// "median [q1, q3]" of a spread() or of fit_epochs_table()'s "epochs".
std::string median_quartiles(const nlohmann::json& s) {
  return report_number(number_of(s.at("median"), "median")) + " [" + report_number(number_of(s.at("q1"), "q1")) + ", " +
         report_number(number_of(s.at("q3"), "q3")) + "]";
}

std::string dump_value(const nlohmann::json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

bool file_exists(const std::string& out, const std::string& relative) {
  return std::filesystem::is_regular_file(std::filesystem::path(out) / relative);
}

const nlohmann::json* table_row(const nlohmann::json& table, const std::string& scenario, const std::string& function) {
  for (const auto& row : table)
    if (row.at("scenario") == scenario && row.at("function") == function) return &row;
  return nullptr;
}

// The paper's statements on the gating table (Fig. 6, section IV.B), each with the rule this report checks it
// by, on the mean gating table of the pretrained scenario (rows and columns named by `names`).
struct GatingClaim {
  std::string target;
  std::string paper;
  std::string rule;
  std::function<bool(const std::map<std::string, double>& row)> holds;
};

std::vector<GatingClaim> gating_claims() {
  auto w = [](const std::map<std::string, double>& row, const std::string& name) {
    const auto it = row.find(name);
    return it == row.end() ? 0.0 : it->second;
  };
  auto largest = [](const std::map<std::string, double>& row) {
    std::string best;
    double value = -1.0;
    for (const auto& [name, v] : row)
      if (v > value) best = name, value = v;
    return best;
  };
  return {
      {"T1", "substantially re-uses the basis B1 in addition to its own T1", "w(B1) >= 0.1 and w(T1) >= 0.1",
       [=](const auto& row) { return w(row, "B1") >= 0.1 && w(row, "T1") >= 0.1; }},
      {"T2", "mostly uses B1 and a little bit of B2", "B1 has the largest weight of the row",
       [=](const auto& row) { return largest(row) == "B1"; }},
      {"T3", "has evolved its own sub-controller only", "w(T3) >= 0.9",
       [=](const auto& row) { return w(row, "T3") >= 0.9; }},
      {"T4", "is almost fully decomposed onto the preceding sub-controllers, literally no share to its own",
       "w(T4) < 0.05", [=](const auto& row) { return w(row, "T4") < 0.05; }},
  };
}

std::string join(const std::vector<std::string>& items, const std::string& empty) {
  if (items.empty()) return empty;
  std::string s;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i) s += ", ";
    s += items[i];
  }
  return s;
}

}  // namespace

nlohmann::json fit_epochs_table(const nlohmann::json& fit) {
  std::vector<std::string> names;
  for (const auto& n : fit.at("experiment").at("basis")) names.push_back(n.get<std::string>());
  for (const auto& n : fit.at("experiment").at("targets")) names.push_back(n.get<std::string>());
  nlohmann::json table = nlohmann::json::array();
  for (const auto& name : names) {
    for (const std::string scenario : {"scratch", "pretrained"}) {
      std::vector<double> epochs, errors;
      nlohmann::json reached_all = nlohmann::json::array();
      int reached = 0;
      for (const auto& trial : fit.at("trials")) {
        if (trial.at("scenario") != scenario) continue;
        for (const auto& task : trial.at("tasks")) {
          if (task.at("name") != name) continue;
          epochs.push_back(number_of(task.at("epochs"), "epochs"));
          errors.push_back(number_of(task.at("error"), "error"));
          reached += task.at("reached_threshold").get<bool>() ? 1 : 0;
          reached_all.push_back(task.at("reached_threshold").get<bool>());
        }
      }
      if (epochs.empty()) continue;
      table.push_back({{"scenario", scenario},
                       {"function", name},
                       {"trials", epochs.size()},
                       {"reached", reached},
                       {"epochs",
                        {{"median", double_to_json(median(epochs))},
                         {"q1", double_to_json(quantile(epochs, 0.25))},
                         {"q3", double_to_json(quantile(epochs, 0.75))}}},
                       {"epochs_all", epochs},
                       {"reached_all", reached_all},
                       {"error_median", double_to_json(median(errors))}});
    }
  }
  return table;
}

nlohmann::json snake_seeds_summary(const std::vector<nlohmann::json>& runs) {
  if (runs.empty()) throw ConfigError("snake_trials", "0", "the summary needs at least one run");
  nlohmann::json seeds = nlohmann::json::array();
  std::vector<std::string> styles;
  struct Columns {
    std::vector<double> reward, distance, side, heading, episodes;
    int turn_reached = 0;
    int reuses = 0;  // runs whose row gives every earlier sub-controller a weight >= 0.05
    std::vector<Eigen::VectorXd> gating;
  };
  std::map<std::string, Columns> by;
  for (const auto& run : runs) {
    seeds.push_back(run.at("settings").at("seed"));
    for (const auto& s : run.at("styles")) {
      const std::string style = s.at("style").get<std::string>();
      if (!by.count(style)) styles.push_back(style);
      Columns& c = by[style];
      c.reward.push_back(number_of(s.at("reward"), "reward"));
      c.distance.push_back(number_of(s.at("distance"), "distance"));
      c.side.push_back(number_of(s.at("side"), "side"));
      c.heading.push_back(number_of(s.at("heading_degrees"), "heading_degrees"));
      c.episodes.push_back(number_of(s.at("episodes"), "episodes"));
      c.turn_reached += s.at("turn_reached").get<bool>() ? 1 : 0;
      c.gating.push_back(vector_from_json(s.at("gating_weights"), "gating_weights"));
      const Eigen::VectorXd& w = c.gating.back();
      c.reuses += w.size() > 0 && (w.head(w.size() - 1).array() >= 0.05).all() ? 1 : 0;
    }
  }
  nlohmann::json per_style = nlohmann::json::object();
  int left = 0, left_positive = 0, right = 0, right_negative = 0;
  for (const auto& style : styles) {
    const Columns& c = by[style];
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(c.gating.front().size());
    bool same = true;
    for (const auto& g : c.gating) same = same && g.size() == mean.size();
    if (same) {
      for (const auto& g : c.gating) mean += g;
      mean /= static_cast<double>(c.gating.size());
    }
    per_style[style] = {{"runs", c.reward.size()},
                        {"reward", spread(c.reward)},
                        {"distance", spread(c.distance)},
                        {"side", spread(c.side)},
                        {"heading_degrees", spread(c.heading)},
                        {"episodes", spread(c.episodes)},
                        {"turn_reached", c.turn_reached},
                        {"reuses_every_earlier", c.reuses},
                        {"gating_weights_mean", same ? vector_to_json(mean) : nlohmann::json()}};
    for (double s : c.side) {
      if (style == "left") ++left, left_positive += s > 0.0 ? 1 : 0;
      if (style == "right") ++right, right_negative += s < 0.0 ? 1 : 0;
    }
  }
  nlohmann::json order = styles;
  return {{"seeds", seeds},
          {"styles", order},
          {"per_style", per_style},
          {"left_turns", left},
          {"left_turns_with_s_positive", left_positive},
          {"right_turns", right},
          {"right_turns_with_s_negative", right_negative}};
}

std::string snake_seeds_csv(const std::vector<nlohmann::json>& runs) {
  std::ostringstream csv;
  csv << "seed,style,row,reward,distance,side,heading_degrees,episodes,turn_reached\n";
  for (const auto& run : runs)
    for (const auto& s : run.at("styles")) {
      char line[400];
      std::snprintf(line, sizeof line, "%s,%s,%s,%.17g,%.17g,%.17g,%.17g,%s,%s\n",
                    dump_value(run.at("settings").at("seed")).c_str(), s.at("style").get<std::string>().c_str(),
                    s.at("row").dump().c_str(), number_of(s.at("reward"), "reward"),
                    number_of(s.at("distance"), "distance"), number_of(s.at("side"), "side"),
                    number_of(s.at("heading_degrees"), "heading_degrees"), s.at("episodes").dump().c_str(),
                    s.at("turn_reached").get<bool>() ? "true" : "false");
      csv << line;
    }
  return csv.str();
}

namespace {

// What the report's sections share: the text, the results folder and the figures found missing.
struct Report {
  std::ostringstream md;
  std::string out;
  std::vector<std::string> missing;

  // An embedded figure when its PNG exists, otherwise a line saying it is missing and where its script is.
  void figure(const std::string& relative, const std::string& caption) {
    if (file_exists(out, relative)) {
      md << "![" << caption << "](" << relative << ")\n\n";
      return;
    }
    std::string script = relative.substr(0, relative.size() - 4) + ".gp";
    md << "*Figure not rendered: " << caption << " (`" << relative << "` is missing; its gnuplot script is `" << script
       << "`" << (file_exists(out, script) ? "" : ", also missing") << ").*\n\n";
    missing.push_back(relative);
  }
};

void how_it_was_made(Report& r, const nlohmann::json& paper) {
  const nlohmann::json& settings = paper.at("settings");
  const nlohmann::json& seconds = paper.at("seconds");
  r.md << "# Reproduction of Makukhin, \"A Compositional Neuro-Controller for Advanced Motor Control Tasks\"\n\n"
       << "Both experiments of the paper, run by `compctl paper` at the "
       << (paper.at("size") == "full" ? "paper's sizes (`--full`)" : "reduced default size") << ".\n\n"
       << "## How this was made\n\n"
       << "- Command: `" << paper.value("command_line", std::string("(not recorded)")) << "`\n"
       << "- Build: " << paper.at("build").dump() << "\n"
       << "- Wall time: " << fixed_number(number_of(seconds.at("total"), "total"), 1) << " s in all (experiment 1 "
       << fixed_number(number_of(seconds.at("fit"), "fit"), 1) << " s with its runs beside"
       << (seconds.contains("sensitivity")
               ? " and the sensitivity table's " +
                     fixed_number(number_of(seconds.at("sensitivity"), "sensitivity"), 1) + " s"
               : std::string())
       << ", experiment 2 " << fixed_number(number_of(seconds.at("snake"), "snake"), 1) << " s) on "
       << settings.at("threads") << " threads\n"
       << "- Files: `paper.json` (everything below, as numbers), `fit/` (fit.json, fit.csv, summary.txt, figures), "
          "and as `fit/` each run beside it (`fit-strict/`, `fit-random-search/`), `snake/summary.json`, "
          "`snake/summary.csv`, `snake/seed-N/` (snake.json, controller.json, figures), and as `snake/` random "
          "search's (`snake-random-search/`), `sensitivity.json` (the sensitivity table)\n\n";
}

void settings_and_seeds(Report& r, const nlohmann::json& paper) {
  const nlohmann::json& settings = paper.at("settings");
  const nlohmann::json& paper_sizes = paper.at("paper_sizes");
  r.md << "## Settings and seeds\n\n"
       << "| setting | this run | the paper |\n|---|---|---|\n";
  for (const auto& [key, value] : settings.items()) {
    const std::string theirs = paper_sizes.contains(key) ? dump_value(paper_sizes[key]) : "";
    r.md << "| `" << key << "` | " << dump_value(value) << " | " << theirs << " |\n";
  }
  r.md << "\nSeeds: experiment 1, trial i (1-based) uses seed " << settings.at("seed") << " + i - 1 in both scenarios ("
       << dump_value(paper.at("seeds").at("fit")) << "); experiment 2, one training run per seed ("
       << dump_value(paper.at("seeds").at("snake")) << "), style j of a run seeded from (seed, j).\n\n";
  const nlohmann::json& reduced = paper.at("reduced");
  if (reduced.empty()) {
    r.md << "Nothing is reduced relative to the paper's sizes.\n\n";
  } else {
    // At --full only our choices (the reading) differ: there is no larger size to point to.
    r.md << "**Reduced or changed relative to the paper**"
         << (paper.at("settings").at("full").get<bool>() ? ":\n\n" : " (`--full` runs the paper's sizes):\n\n");
    for (const auto& d : reduced)
      r.md << "- `" << d.at("setting").get<std::string>() << "`: " << dump_value(d.at("this_run")) << " instead of "
           << dump_value(d.at("paper")) << ": " << d.at("why").get<std::string>() << "\n";
    r.md << "\n";
  }
  r.md << "Every other setting of the two experiments, as resolved (the defaults, the `--fitting` and `--snake` "
          "objects, then the flags):\n\n<details><summary>experiment 1 (fit)</summary>\n\n```json\n"
       << paper.at("fit").at("experiment").dump(1)
       << "\n```\n</details>\n\n<details><summary>experiment 2 (snake)</summary>\n\n```json\n"
       << paper.at("snake").at("experiment").dump(1) << "\n```\n</details>\n\n";
}

void experiment1_table(Report& r, const nlohmann::json& fit) {
  const nlohmann::json& table = fit.at("table");
  const nlohmann::json& learner = fit.at("experiment").at("learner");
  r.md << "## Experiment 1: incremental learning of periodic functions (Figs. 4-6)\n\n"
       << "Epochs (generations) to reach error <= " << dump_value(learner.at("threshold")) << " (limit "
       << dump_value(learner.at("max_epochs")) << "), optimiser " << dump_value(learner.at("optimizer"))
       << ": median [q1, q3] over the trials, and how many trials reached the threshold (a trial that missed it "
          "counts with the whole limit). The paper gives no numbers for Fig. 5, only bars; its claim: "
          "\"pre-training the controller results in faster learning for all target functions\".\n\n"
       << "| function | scratch | reached | pretrained on the basis | reached | scratch / pretrained (medians; > 1: "
          "pretrained faster) |\n"
       << "|---|---|---|---|---|---|\n";
  std::vector<std::string> names;
  for (const auto& n : fit.at("experiment").at("basis")) names.push_back(n.get<std::string>());
  for (const auto& n : fit.at("experiment").at("targets")) names.push_back(n.get<std::string>());
  auto cell = [](const nlohmann::json* row) { return row ? median_quartiles(row->at("epochs")) : std::string("-"); };
  auto reached = [](const nlohmann::json* row) {
    return row ? row->at("reached").dump() + "/" + row->at("trials").dump() : std::string("-");
  };
  for (const auto& name : names) {
    const nlohmann::json* scratch = table_row(table, "scratch", name);
    const nlohmann::json* pretrained = table_row(table, "pretrained", name);
    if (!scratch && !pretrained) continue;
    std::string ratio = "-";
    if (scratch && pretrained) {
      const double a = number_of(scratch->at("epochs").at("median"), "median");
      const double b = number_of(pretrained->at("epochs").at("median"), "median");
      ratio = report_number(a / b);
    }
    r.md << "| " << name << " | " << cell(scratch) << " | " << reached(scratch) << " | " << cell(pretrained) << " | "
         << reached(pretrained) << " | " << ratio << " |\n";
  }
  r.md
      << "\n(The basis functions B1-B3 are learnt only in the pretrained scenario, first, on an empty controller.)\n\n";
  r.figure("fit/fig4_learned_vs_target.png", "Fig. 4: learned (solid) vs target (dashed), one trial");
  r.figure("fit/fig5_epochs.png", "Fig. 5, reading " + dump_value(fit.at("experiment").at("reading")) +
                                      ": epochs to the threshold, scratch vs pretrained");
}

// Experiment 1's runs of the paper's optimiser, labelled by reading: the main run, then the strict one.
std::vector<std::pair<std::string, const nlohmann::json*>> reading_runs(const nlohmann::json& paper) {
  std::vector<std::pair<std::string, const nlohmann::json*>> runs = {
      {dump_value(paper.at("settings").at("reading")), &paper.at("fit")}};
  for (const auto& b : paper.at("fit_beside"))
    if (b.at("label") != "random-search") runs.push_back({b.at("label").get<std::string>(), &b});
  return runs;
}

// Experiment 1 under each reading run (the main one, then the beside runs of another reading), side by side:
// per function and scenario, median [q1, q3] epochs and the trials that reached the threshold.
void readings_side_by_side(Report& r, const nlohmann::json& paper) {
  const auto runs = reading_runs(paper);
  if (runs.size() < 2) return;
  r.md << "### Experiment 1 under each reading\n\n"
       << "The paper does not say how many samples its error sums over (section IV: \"the error\" of the learned "
          "function, threshold 0.9). The reading decides whether its RBM-ES learns: under `strict` (100 samples "
          "over two periods, so 0.9 is a mean squared error of 0.009) the fixed sigma2 = 0.4 is far too large for "
          "the threshold's basin; under `coarse` (20 samples over two periods) it reaches the threshold. This run's "
          "default reading is the first column pair; the paper reports that its optimiser learns every target, "
          "which is why `coarse` is the default. Epochs: median [q1, q3], reached/trials; epoch limit";
  for (const auto& [name, run] : runs)
    r.md << (name == runs.front().first ? " " : ", ") << name << " "
         << dump_value(run->at("experiment").at("learner").at("max_epochs"));
  r.md << " (the strict run beside stops after at most " << kStrictBesideEpochs
       << " epochs: most of its runs would spend the whole limit, which at 20000 epochs took 27 of a 30-minute "
          "default run).\n\n| function |";
  for (const auto& [name, run] : runs) r.md << " " << name << ": scratch | " << name << ": pretrained |";
  r.md << "\n|---|";
  for (std::size_t i = 0; i < runs.size(); ++i) r.md << "---|---|";
  r.md << "\n";
  std::vector<std::string> names;
  for (const auto& n : paper.at("fit").at("experiment").at("basis")) names.push_back(n.get<std::string>());
  for (const auto& n : paper.at("fit").at("experiment").at("targets")) names.push_back(n.get<std::string>());
  for (const auto& name : names) {
    r.md << "| " << name << " |";
    for (const auto& [reading, run] : runs)
      for (const char* scenario : {"scratch", "pretrained"}) {
        const nlohmann::json* row = table_row(run->at("table"), scenario, name);
        r.md << " "
             << (row ? median_quartiles(row->at("epochs")) + ", " + row->at("reached").dump() + "/" +
                           row->at("trials").dump()
                     : std::string("-"))
             << " |";
      }
    r.md << "\n";
  }
  r.md << "\n";
  for (std::size_t i = 1; i < runs.size(); ++i)
    r.figure(runs[i].second->at("folder").get<std::string>() + "/fig5_epochs.png",
             "Fig. 5, reading " + runs[i].first + ": epochs to the threshold, scratch vs pretrained");
}

// The sensitivity table (paper.json's "sensitivity"): per reading and optimiser row, each function's reached
// trials and median epochs, "≥" when the median is a miss's (a lower bound).
void sensitivity_table(Report& r, const nlohmann::json& paper) {
  if (!paper.contains("sensitivity")) return;
  const nlohmann::json& table = paper.at("sensitivity");
  const nlohmann::json& settings = table.at("settings");
  const std::string limit = dump_value(settings.at("max_epochs"));
  r.md << "### Sensitivity to the reading and to RBM-ES's sigma2 (experiment 1, scratch)\n\n"
       << "Each function learnt from scratch on a fresh controller, " << dump_value(settings.at("trials"))
       << " trials per cell (seeds " << dump_value(settings.at("first_seed")) << " + i - 1, the same in every cell), "
       << "**epoch limit " << limit << "** per function (not the main run's "
       << dump_value(paper.at("fit").at("experiment").at("learner").at("max_epochs"))
       << ": the table has to stay within the default run's few minutes, so a miss here may still reach the "
          "threshold later). Cell: reached/trials, median epochs (a miss counts with the limit; \"≥\": at least "
          "half the trials missed, so the median is only a lower bound). RBM-ES with the paper's parameters but "
          "its fixed sampling variance sigma2 as given; CMA-ES with its own defaults (its step size adapts, so "
          "sigma2 does not apply: one row per reading). Numbers in `sensitivity.json`.\n\n| reading | optimiser |";
  std::vector<std::string> functions;
  for (const auto& f : settings.at("functions")) functions.push_back(f.get<std::string>());
  for (const auto& f : functions) r.md << " " << f << " |";
  r.md << "\n|---|---|";
  for (std::size_t i = 0; i < functions.size(); ++i) r.md << "---|";
  const nlohmann::json& cells = table.at("cells");
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const nlohmann::json& cell = cells[k];
    if (cell.at("function") == functions.front()) {
      const nlohmann::json& parameters = cell.at("optimizer_parameters");
      r.md << "\n| " << dump_value(cell.at("reading")) << " | " << dump_value(cell.at("optimizer"))
           << (parameters.contains("variance")
                   ? ", sigma2 = " + short_number(number_of(parameters.at("variance"), "variance"))
                   : std::string(", defaults"))
           << " |";
    }
    r.md << " " << cell.at("reached").dump() << "/" << cell.at("trials").dump() << ", "
         << (cell.at("median_censored").get<bool>() ? "≥ " : "")
         << report_number(number_of(cell.at("epochs_median"), "epochs_median")) << " |";
  }
  r.md << "\n\n";
}

// The row's weights >= 0.05, largest first: "B1 0.62, T1 0.31".
std::string large_weights(const std::map<std::string, double>& row) {
  std::vector<std::pair<double, std::string>> sorted;
  for (const auto& [name, v] : row) sorted.push_back({v, name});
  std::sort(sorted.rbegin(), sorted.rend());
  std::string weights;
  for (const auto& [v, name] : sorted)
    if (v >= 0.05) {
      if (!weights.empty()) weights += ", ";
      weights += name;
      weights += ' ';
      weights += fixed_number(v, 2);
    }
  return weights;
}

// The mean gating table of the pretrained trials (Fig. 6) and the paper's reading of it checked; returns one
// "T1 holds" line per claim checked (none without a pretrained scenario).
std::vector<std::string> gating_table(Report& r, const nlohmann::json& summary, const std::string& reading) {
  std::vector<std::string> claim_lines;
  if (!summary.contains("pretrained") || !summary["pretrained"].contains("gating")) return claim_lines;
  const nlohmann::json& gating = summary["pretrained"]["gating"];
  std::vector<std::string> order;
  for (const auto& n : summary["pretrained"]["order"]) order.push_back(n.get<std::string>());
  r.md << "### Gating table (Fig. 6), reading " << reading
       << "\n\nMean over the pretrained trials of each row's gating weights w_ks (row: the "
          "task; column: the sub-controller; `.` where the sub-controller did not exist yet):\n\n| task |";
  for (const auto& n : order) r.md << ' ' << n << " |";
  r.md << "\n|---|";
  for (std::size_t c = 0; c < order.size(); ++c) r.md << "---|";
  r.md << "\n";
  std::map<std::string, std::map<std::string, double>> rows;
  for (std::size_t k = 0; k < order.size() && k < gating.size(); ++k) {
    r.md << "| " << order[k] << " |";
    for (std::size_t c = 0; c < order.size(); ++c) {
      if (c > k) {
        r.md << " . |";
        continue;
      }
      const double v = number_of(gating[k][c], "gating");
      rows[order[k]][order[c]] = v;
      r.md << ' ' << fixed_number(v, 3) << " |";
    }
    r.md << "\n";
  }
  r.md << "\nThe paper's reading of its Fig. 6, checked against this table by the rule shown:\n\n"
       << "| task | the paper | rule | this run |\n|---|---|---|---|\n";
  for (const GatingClaim& claim : gating_claims()) {
    if (!rows.count(claim.target)) continue;
    const bool holds = claim.holds(rows[claim.target]);
    const std::string weights = large_weights(rows[claim.target]);
    r.md << "| " << claim.target << " | " << claim.paper << " | " << claim.rule << " | "
         << (holds ? "holds" : "does not hold") << " (weights >= 0.05: " << (weights.empty() ? "none" : weights)
         << ") |\n";
    claim_lines.push_back(reading + " " + claim.target + (holds ? " holds" : " does not hold"));
  }
  r.md << "\n";
  return claim_lines;
}

void experiment2_table(Report& r, const nlohmann::json& snake) {
  const nlohmann::json& ss = snake.at("summary");
  r.md << "## Experiment 2: locomotion styles of a planar snake (Figs. 8-9)\n\n"
       << "One training run per seed (" << ss.at("seeds").size()
       << " seeds), the styles in sequence on one controller, "
       << dump_value(snake.at("experiment").at("learner").at("max_evaluations"))
       << " episodes per style. Per style over the seeds: median [q1, q3] of the kept controller's episode. d and s "
          "are the centre of mass's displacement and its sideways component in metres (left positive), heading the "
          "head's turn in degrees (left positive). The paper shows one example run (Fig. 8) and gives no numbers; its "
          "claim: three dissociable styles, moving straight, turning left and turning right, learnt in about 600 "
          "episodes each.\n\n"
       << "| style | reward | d (m) | s (m) | heading (deg) | turn limit reached | mean gating row |\n"
       << "|---|---|---|---|---|---|---|\n";
  for (const auto& style_name : ss.at("styles")) {
    const std::string style = style_name.get<std::string>();
    const nlohmann::json& p = ss.at("per_style").at(style);
    std::string gating = "-";
    if (!p.at("gating_weights_mean").is_null()) {
      gating.clear();
      for (const auto& w : p.at("gating_weights_mean")) {
        if (!gating.empty()) gating += ' ';
        gating += fixed_number(number_of(w, "w"), 3);
      }
    }
    r.md << "| " << style << " | " << median_quartiles(p.at("reward")) << " | " << median_quartiles(p.at("distance"))
         << " | " << median_quartiles(p.at("side")) << " | " << median_quartiles(p.at("heading_degrees")) << " | "
         << p.at("turn_reached") << "/" << p.at("runs") << " | " << gating << " |\n";
  }
  r.md << "\nLeft turns ending with s > 0: " << ss.at("left_turns_with_s_positive") << "/" << ss.at("left_turns")
       << "; right turns ending with s < 0: " << ss.at("right_turns_with_s_negative") << "/" << ss.at("right_turns")
       << ". Per seed: `snake/summary.csv`.\n\n";
}

void experiment2_figures(Report& r, const nlohmann::json& snake) {
  r.figure("snake/rewards.png", "reward of each style, one point per seed");
  const nlohmann::json& folders = snake.at("runs");
  if (folders.empty()) return;
  const std::string first = folders[0].get<std::string>();
  r.md << "The figures of the first seed (`" << first << "`):\n\n";
  r.figure(first + "/fig8_trajectories.png", "Fig. 8: head trajectories of the three styles");
  r.figure(first + "/fig9_gating.png", "Fig. 9: the gating table, one group per style");
  r.figure(first + "/learning_curves.png", "best reward against episodes, per style");
  if (folders.size() > 1) {
    r.md << "Every seed's figures:";
    for (const auto& f : folders) {
      const std::string folder = f.get<std::string>();
      r.md << " [" << folder.substr(folder.rfind('/') + 1) << "](" << folder << "/fig8_trajectories.png)";
    }
    r.md << "\n\n";
  }
}

// "= 0.034" or "< 0.001".
std::string p_text(double p) { return p < 0.001 ? "< 0.001" : "= " + fixed_number(p, 3); }

// Two rows of fit_epochs_table() compared: a Mann-Whitney U test with the misses ranked last (every miss is
// censored at the same epoch limit), level 0.05, and the ratio of median epochs a / b with its bootstrap 95 %
// interval (a miss counts with the whole limit).
struct EpochsComparison {
  std::string reached;  // "3/5 vs 5/5"
  std::string p;        // "= 0.012"
  std::string n;        // "5 + 5"
  std::string ratio;    // "3.1 [1.2, 9]", "0.0031 [0.00105, 0.05]"
  bool none_reached = false;
  bool significant = false;
  bool b_faster = false;  // b ranks earlier than a (U of a above its mean under the null)
};

EpochsComparison compare_epochs(const nlohmann::json& a, const nlohmann::json& b) {
  std::vector<CensoredTime> times[2];
  std::vector<double> epochs[2];
  int reached[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    const nlohmann::json& row = k == 0 ? a : b;
    for (std::size_t i = 0; i < row.at("epochs_all").size(); ++i) {
      const double e = number_of(row.at("epochs_all")[i], "epochs");
      const bool hit = row.at("reached_all")[i].get<bool>();
      times[k].push_back({e, hit});
      epochs[k].push_back(std::max(e, 1.0));
      reached[k] += hit ? 1 : 0;
    }
  }
  const TestResult test = mann_whitney_misses_last(times[0], times[1]);
  const Interval ratio = median_ratio_interval(epochs[0], epochs[1], 1);
  EpochsComparison c;
  c.reached = std::to_string(reached[0]) + "/" + std::to_string(epochs[0].size()) + " vs " +
              std::to_string(reached[1]) + "/" + std::to_string(epochs[1].size());
  c.p = p_text(test.p_value);
  c.n = std::to_string(epochs[0].size()) + " + " + std::to_string(epochs[1].size());
  c.ratio = report_number(ratio.estimate) + " [" + report_number(ratio.lower) + ", " + report_number(ratio.upper) + "]";
  c.none_reached = reached[0] + reached[1] == 0;
  c.significant = test.p_value < 0.05;
  c.b_faster = test.statistic > static_cast<double>(epochs[0].size() * epochs[1].size()) / 2.0;
  return c;
}

// Scratch against pretrained on one target of one run of experiment 1, with the verdict on the paper's claim.
struct PretrainingTest {
  std::string target;
  EpochsComparison c;
  std::string verdict;  // "holds" | "does not hold (...)" | "cannot be decided at this n"
};

std::vector<PretrainingTest> pretraining_tests(const nlohmann::json& run) {
  std::vector<PretrainingTest> tests;
  const nlohmann::json& table = run.at("table");
  for (const auto& name : run.at("experiment").at("targets")) {
    const std::string target = name.get<std::string>();
    const nlohmann::json* scratch = table_row(table, "scratch", target);
    const nlohmann::json* pretrained = table_row(table, "pretrained", target);
    if (!scratch || !pretrained) continue;
    PretrainingTest t{target, compare_epochs(*scratch, *pretrained), ""};
    if (t.c.none_reached)
      t.verdict = "does not hold (no trial reached the threshold in either scenario)";
    else if (t.c.significant)
      t.verdict = t.c.b_faster ? "holds" : "does not hold (pretrained slower)";
    else
      t.verdict = "cannot be decided at this n";
    tests.push_back(t);
  }
  return tests;
}

// The statistics table behind the pre-training verdicts, per reading and target.
void pretraining_statistics(Report& r, const nlohmann::json& paper) {
  r.md << "### Statistics: does pre-training speed up each target?\n\n"
       << "Per reading and target, scratch against pretrained: a two-sided Mann-Whitney U test with every miss "
          "ranked after every trial that reached the threshold (misses tie among themselves; each is censored at "
          "the same epoch limit), normal approximation with tie and continuity correction, level 0.05. Effect: "
          "median epochs scratch / pretrained (> 1: pretrained faster; a miss counts with the whole limit) with a "
          "bootstrap 95 % percentile interval (10000 resamples of each scenario, seed 1).\n\n"
       << "| reading | target | reached (scratch vs pretrained) | p | n | median ratio [95 %] | verdict |\n"
       << "|---|---|---|---|---|---|---|\n";
  for (const auto& [reading, run] : reading_runs(paper))
    for (const PretrainingTest& t : pretraining_tests(*run))
      r.md << "| " << reading << " | " << t.target << " | " << t.c.reached << " | " << t.c.p << " | " << t.c.n << " | "
           << t.c.ratio << " | " << t.verdict << " |\n";
  r.md << "\n";
}

// The random-search run of experiment 1 (PaperFitBeside "random-search"), or null.
const nlohmann::json* random_search_fit(const nlohmann::json& paper) {
  for (const auto& b : paper.at("fit_beside"))
    if (b.at("label") == "random-search") return &b;
  return nullptr;
}

// Per scenario and function: the paper's optimiser against random search on the same seeds, reading and
// budget; returns "T1 (scratch): rbm-es faster, p = ..." lines for the verdict.
std::vector<std::string> random_search_table(Report& r, const nlohmann::json& paper) {
  std::vector<std::string> lines;
  const nlohmann::json* random = random_search_fit(paper);
  if (!random) return lines;
  const std::string optimizer = dump_value(paper.at("fit").at("experiment").at("learner").at("optimizer"));
  r.md << "### Random search beside " << optimizer << " (experiment 1)\n\n"
       << "The same seeds, reading and epoch limit; random search draws "
       << dump_value(random->at("experiment").at("learner").at("optimizer_parameters").value("batch", nlohmann::json()))
       << " candidates per epoch uniformly from the initial region (the evaluations of one RBM-ES generation), and "
          "keeps the best. Test and effect as in the statistics below (Mann-Whitney U, misses ranked last; ratio "
          "of median epochs random search / "
       << optimizer << ", > 1: " << optimizer << " faster).\n\n"
       << "| function | scenario | reached (" << optimizer
       << " vs random search) | p | n | median ratio [95 %] | "
          "verdict |\n|---|---|---|---|---|---|---|\n";
  for (const auto& row : paper.at("fit").at("table")) {
    const std::string scenario = row.at("scenario").get<std::string>();
    const std::string function = row.at("function").get<std::string>();
    const nlohmann::json* other = table_row(random->at("table"), scenario, function);
    if (!other) continue;
    const EpochsComparison c = compare_epochs(*other, row);
    const EpochsComparison shown = compare_epochs(row, *other);  // reached in the column's order
    const std::string verdict = c.none_reached   ? "neither reaches the threshold"
                                : !c.significant ? "no difference at this n"
                                : c.b_faster     ? optimizer + " faster"
                                                 : "random search faster";
    r.md << "| " << function << " | " << scenario << " | " << shown.reached << " | " << c.p << " | " << c.n << " | "
         << c.ratio << " | " << verdict << " |\n";
    lines.push_back(function + " " + scenario + ": " + verdict + " (p " + c.p + ")");
  }
  r.md << "\n";
  r.figure(random->at("folder").get<std::string>() + "/fig5_epochs.png",
           "Fig. 5 with random search: epochs to the threshold, scratch vs pretrained");
  return lines;
}

// Per style, the paper's optimiser against random search on the same seeds and episodes: median reward with
// its bootstrap interval, a two-sided Mann-Whitney U test on the rewards; returns the verdict's words.
std::string snake_random_search(Report& r, const nlohmann::json& paper) {
  if (!paper.contains("snake_random_search")) return "";
  const nlohmann::json& ours = paper.at("snake").at("summary").at("per_style");
  const nlohmann::json& random = paper.at("snake_random_search").at("summary").at("per_style");
  const std::string optimizer = dump_value(paper.at("snake").at("experiment").at("learner").at("optimizer"));
  const auto rewards = [](const nlohmann::json& style) {
    std::vector<double> values;
    for (const auto& v : style.at("reward").at("all")) values.push_back(number_of(v, "reward"));
    return values;
  };
  const auto with_interval = [](const std::vector<double>& values) {
    const Interval m = median_interval(values, 1);
    return report_number(m.estimate) + " [" + report_number(m.lower) + ", " + report_number(m.upper) + "]";
  };
  r.md << "### Random search beside " << optimizer << " (experiment 2)\n\n"
       << "The same seeds and episodes per style; random search draws 16 candidates per generation uniformly from "
          "the initial region. Reward: median over seeds [bootstrap 95 %]; test: two-sided Mann-Whitney U on the "
          "rewards, level 0.05.\n\n| style | "
       << optimizer << " | random search | p | n | verdict |\n|---|---|---|---|---|---|\n";
  std::vector<std::string> better, easy, undecided;
  for (const auto& name : paper.at("snake").at("summary").at("styles")) {
    const std::string style = name.get<std::string>();
    if (!random.contains(style)) continue;
    const std::vector<double> a = rewards(ours.at(style)), b = rewards(random.at(style));
    std::vector<CensoredTime> ta, tb;
    for (double v : a) ta.push_back({v, true});
    for (double v : b) tb.push_back({v, true});
    const TestResult test = mann_whitney_misses_last(ta, tb);
    const bool ours_higher = test.statistic > static_cast<double>(a.size() * b.size()) / 2.0;
    std::string verdict;
    if (test.p_value >= 0.05) {
      verdict =
          median(a) > median(b) ? "cannot be decided at this n" : "random search as good (task easy at this budget)";
      (median(a) > median(b) ? undecided : easy).push_back(style);
    } else if (ours_higher) {
      verdict = optimizer + " better";
      better.push_back(style);
    } else {
      verdict = "random search better (task easy at this budget)";
      easy.push_back(style);
    }
    r.md << "| " << style << " | " << with_interval(a) << " | " << with_interval(b) << " | " << p_text(test.p_value)
         << " | " << a.size() << " + " << b.size() << " | " << verdict << " |\n";
  }
  r.md << "\n";
  const nlohmann::json& folders = paper.at("snake_random_search").value("runs", nlohmann::json::array());
  const std::string folder = paper.at("snake_random_search").at("folder").get<std::string>();
  r.figure(folder + "/rewards.png", "random search: reward of each style, one point per seed");
  if (!folders.empty())
    r.figure(folders[0].get<std::string>() + "/fig8_trajectories.png",
             "Fig. 8 with random search: head trajectories of the three styles, first seed");
  r.md << "Per seed: `" << folder << "/summary.csv`, and each seed's files and figures in `" << folder
       << "/seed-N/`.\n\n";
  return optimizer + " learns beyond random search for " + join(better, "none") +
         "; random search does as well or better (the task is easy at this budget) for " + join(easy, "none") +
         "; higher median but not significant for " + join(undecided, "none");
}

// The verdicts on "pre-training speeds up every target", per reading, from pretraining_tests().
void pretraining_verdict(Report& r, const nlohmann::json& paper) {
  for (const auto& [reading, run] : reading_runs(paper)) {
    const std::vector<PretrainingTest> tests = pretraining_tests(*run);
    if (tests.empty()) {
      r.md << "- Pre-training (" << reading << "): not compared (this run lacks one of the two scenarios).\n";
      continue;
    }
    std::size_t holds = 0, undecided = 0;
    for (const auto& t : tests) {
      holds += t.verdict == "holds" ? 1 : 0;
      undecided += t.verdict == "cannot be decided at this n" ? 1 : 0;
    }
    // None holding is "does not hold" only when a target's own verdict says so; all undecided is said as such.
    r.md << "- Pre-training speeds up every target (the paper), reading " << reading << ": "
         << (holds == tests.size()       ? "**holds**"
             : undecided == tests.size() ? "**cannot be decided at this n**"
             : holds == 0                ? "**does not hold**"
                                         : "**partly**")
         << ". ";
    for (std::size_t i = 0; i < tests.size(); ++i) {
      const PretrainingTest& t = tests[i];
      r.md << (i ? "; " : "") << t.target << " " << t.verdict << ", p " << t.c.p << ", n = " << t.c.n;
    }
    r.md << ".\n";
  }
}

// The snake claims: turn directions, going straight, re-use of earlier sub-controllers.
void snake_verdict(Report& r, const nlohmann::json& ss) {
  const nlohmann::json& per_style = ss.at("per_style");
  auto median_of = [&](const char* style, const char* field) {
    return report_number(number_of(per_style[style][field]["median"], field));
  };
  r.md << "- Reward per style, median over " << ss.at("seeds").size()
       << " seeds with its bootstrap 95 % interval (10000 resamples, seed 1):";
  for (const auto& name : ss.at("styles")) {
    const std::string style = name.get<std::string>();
    std::vector<double> rewards;
    for (const auto& v : per_style[style]["reward"]["all"]) rewards.push_back(number_of(v, "reward"));
    const Interval m = median_interval(rewards, 1);
    r.md << (style == ss.at("styles")[0] ? " " : "; ") << style << " " << report_number(m.estimate) << " ["
         << report_number(m.lower) << ", " << report_number(m.upper) << "]";
  }
  r.md << ".\n";
  if (per_style.contains("left"))
    r.md << "- Turning left: s > 0 in " << ss.at("left_turns_with_s_positive") << " of " << ss.at("left_turns")
         << " runs, median heading " << median_of("left", "heading_degrees") << " deg.\n";
  if (per_style.contains("right"))
    r.md << "- Turning right: s < 0 in " << ss.at("right_turns_with_s_negative") << " of " << ss.at("right_turns")
         << " runs, median heading " << median_of("right", "heading_degrees") << " deg.\n";
  if (per_style.contains("straight"))
    r.md << "- Going straight: median d " << median_of("straight", "distance")
         << " m; the paper's reward for it counts distance in any direction (median s " << median_of("straight", "side")
         << " m, median heading " << median_of("straight", "heading_degrees") << " deg).\n";
  if (ss.at("styles").size() >= 3) {
    const std::string third = ss.at("styles")[2].get<std::string>();
    r.md << "- Re-use (Fig. 9: \"the third task adjusts parameters of the 3rd sub-controller, but also re-uses both "
            "the 1st and 2nd\"): the "
         << third << " row gives weight >= 0.05 to every earlier sub-controller in "
         << per_style[third]["reuses_every_earlier"] << " of " << per_style[third]["runs"] << " runs.\n";
  }
}

void does_it_reproduce(Report& r, const nlohmann::json& paper, const std::vector<std::string>& claim_lines,
                       const std::vector<std::string>& random_lines, const std::string& snake_random) {
  const nlohmann::json& ss = paper.at("snake").at("summary");
  r.md << "## Does it reproduce?\n\nComputed from the tables above (medians over "
       << dump_value(paper.at("settings").at("fit_trials")) << " fit trials and " << ss.at("seeds").size()
       << " snake seeds):\n\n";
  pretraining_verdict(r, paper);
  if (!random_lines.empty())
    r.md << "- Does the paper's optimiser learn experiment 1, or is the task easy at this budget? Against random "
            "search (same seeds, reading and budget): "
         << join(random_lines, "") << ".\n";
  if (!claim_lines.empty()) r.md << "- The gating table's reading (Fig. 6): " << join(claim_lines, "") << ".\n";
  snake_verdict(r, ss);
  if (!snake_random.empty())
    r.md << "- Does the paper's optimiser learn experiment 2, or is the task easy at this budget? " << snake_random
         << ".\n";
  if (!paper.at("reduced").empty())
    r.md << (paper.at("settings").at("full").get<bool>()
                 ? "- This run has the paper's sizes; where it differs from the paper is listed above.\n"
                 : "- This run is smaller than the paper's or differs from it (above): `compctl paper --full` runs "
                   "the paper's sizes.\n");
  if (!r.missing.empty())
    r.md << "- Figures missing (gnuplot not installed or failed; their .gp scripts are written next to the data): "
         << join(r.missing, "") << ".\n";
  r.md << "\n";
  pretraining_statistics(r, paper);
}

}  // namespace

std::string paper_report_markdown(const nlohmann::json& paper, const std::string& out) {
  Report r;
  r.out = out;
  how_it_was_made(r, paper);
  settings_and_seeds(r, paper);
  experiment1_table(r, paper.at("fit"));
  readings_side_by_side(r, paper);
  sensitivity_table(r, paper);
  const std::vector<std::string> random_lines = random_search_table(r, paper);
  std::vector<std::string> claim_lines;
  for (const auto& [reading, run] : reading_runs(paper)) {
    const std::vector<std::string> lines = gating_table(r, run->at("summary"), reading);
    claim_lines.insert(claim_lines.end(), lines.begin(), lines.end());
    r.figure(run->at("folder").get<std::string>() + "/fig6_gating.png",
             "Fig. 6, reading " + reading + ": gating weights after all training (mean over trials)");
  }
  experiment2_table(r, paper.at("snake"));
  const std::string snake_random = snake_random_search(r, paper);
  experiment2_figures(r, paper.at("snake"));
  does_it_reproduce(r, paper, claim_lines, random_lines, snake_random);
  return r.md.str();
}

void write_snake_rewards_figure(const std::string& dir, const nlohmann::json& summary) {
  std::ostringstream data, xtics;
  data << "# style_index seed reward (one line per run)\n";
  std::size_t i = 0;
  for (const auto& name : summary.at("styles")) {
    const std::string style = name.get<std::string>();
    const nlohmann::json& all = summary.at("per_style").at(style).at("reward").at("all");
    for (std::size_t k = 0; k < all.size(); ++k)
      data << i << ' ' << dump_value(summary.at("seeds")[k]) << ' ' << number_of(all[k], "reward") << '\n';
    xtics << (i ? ", " : "") << "'" << style << "' " << i;
    ++i;
  }
  write_output(dir, "rewards.dat", data.str());
  std::ostringstream script;
  script << "set title 'reward of each style, one point per seed'\nset xrange [-0.5:" << i << "-0.5]\nset xtics ("
         << xtics.str() << ")\nset ylabel 'reward R'\nset grid ytics\nunset key\n"
         << "plot 'rewards.dat' using 1:3 with points pt 7 ps 1.2 lc rgb '#1f77b4'\n";
  render_figure(dir, "rewards", script.str(), 700, 450);
}

}  // namespace compctl
