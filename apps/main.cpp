// The vorbench command line: composes the engine, the backends, vision and results tools.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <map>

#include "apps/command.h"
#include "common/closest_word.h"
#include "engine/huge_pages.h"

namespace vorbench::app {
namespace {
std::multimap<std::string, CommandInstaller>& registry() {
  static std::multimap<std::string, CommandInstaller> installers;
  return installers;
}
}  // namespace

CommandRegistration::CommandRegistration(std::string order_key, CommandInstaller install) {
  registry().emplace(std::move(order_key), std::move(install));
}

void install_commands(CLI::App& app) {
  for (auto& [key, install] : registry()) install(app);
}

int& exit_code() {
  static int code = 0;
  return code;
}

namespace {
CLI::Validator number_check(const char* name, bool zero_allowed) {
  return CLI::Validator(
      [zero_allowed](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(text.c_str(), &end);
        const bool number = !text.empty() && *end == '\0' && errno == 0 && std::isfinite(v);
        if (number && (zero_allowed ? v >= 0 : v > 0)) return "";
        return std::string("expects a number ") + (zero_allowed ? ">= 0" : "> 0") + ", got '" +
               text + "'";
      },
      name);
}

std::vector<std::string> long_option_names(const CLI::App& command) {
  std::vector<std::string> names{"--help"};
  for (const CLI::Option* o : command.get_options())
    for (const auto& n : o->get_lnames()) names.push_back("--" + n);
  return names;
}
}  // namespace

// TEXT as a whole number in [min, max]: digits only (no sign, no spaces), no overflow.
bool parse_whole(const std::string& text, std::uint64_t min, std::uint64_t max,
                 std::uint64_t* out) {
  if (text.empty() || text.size() > 20 ||
      !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return false;
  errno = 0;
  const unsigned long long v = std::strtoull(text.c_str(), nullptr, 10);
  if (errno == ERANGE || v < min || v > max) return false;
  if (out) *out = v;
  return true;
}

CLI::Validator whole_number(const std::string& what, std::uint64_t min, std::uint64_t max) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        if (parse_whole(text, min, max, nullptr)) return "";
        std::string shown = text.substr(0, 40) + (text.size() > 40 ? "..." : "");
        return "expects " + what + ", got '" + shown + "'";
      },
      "", "");
}

CLI::Validator positive_number() { return number_check("NUMBER > 0", false); }
CLI::Validator non_negative_number() { return number_check("NUMBER >= 0", true); }

std::string unknown_word_message(CLI::App& app, int argc, const char* const* argv) {
  CLI::App* command = &app;
  std::string path = "vorbench";
  bool seen_subcommand = false;
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "--") break;
    if (word.rfind("--", 0) == 0) {
      const std::string name = word.substr(0, word.find('='));
      const auto known = long_option_names(*command);
      if (std::find(known.begin(), known.end(), name) != known.end()) continue;
      const std::string near = closest_word(name, known);
      return "unknown option '" + name + "' for `" + path +
             "`. Fix: " + (near.empty() ? "" : "did you mean '" + near + "'? ") + "See `" + path +
             " --help`";
    }
    if (word.rfind('-', 0) == 0) continue;  // a short option or a negative number
    std::vector<std::string> names;
    for (const CLI::App* sub : command->get_subcommands({})) names.push_back(sub->get_name());
    if (std::find(names.begin(), names.end(), word) != names.end()) {
      command = command->get_subcommand(word);
      path += " " + word;
      seen_subcommand = true;
      continue;
    }
    // Where a command group (the program, `sim`, `model`) expects a command, the word must be one;
    // elsewhere words are option values or positionals, which CLI11 checks itself.
    const bool expects_command =
        !names.empty() &&
        command->get_options([](const CLI::Option* o) { return o->get_positional(); }).empty();
    if (expects_command) {
      const std::string near = closest_word(word, names);
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      return "unknown command '" + word + "'" + (seen_subcommand ? " for `" + path + "`" : "") +
             ". Fix: " + (near.empty() ? "" : "did you mean '" + near + "'? ") +
             "The commands: " + list;
    }
  }
  return "";
}
}  // namespace vorbench::app

int main(int argc, char** argv) {
  // The network's arrays on huge pages (engine/huge_pages.h): 1.02-1.08x at network.scale 8.
  vorbench::advise_heap_huge_pages(std::size_t{64} << 20);
  CLI::App app{
      "vorbench: a spiking cerebellar model learning the vestibulo-ocular reflex on an iCub head\n"
      "(kinematic, MuJoCo or real robot over YARP)."};
  app.require_subcommand(1);
  vorbench::app::install_commands(app);
  if (const std::string message = vorbench::app::unknown_word_message(app, argc, argv);
      !message.empty()) {
    std::cerr << "vorbench: error: " << message << "\n";
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "vorbench: error: " << e.what() << "\n";
    return 1;
  }
  return vorbench::app::exit_code();
}
