#include "gnuplot.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "output.hpp"

namespace compctl {

bool gnuplot_available() {
  static const bool available = std::system("command -v gnuplot > /dev/null 2>&1") == 0;
  return available;
}

namespace {

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace

bool render_figure(const std::string& dir, const std::string& stem, const std::string& script, int width, int height) {
  const std::string preamble = "set terminal pngcairo size " + std::to_string(width) + "," + std::to_string(height) +
                               " enhanced font 'Sans,10'\nset output '" + stem + ".png'\n";
  write_output(dir, stem + ".gp", preamble + script);
  if (!gnuplot_available()) {
    static bool told = false;
    if (!told)
      std::fprintf(stderr, "compctl: notice: gnuplot not found, figures skipped (their .gp scripts are written)\n");
    told = true;
    return false;
  }
  const std::string command =
      "cd " + shell_quote(dir) + " && gnuplot " + shell_quote(stem + ".gp") + " 2> " + shell_quote(stem + ".gp.log");
  if (std::system(command.c_str()) != 0) {
    std::fprintf(stderr, "compctl: warning: gnuplot failed on %s/%s.gp (see %s.gp.log)\n", dir.c_str(), stem.c_str(),
                 stem.c_str());
    return false;
  }
  std::filesystem::remove(std::filesystem::path(dir) / (stem + ".gp.log"));
  return true;
}

}  // namespace compctl
