#pragma once
// The configuration file of `wardfleet serve --config FILE` (docs/cli.md, "The configuration
// file"): every serve option as a key of one YAML mapping, read strictly (an unknown key is an
// error naming the closest key; every message is "FILE:LINE: what"). A flag given on the command
// line overrides the file, and the file overrides the built-in defaults. Internal to cli/.

#include <CLI/CLI.hpp>
#include <string>

#include "fleet_commands.hpp"

namespace wardfleet::cli {

/// The options `path` sets, over the built-in defaults. Relative paths in it (facility, store,
/// stats) are taken from the file's folder. Throws std::invalid_argument "FILE:LINE: what" for a
/// malformed file, an unknown key or a bad value, "FILE: cannot open ..." when it cannot be read.
ServeOptions LoadServeConfig(const std::string& path);

/// `options` with every setting whose flag was given on `serve` (CLI::App::count) taken from
/// `flags` instead: the command line over the file.
ServeOptions OverrideWithFlags(ServeOptions options, const ServeOptions& flags,
                               const CLI::App& serve);

}  // namespace wardfleet::cli
