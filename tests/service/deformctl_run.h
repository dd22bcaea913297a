// Runs one deformctl command line in-process, as deformctl_main does, capturing what it prints:
// the CLI tests check the text, JSON and exit code a user would see.
#pragma once

#include <CLI/CLI.hpp>
#include <exception>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace deformd::service {

struct CommandRun {
  int exit_code = -1;
  std::string out, err, error;  // stdout, stderr, and the message main would print.
};

// `add` adds the verbs under test to the app (e.g. AddSolveCommand); `words` is the command line
// without the program name.
inline CommandRun RunDeformctl(const std::function<void(CLI::App&, int&)>& add,
                               std::vector<std::string> words) {
  CLI::App app{"deformctl"};
  app.require_subcommand(1);
  CommandRun run;
  add(app, run.exit_code);
  words.insert(words.begin(), "deformctl");
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  std::ostringstream out, err;
  std::streambuf* old_out = std::cout.rdbuf(out.rdbuf());
  std::streambuf* old_err = std::cerr.rdbuf(err.rdbuf());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    run.error = e.what();
    run.exit_code = e.get_exit_code();
  } catch (const std::exception& e) {
    run.error = e.what();
    run.exit_code = 1;
  }
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  run.out = out.str();
  run.err = err.str();
  return run;
}

}  // namespace deformd::service
