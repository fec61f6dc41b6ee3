// docs/config.md is generated from the schema by RenderConfigReference().
// This test fails when the file differs from the rendered text; with
// DIFFCTL_UPDATE_DOCS=1 in the environment it rewrites the file instead.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "config/reference.h"
#include "config/schema.h"
#include "core/commands.h"

namespace diffctl {
namespace {

const std::string kDoc = std::string(DIFFCTL_SOURCE_DIR) + "/docs/config.md";

TEST(ConfigDoc, MatchesTheSchema) {
  const std::string rendered = RenderConfigReference();
  const char* update = std::getenv("DIFFCTL_UPDATE_DOCS");
  if (update != nullptr && std::string(update) == "1") {
    std::ofstream(kDoc, std::ios::binary) << rendered;
    SUCCEED() << "rewrote " << kDoc;
    return;
  }
  std::ifstream in(kDoc, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  EXPECT_TRUE(in.good() && text.str() == rendered)
      << kDoc << " is out of date with the schema (config/schema.cc). Regenerate it from the "
      << "repository root with:\n  DIFFCTL_UPDATE_DOCS=1 build/bin/diffctl_config_tests "
      << "--gtest_filter='ConfigDoc.*'\n(or the same with your build directory's binary).";
}

TEST(ConfigDoc, HasARowForEveryKey) {
  const std::string doc = RenderConfigReference();
  for (const KeySpec& key : Schema()) {
    const std::string name(key.path.substr(key.path.find('.') + 1));
    EXPECT_THAT(doc, testing::HasSubstr("| `" + name + "` |")) << key.path;
  }
  EXPECT_THAT(doc, testing::HasSubstr("### controller\n"));
  EXPECT_THAT(doc, testing::HasSubstr("| `kx` | `1` | 1/s | 0 < kx <= 100 | "));
  EXPECT_THAT(doc, testing::HasSubstr("| `damping` | `auto` | — | auto, or 0 < damping <= 10 | "));
  EXPECT_THAT(doc, testing::HasSubstr("| `command_timeout` | `0.5` | s | 0 <= command_timeout <= "
                                      "1000 | "));
  // The product's reference: no history of how it was built, no internal documents.
  EXPECT_THAT(doc, testing::Not(testing::HasSubstr("issue")));
  EXPECT_THAT(doc, testing::Not(testing::HasSubstr("DESIGN.md")));
  // The commands' table is the one the loader and the protocol read.
  for (const CommandFields& c : kCommandFields) {
    EXPECT_THAT(doc, testing::HasSubstr("| `" + std::string(c.name) + "` | ")) << c.name;
    for (const CommandField& f : c.fields()) {
      EXPECT_THAT(doc, testing::HasSubstr("`" + std::string(f.name) + "`")) << f.name;
    }
  }
  EXPECT_THAT(doc, testing::HasSubstr("| `set_point` | `x` [m]; `y` [m] | `h` [rad]; `tolerance` [m], "
                                      "0 < tolerance <= 1"));
  EXPECT_THAT(doc, testing::HasSubstr("at most 16 MiB"));
  EXPECT_THAT(doc, testing::HasSubstr("### server\n"));
  EXPECT_THAT(doc, testing::HasSubstr("### commands"));
  EXPECT_THAT(doc, testing::HasSubstr("### events"));
}

}  // namespace
}  // namespace diffctl
