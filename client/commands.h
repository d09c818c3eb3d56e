#pragma once
// Subcommands register themselves: each client/cmd_*.cpp defines a static CommandRegistration
// whose function adds its subcommand(s) to the CLI11 app. main.cpp owns nothing else.
//
// Conventions: a subcommand's callback throws smokevis::InputError (or UsageError) on bad input;
// main prints "smokevis: <message>" and exits with code 2. Other exceptions exit with code 1.
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace smokevis::client {

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

using Registrar = std::function<void(CLI::App& app)>;

struct CommandRegistration {
  CommandRegistration(int order, Registrar r);
};

std::vector<std::pair<int, Registrar>>& commandRegistry();

}  // namespace smokevis::client
