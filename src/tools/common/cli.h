// One command-line parser for every fluid_in_video tool (Boost.Program_options):
//   fiv::cli::Parser cli("fiv_make_bag", "usage: fiv_make_bag --left L --right R --output out.bag ...");
//   cli.add()("left", po::value(&o.left)->required(), "left video or image folder")
//            ("fps", po::value(&o.fps)->default_value(0.0), "stamps' frame rate");
//   if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
// Every tool gets --help (usage and options on stdout, exit 0) and --parse-only (check the command
// line, exit 0 without running: the README/docs command-line test); an unknown flag, a missing
// required option or a value that does not convert gives exit status 2 with a message naming it.
// Prefixes are never guessed (--out is not --output). ROS nodes call it after ros::init, which has
// removed the name:=value remappings.
#pragma once

#include <boost/program_options.hpp>

#include <string>

namespace fiv {
namespace cli {

namespace po = boost::program_options;

// Exit status of a usage error.
constexpr int kUsageError = 2;

class Parser {
 public:
  // `program`: the name in messages; `synopsis`: printed above the option list by --help.
  Parser(std::string program, std::string synopsis);

  // Declares options (po::options_description::add_options()).
  po::options_description_easy_init add() { return options_.add_options(); }
  // Bare words (not starting with "--") go to the option `name`, at most `max_count` of them
  // (-1: any number). Without a positional option a bare word is a usage error.
  void positional(const std::string& name, int max_count = -1);
  // Also accepts `key=value` words as `--key=value` (tools whose documented form that is).
  void allowKeyValue() { key_value_ = true; }

  // Returns -1 when the tool should go on; otherwise the exit status to return at once: 0 after
  // --help or --parse-only, kUsageError after a usage error (message on stderr).
  int parse(int argc, const char* const argv[]);
  int parse(int argc, char** argv) { return parse(argc, const_cast<const char* const*>(argv)); }

  // True when the option was given on the command line (not just defaulted).
  bool given(const std::string& name) const { return vm_.count(name) && !vm_[name].defaulted(); }
  const po::variables_map& values() const { return vm_; }

  // For errors the tool finds after parse() (options that conflict, a value out of range):
  // "<program>: <message> (see --help)" on stderr; returns kUsageError.
  int usageError(const std::string& message) const;
  // Synopsis and option list, as --help prints them.
  std::string help() const;
  const std::string& program() const { return program_; }

 private:
  std::string program_, synopsis_;
  po::options_description options_;
  po::positional_options_description positional_;
  bool has_positional_ = false;
  bool key_value_ = false;
  po::variables_map vm_;
};

}  // namespace cli
}  // namespace fiv
