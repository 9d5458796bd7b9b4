#pragma once
/// compctl snake --play CONTROLLER.json: one style (--style), a schedule (--schedule) or a goal (--goto) replayed
/// from a saved controller: flags -> SnakePlaySpec -> play_snake() -> files.
#include <CLI/CLI.hpp>
#include <compctl/studies/snake.hpp>
#include <cstdio>
#include <string>

#include "checkpointing.hpp"
#include "flags.hpp"

namespace compctl::cli {

/// The flags of --play (--play, --style, --schedule, --blend, --goto and the goal rule's).
void add_snake_play_flags(CLI::App& command, Flags& flags);

/// Replays as settings ask, writes DIR/<style|schedule|goal>.json and .png. Throws ConfigError for a training
/// setting or a checkpoint flag.
void play_snake_command(const Settings& settings, const CheckpointFlags& checkpoint);

/// With --html FILE.html: the browser replay of the run(s).
template <class Result>
void write_snake_page_if_asked(const Settings& settings, const Result& result) {
  if (!settings.has("html")) return;
  const std::string path = settings.text("html", "");
  write_snake_page(path, settings.source("html"), result);
  std::printf("written %s\n", path.c_str());
}

/// --html FILE.html: its folder must take files before the work. Throws ConfigError naming --html otherwise.
void check_page_folder(const Settings& settings);

}  // namespace compctl::cli
