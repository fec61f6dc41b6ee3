// docs/config.md is generated from the schema by RenderConfigReference().
// This test only compares: it fails when the file differs from the rendered
// text, and `./dev docs` (tools/render_config_doc.cc) rewrites the file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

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
  std::ifstream in(kDoc, std::ios::binary);
  ASSERT_TRUE(in.good()) << "cannot read " << kDoc;
  std::ostringstream text;
  text << in.rdbuf();
  EXPECT_TRUE(text.str() == rendered)
      << kDoc << " is out of date with the schema (config/schema.cc). Regenerate it from the "
      << "repository root with:\n  ./dev docs\nor, in a configured build:\n  cmake --build "
      << "--preset release --target config_doc";
}

TEST(ConfigDoc, HasARowForEveryKey) {
  const std::string doc = RenderConfigReference();
  for (const KeySpec& key : Schema()) {
    const std::string name(key.path.substr(key.path.find('.') + 1));
    EXPECT_THAT(doc, testing::HasSubstr("| `" + name + "` |")) << key.path;
  }
  EXPECT_THAT(doc, testing::HasSubstr("### controller\n"));
  // key | default | unit | range | description, the last from the schema's doc line.
  EXPECT_THAT(doc, testing::HasSubstr("| key | default | unit | range | description |\n"));
  EXPECT_THAT(doc, testing::HasSubstr("| `kx` | `1` | 1/s | 0 < kx <= 100 | " +
                                      std::string(FindKey("controller.kx")->doc) + " |\n"));
  EXPECT_THAT(doc, testing::HasSubstr("| `damping` | `auto` | — | auto, or 0 < damping <= 10 | " +
                                      std::string(FindKey("controller.damping")->doc) + " |\n"));
  EXPECT_THAT(doc,
              testing::HasSubstr("| `command_timeout` | `0.5` | s | 0 <= command_timeout <= "
                                 "1000 | " +
                                 std::string(FindKey("supervisor.command_timeout")->doc) + " |\n"));
  // The product's reference: no history of how it was built, no internal documents.
  EXPECT_THAT(doc, testing::Not(testing::HasSubstr("issue")));
  // Its equations are cited in the repository's own docs/math.md (tests/docs/docs_test.py
  // checks that every cited path exists).
  EXPECT_THAT(doc, testing::HasSubstr("docs/math.md"));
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

// How to regenerate the page is written in it, and it is not the test.
TEST(ConfigDoc, SaysHowItIsRegenerated) {
  const std::string doc = RenderConfigReference();
  EXPECT_THAT(doc, testing::HasSubstr("./dev docs"));
  EXPECT_THAT(doc, testing::HasSubstr("--target config_doc"));
  EXPECT_THAT(doc, testing::Not(testing::HasSubstr("DIFFCTL_UPDATE_DOCS")));
}

}  // namespace
}  // namespace diffctl
