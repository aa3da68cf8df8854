// Subcommands of the `vorbench` program. Each cmd_*.cpp file registers its own subcommands with
// a static CommandRegistration, so modules add commands without touching main.cpp.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace vorbench::app {

// Adds one or more subcommands to `app`. A subcommand's callback may throw; main() reports the
// message and exits non-zero.
using CommandInstaller = std::function<void(CLI::App& app)>;

struct CommandRegistration {
  CommandRegistration(std::string order_key, CommandInstaller install);
};

// Called by main(): installs all registered commands in order of their keys.
void install_commands(CLI::App& app);

// Exit code a subcommand callback stores for main() to return (0 unless set).
int& exit_code();

// Number checks for options whose messages say what is expected in words (CLI11's own print the
// whole range of a double, 300 digits): "--trials: expects a number > 0, got 0".
CLI::Validator positive_number();
// TEXT as a whole number in [min, max]: digits only (no sign, no spaces), no overflow; the
// parsed value into *out when given.
bool parse_whole(const std::string& text, std::uint64_t min, std::uint64_t max, std::uint64_t* out);
CLI::Validator whole_number(const std::string& what, std::uint64_t min, std::uint64_t max);
CLI::Validator non_negative_number();

// The run commands' pieces (apps/cmd_run.cpp), for the commands that run scenarios too: SIGINT
// and SIGTERM end the runs of the process interrupted (experiment/run.h, stop_signal()); progress
// lines (trial n/N, ETA) on stderr, at most one per scenario per second.
void install_stop_handlers();
std::function<void(const std::string&, int, int, double)> run_progress();

// Other programs (apps/process.cpp). The path of this vorbench binary (/proc/self/exe).
std::string self_binary();
// The output (stdout and stderr) of a shell command, and its exit status (-1: it could not run or
// was killed).
std::string shell(const std::string& command, int* status);
// TEXT in single quotes for the shell.
std::string shell_quote(const std::string& text);

// Names a mistyped command or option before CLI11 parses (it would report "A subcommand is
// required" or miscount positionals instead): the word, the command it was given to, and the
// closest known word. Returns "" when every word is known.
std::string unknown_word_message(CLI::App& app, int argc, const char* const* argv);

}  // namespace vorbench::app
