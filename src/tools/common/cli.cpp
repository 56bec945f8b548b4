#include "tools/common/cli.h"

#include <cctype>
#include <iostream>
#include <limits>
#include <sstream>
#include <vector>

namespace fiv {
namespace cli {

namespace {

// The hidden option that collects bare words no declared positional takes (to name them).
const char* kBareWords = "fiv-bare-words";

bool isKeyValue(const std::string& a) {
  const size_t eq = a.find('=');
  if (eq == std::string::npos || eq == 0 || !(std::isalpha(static_cast<unsigned char>(a[0])) || a[0] == '_'))
    return false;
  for (size_t i = 0; i < eq; ++i)
    if (!(std::isalnum(static_cast<unsigned char>(a[i])) || a[i] == '_' || a[i] == '-')) return false;
  return true;
}

}  // namespace

Parser::Parser(std::string program, std::string synopsis)
    : program_(std::move(program)), synopsis_(std::move(synopsis)), options_("options") {
  options_.add_options()("help,h", "print this help and exit")(
      "parse-only", "check the command line and exit 0 without running");
}

void Parser::positional(const std::string& name, int max_count) {
  positional_.add(name.c_str(), max_count);
  has_positional_ = true;
}

std::string Parser::help() const {
  std::ostringstream s;
  s << synopsis_;
  if (!synopsis_.empty() && synopsis_.back() != '\n') s << '\n';
  s << options_;
  return s.str();
}

int Parser::usageError(const std::string& message) const {
  std::cerr << program_ << ": " << message << " (see " << program_ << " --help)\n";
  return kUsageError;
}

int Parser::parse(int argc, const char* const argv[]) {
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "-h") a = "--help";
    else if (key_value_ && isKeyValue(a)) a = "--" + a;
    args.push_back(a);
  }
  // Bare words beyond the declared positionals land in a hidden option, so that the error names them.
  po::options_description all = options_;
  all.add_options()(kBareWords, po::value<std::vector<std::string>>());
  po::positional_options_description pos = positional_;
  if (!has_positional_ || pos.max_total_count() != std::numeric_limits<unsigned>::max()) pos.add(kBareWords, -1);
  // Long options only ("-1" is a value, not a short option) and no prefix guessing.
  const int style = po::command_line_style::allow_long | po::command_line_style::long_allow_adjacent |
                    po::command_line_style::long_allow_next;
  vm_.clear();
  try {
    po::store(po::command_line_parser(args).options(all).positional(pos).style(style).run(), vm_);
    if (vm_.count("help")) {
      std::cout << help();
      return 0;
    }
    if (vm_.count(kBareWords)) {
      const auto& words = vm_[kBareWords].as<std::vector<std::string>>();
      return usageError("unexpected argument '" + words.front() + "'");
    }
    po::notify(vm_);
  } catch (const po::error& e) {
    return usageError(e.what());
  }
  if (vm_.count("parse-only")) {
    std::cout << program_ << ": command line parses\n";
    return 0;
  }
  return -1;
}

}  // namespace cli
}  // namespace fiv
