// `headtrack config defaults|show`: the tracker config (`track --config FILE`) as a file to edit: every
// field with its default, range and meaning (stages/track/tracker.hpp, tracker_config_fields()).
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <string>

#include "cli.hpp"
#include "io/atomic_file.hpp"
#include "io/frame_source.hpp"
#include "track/tracker.hpp"

namespace headtrack::app {
namespace {

namespace fs = std::filesystem;

struct DefaultsArgs {
  std::string out;
  bool force = false;
};

void run_defaults(const DefaultsArgs& a) {
  const std::string text = track::tracker_config_yaml(track::TrackerConfig{});
  if (a.out.empty()) {
    fmt::print("{}", text);
    return;
  }
  std::error_code ec;
  if (fs::exists(a.out, ec) && !a.force)
    throw Error(fmt::format("--out {} already exists (use --force to replace it)", a.out));
  try {
    io::write_file_atomically(a.out, text);
  } catch (const std::runtime_error& e) {
    throw Error(std::string("--out: ") + e.what());
  }
  fmt::print("wrote {}: the tracker's defaults; edit it and pass it as track --config {}\n", a.out, a.out);
}

void add_config_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("config",
                                 "The tracker config of track --config: its defaults as a file to edit, "
                                 "or what a config file sets");
  cmd->require_subcommand(1);

  auto d = std::make_shared<DefaultsArgs>();
  auto* defaults = cmd->add_subcommand(
      "defaults",
      "Print the tracker's config with its defaults, each field with its meaning and range (YAML)");
  defaults->add_option("--out", d->out, "Write it to this file instead of printing it");
  defaults->add_flag("--force", d->force, "Replace --out if it exists");
  defaults->callback([d] { run_defaults(*d); });

  auto file = std::make_shared<std::string>();
  auto* show = cmd->add_subcommand(
      "show", "Check a config file and print the config it gives (its fields, the defaults for the rest)");
  show->add_option("FILE", *file, "The config file (YAML; OpenCV's %YAML:1.0 line is optional)")->required();
  show->callback([file] {
    try {
      fmt::print("{}", track::tracker_config_yaml(track::load_tracker_config(*file)));
    } catch (const io::InputError& e) {
      throw Error(e.what());
    }
  });
}

const CommandRegistration kConfigRegistration{72, add_config_command};

}  // namespace
}  // namespace headtrack::app
