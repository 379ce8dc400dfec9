#pragma once
/// \file The subcommands of the `cascade` command; each registers its options and its action.

#include <CLI/CLI.hpp>

#include <functional>

namespace cascade::app {

/// An action to run after parsing; returns the process exit code.
using Action = std::function<int()>;

/// `cascade neighbors POINTS.csv ...`
void add_neighbors_command(CLI::App& app, Action& action);

/// `cascade run [SCENE.toml] ...`
void add_run_command(CLI::App& app, Action& action);

/// `cascade bench grid ...`, `cascade bench dem ...`
void add_bench_command(CLI::App& app, Action& action);

/// `cascade render OUTDIR ...`
void add_render_command(CLI::App& app, Action& action);

}  // namespace cascade::app
