#pragma once
/// Figures through gnuplot (Debian's gnuplot-nox): each figure is a gnuplot script written next to its
/// data in the results folder, so a reader can re-run or restyle it, then rendered to PNG when gnuplot
/// is installed. Without gnuplot the run still succeeds and says so once.
#include <string>

namespace compctl {

/// True when `gnuplot` is on the PATH.
bool gnuplot_available();

/// Writes dir/<stem>.gp (the script body is appended to a PNG terminal preamble that sets the output
/// to dir/<stem>.png) and runs gnuplot on it from dir, so data files are named relative to dir.
/// Returns true when the PNG was made; prints a one-line notice to stderr (once per process) when
/// gnuplot is missing, and a warning when it fails.
bool render_figure(const std::string& dir, const std::string& stem, const std::string& script, int width = 900,
                   int height = 600);

}  // namespace compctl
