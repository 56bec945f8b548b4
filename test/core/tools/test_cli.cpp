// fiv::cli::Parser: exit statuses and messages of the one command-line parser of every tool.
#include "tools/common/cli.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace {

namespace po = fiv::cli::po;

struct Opts {
  std::string output;
  double fps = 0.0;
  int frames = 0;
  bool truncate = false;
  std::vector<std::string> scenes;
};

// A parser like fiv_make_bag's: --output required, a double, an int, a switch.
fiv::cli::Parser makeParser(Opts* o) {
  fiv::cli::Parser cli("fiv_test_tool", "usage: fiv_test_tool --output out.bag [--fps F]");
  cli.add()("output", po::value(&o->output)->required(), "bag to write")(
      "fps", po::value(&o->fps)->default_value(0.0), "frame rate")("frames", po::value(&o->frames), "frame count")(
      "truncate", po::bool_switch(&o->truncate), "cut to the shortest");
  return cli;
}

int run(fiv::cli::Parser& cli, std::vector<const char*> args, std::string* err = nullptr, std::string* out = nullptr) {
  args.insert(args.begin(), "fiv_test_tool");
  testing::internal::CaptureStderr();
  testing::internal::CaptureStdout();
  const int rc = cli.parse(static_cast<int>(args.size()), args.data());
  const std::string e = testing::internal::GetCapturedStderr(), o = testing::internal::GetCapturedStdout();
  if (err) *err = e;
  if (out) *out = o;
  return rc;
}

TEST(Cli, ParsesLongOptionsBothForms) {
  Opts o;
  auto cli = makeParser(&o);
  EXPECT_EQ(run(cli, {"--output", "a.bag", "--fps=12.5", "--frames", "-3", "--truncate"}), -1);
  EXPECT_EQ(o.output, "a.bag");
  EXPECT_DOUBLE_EQ(o.fps, 12.5);
  EXPECT_EQ(o.frames, -3);  // a negative number is a value, not a short option
  EXPECT_TRUE(o.truncate);
  EXPECT_TRUE(cli.given("fps"));
  EXPECT_FALSE(cli.given("help"));
}

TEST(Cli, DefaultsAreNotGiven) {
  Opts o;
  auto cli = makeParser(&o);
  EXPECT_EQ(run(cli, {"--output", "a.bag"}), -1);
  EXPECT_DOUBLE_EQ(o.fps, 0.0);
  EXPECT_FALSE(cli.given("fps"));
  EXPECT_FALSE(o.truncate);
}

TEST(Cli, HelpExitsZeroAndListsOptions) {
  Opts o;
  auto cli = makeParser(&o);
  std::string out;
  EXPECT_EQ(run(cli, {"--help"}, nullptr, &out), 0);  // before the required check
  EXPECT_NE(out.find("usage: fiv_test_tool"), std::string::npos);
  EXPECT_NE(out.find("--output"), std::string::npos);
  EXPECT_NE(out.find("--parse-only"), std::string::npos);
  EXPECT_EQ(run(cli, {"-h"}, nullptr, &out), 0);
}

TEST(Cli, UnknownFlagExitsTwoNamingIt) {
  Opts o;
  auto cli = makeParser(&o);
  std::string err;
  EXPECT_EQ(run(cli, {"--output", "a.bag", "--camera_heigth", "1.2"}, &err), 2);
  EXPECT_NE(err.find("--camera_heigth"), std::string::npos) << err;
  EXPECT_NE(err.find("fiv_test_tool:"), std::string::npos) << err;
}

TEST(Cli, PrefixIsNotGuessed) {
  Opts o;
  auto cli = makeParser(&o);
  std::string err;
  EXPECT_EQ(run(cli, {"--out", "a.bag"}, &err), 2);  // the README's old typo
  EXPECT_NE(err.find("--out"), std::string::npos) << err;
}

TEST(Cli, MissingRequiredAndBadValueExitTwo) {
  Opts o;
  auto cli = makeParser(&o);
  std::string err;
  EXPECT_EQ(run(cli, {"--fps", "10"}, &err), 2);
  EXPECT_NE(err.find("--output"), std::string::npos) << err;
  EXPECT_EQ(run(cli, {"--output", "a.bag", "--fps", "fast"}, &err), 2);
  EXPECT_NE(err.find("fast"), std::string::npos) << err;
  EXPECT_EQ(run(cli, {"--output"}, &err), 2);  // value missing
}

TEST(Cli, BareWordWithoutPositionalExitsTwoNamingIt) {
  Opts o;
  auto cli = makeParser(&o);
  std::string err;
  EXPECT_EQ(run(cli, {"--output", "a.bag", "stray"}, &err), 2);
  EXPECT_NE(err.find("'stray'"), std::string::npos) << err;
}

TEST(Cli, PositionalsAndKeyValue) {
  Opts o;
  fiv::cli::Parser cli("fiv_test_tool", "usage: fiv_test_tool <scene>... [key=value ...]");
  cli.add()("scene", po::value(&o.scenes), "scene folder")("frames", po::value(&o.frames), "frames");
  cli.positional("scene");
  std::string err;
  EXPECT_EQ(run(cli, {"teddy", "frames=4"}), -1);  // key=value not enabled: a bare word like any other
  EXPECT_EQ(o.scenes.back(), "frames=4");
  EXPECT_EQ(o.frames, 0);
  cli.allowKeyValue();
  o.scenes.clear();
  EXPECT_EQ(run(cli, {"teddy", "frames=4", "venus"}), -1);
  EXPECT_EQ(o.frames, 4);
  ASSERT_EQ(o.scenes.size(), 2u);
  EXPECT_EQ(o.scenes[1], "venus");
  EXPECT_EQ(run(cli, {"teddy", "framez=4"}, &err), 2);
  EXPECT_NE(err.find("framez"), std::string::npos) << err;
}

TEST(Cli, LimitedPositionalNamesTheExtraWord) {
  std::string mode;
  fiv::cli::Parser cli("fiv_test_tool", "usage: fiv_test_tool synthetic|video");
  cli.add()("mode", po::value(&mode), "mode");
  cli.positional("mode", 1);
  std::string err;
  EXPECT_EQ(run(cli, {"video"}), -1);
  EXPECT_EQ(mode, "video");
  EXPECT_EQ(run(cli, {"video", "extra"}, &err), 2);
  EXPECT_NE(err.find("'extra'"), std::string::npos) << err;
}

TEST(Cli, ParseOnlyChecksWithoutRunning) {
  Opts o;
  auto cli = makeParser(&o);
  EXPECT_EQ(run(cli, {"--output", "a.bag", "--parse-only"}), 0);
  std::string err;
  EXPECT_EQ(run(cli, {"--parse-only", "--bogus"}, &err), 2);
  EXPECT_EQ(run(cli, {"--parse-only"}, &err), 2);  // still needs --output
}

TEST(Cli, UsageErrorFormat) {
  Opts o;
  auto cli = makeParser(&o);
  testing::internal::CaptureStderr();
  EXPECT_EQ(cli.usageError("--left and --root conflict"), 2);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err, "fiv_test_tool: --left and --root conflict (see fiv_test_tool --help)\n");
}

}  // namespace
