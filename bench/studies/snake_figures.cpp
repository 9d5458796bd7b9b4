#include <compctl/studies/snake_figures.hpp>

#include <cstdio>
#include <sstream>

#include <compctl/studies/format.hpp>
#include <compctl/studies/gnuplot.hpp>
#include <compctl/studies/output.hpp>

namespace compctl {
namespace {

// One gnuplot data block: x_head y_head x_com y_com per control step, the start first.
void trajectory_block(std::ostringstream& data, const SnakeEpisodeResult& e) {
  for (std::size_t i = 0; i < e.head_trajectory.size(); ++i) {
    data << data_number(e.head_trajectory[i].x) << ' ' << data_number(e.head_trajectory[i].y);
    if (i < e.centre_of_mass_trajectory.size())
      data << ' ' << data_number(e.centre_of_mass_trajectory[i].x) << ' '
           << data_number(e.centre_of_mass_trajectory[i].y);
    data << '\n';
  }
}

const char* colour(std::size_t i) {
  static const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"};
  return colours[i % 6];
}

std::string axes_preamble() {
  // Equal scale on both axes: a snake's path must not look straighter or more curved than it is.
  return "set size ratio -1\nset grid\nset xlabel 'x (m), along the initial heading'\n"
         "set ylabel 'y (m), to the left'\nset key outside right top\n";
}

// Fig. 8: every style's head path; the centre of mass dotted; the common start and each end marked.
void trajectories(const std::string& out, const SnakeTrainingResult& result) {
  std::ostringstream data;
  data << "# one block per style (gnuplot index i): x_head y_head x_com y_com (m, the snake's initial frame)\n";
  for (std::size_t i = 0; i < result.styles.size(); ++i) {
    data << "# " << to_string(result.styles[i].style) << '\n';
    trajectory_block(data, result.styles[i].episode);
    data << "\n\n";
  }
  write_output(out, "fig8_trajectories.dat", data.str());
  std::ostringstream script;
  script << "set title 'head trajectories of the learnt styles (seed " << result.seed << "); dotted: centre of mass'\n"
         << axes_preamble() << "plot ";
  for (std::size_t i = 0; i < result.styles.size(); ++i) {
    const SnakeStyleResult& s = result.styles[i];
    script << (i ? ", " : "") << "'fig8_trajectories.dat' index " << i << " using 1:2 with lines lw 2 lc rgb '"
           << colour(i) << "' title '" << to_string(s.style) << " (reward " << short_number(s.episode.reward)
           << ")', '' index " << i << " using 3:4 with lines dt 3 lw 1 lc rgb '" << colour(i) << "' notitle, '' index "
           << i << " every ::" << s.episode.head_trajectory.size() - 1 << " using 1:2 with points pt 6 ps 1.5 lc rgb '"
           << colour(i) << "' notitle";
  }
  script << ", 'fig8_trajectories.dat' index 0 every ::0::0 using 1:2 with points pt 7 ps 1.8 lc rgb 'black' "
            "title 'start (head)'\n";
  render_figure(out, "fig8_trajectories", script.str(), 900, 700);
}

// Fig. 9: one group of bars per task (gating row), one bar per sub-controller; zero after the row's own.
void gating(const std::string& out, const SnakeTrainingResult& result) {
  const Eigen::MatrixXd table = result.controller.gating_table();
  std::ostringstream data;
  data << "# task (gating row), then the gating weight w_ks of each sub-controller s (0 for s > k, eq. 3)\n";
  for (Eigen::Index r = 0; r < table.rows(); ++r) {
    data << result.controller.task_name(static_cast<std::size_t>(r));
    for (Eigen::Index c = 0; c < table.cols(); ++c) data << ' ' << data_number(table(r, c));
    data << '\n';
  }
  write_output(out, "fig9_gating.dat", data.str());
  std::ostringstream script;
  script << "set title 'gating weights: the decomposition of each task (seed " << result.seed << ")'\n"
         << "set style data histogram\nset style histogram cluster gap 1\nset style fill solid 0.8 border -1\n"
            "set yrange [0:1.05]\nset ylabel 'weight w_{ks}'\nset xlabel 'task (gating row)'\nset grid ytics\n"
            "set key outside right title 'sub-controller'\nplot ";
  for (Eigen::Index c = 0; c < table.cols(); ++c)
    script << (c ? ", " : "") << "'fig9_gating.dat' using " << c + 2 << (c ? "" : ":xtic(1)") << " title '" << c + 1
           << " (" << result.controller.task_name(static_cast<std::size_t>(c)) << ")' lc rgb '"
           << colour(static_cast<std::size_t>(c)) << "'";
  script << '\n';
  render_figure(out, "fig9_gating", script.str(), 800, 500);
}

// Best reward so far against episodes, per style.
void learning_curves(const std::string& out, const SnakeTrainingResult& result) {
  std::ostringstream data;
  data << "# one block per style: episodes best_reward_so_far generation_best_reward\n";
  bool any = false;
  for (const auto& s : result.styles) {
    data << "# " << to_string(s.style) << '\n';
    for (const auto& r : s.training.history) {
      data << r.evaluations << ' ' << data_number(-r.best_fitness) << ' ' << data_number(-r.generation_best) << '\n';
      any = true;
    }
    data << "\n\n";
  }
  if (!any) return;
  write_output(out, "learning_curves.dat", data.str());
  std::ostringstream script;
  script << "set title 'learning: best reward so far (seed " << result.seed << ")'\nset grid\n"
         << "set xlabel 'episodes'\nset ylabel 'reward'\nset key bottom right\nplot ";
  for (std::size_t i = 0; i < result.styles.size(); ++i)
    script << (i ? ", " : "") << "'learning_curves.dat' index " << i << " using 1:2 with steps lw 2 lc rgb '"
           << colour(i) << "' title '" << to_string(result.styles[i].style) << "', '' index " << i
           << " using 1:3 with points pt 1 ps 0.5 lc rgb '" << colour(i) << "' notitle";
  script << '\n';
  render_figure(out, "learning_curves", script.str());
}

}  // namespace

void write_snake_figures(const std::string& out, const SnakeTrainingResult& result) {
  if (result.styles.empty()) return;
  trajectories(out, result);
  gating(out, result);
  learning_curves(out, result);
}

void write_play_figure(const std::string& out, const std::string& title, const SnakeEpisodeResult& episode) {
  std::ostringstream data;
  data << "# x_head y_head x_com y_com (m, the snake's initial frame), one line per control step\n";
  trajectory_block(data, episode);
  write_output(out, "play.dat", data.str());
  std::ostringstream script;
  script << "set title '" << title << "'\n"
         << axes_preamble()
         << "plot 'play.dat' using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'head', '' using 3:4 with lines dt 3 "
            "lc rgb '#1f77b4' title 'centre of mass', '' every ::0::0 using 1:2 with points pt 7 ps 1.8 lc rgb "
            "'black' title 'start (head)'\n";
  render_figure(out, "play", script.str(), 800, 650);
}

void write_steered_figure(const std::string& out, const std::string& stem, const std::string& title,
                          const SnakeSteeredRun& run) {
  std::ostringstream data;
  data << "# block 0: x_head y_head x_com y_com (m, the snake's initial frame), one line per control step\n";
  for (const SnakeSteeringRecord& r : run.records)
    data << data_number(r.head.x) << ' ' << data_number(r.head.y) << ' ' << data_number(r.centre_of_mass.x) << ' '
         << data_number(r.centre_of_mass.y) << '\n';
  data << "\n\n# block 1: switches: x_head y_head time new_style (the head where the new style begins)\n";
  for (const SnakeSwitch& s : run.switches) {
    const SnakeSteeringRecord& r = run.records[static_cast<std::size_t>(s.step - 1)];
    data << data_number(r.head.x) << ' ' << data_number(r.head.y) << ' ' << data_number(s.time) << ' '
         << to_string(s.to) << '\n';
  }
  write_output(out, stem + ".dat", data.str());
  std::ostringstream script;
  script << "set title '" << title << "'\n" << axes_preamble();
  if (run.goal)
    script << "set object 1 circle at " << data_number(run.goal->position.x) << ',' << data_number(run.goal->position.y)
           << " size " << data_number(run.goal->radius) << " fc rgb '#2ca02c' fs transparent solid 0.3 border lc rgb "
           << "'#2ca02c'\n";
  script << "plot '" << stem << ".dat' index 0 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'head', '' index 0 "
         << "using 3:4 with lines dt 3 lc rgb '#1f77b4' title 'centre of mass'";
  if (!run.switches.empty())  // an empty block would make gnuplot fail
    script << ", '' index 1 using 1:2 with points pt 7 ps 1.4 lc rgb '#ff7f0e' title 'switch', '' index 1 using "
           << "1:2:(sprintf('%s %.2fs', stringcolumn(4), $3)) with labels offset 1,0.8 font ',9' notitle";
  script << ", '' index 0 every ::0::0 using 1:2 with points pt 7 ps 1.8 lc rgb 'black' title 'start (head)', '' "
         << "index 0 every ::" << run.records.size() - 1 << "::" << run.records.size() - 1
         << " using 1:2 with points pt 6 ps 1.8 lc rgb 'black' title 'end (head)'";
  if (run.goal)
    script << ", '+' every ::0::0 using (" << data_number(run.goal->position.x) << "):("
           << data_number(run.goal->position.y) << ") with points pt 3 ps 2 lc rgb '#2ca02c' title 'goal'";
  script << '\n';
  render_figure(out, stem, script.str(), 900, 700);
}

}  // namespace compctl
