// Writes docs/config.md from the schema (config/reference.h), the one way to
// regenerate it: `./dev docs`, or `cmake --build --preset release --target
// config_doc`. The test ConfigDoc.MatchesTheSchema only compares, never writes.
//
//   diffctl_config_doc [FILE]   (no FILE: the text on stdout)
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "config/reference.h"

int main(int argc, char** argv) {
  if (argc > 2) {
    std::fprintf(stderr, "usage: %s [FILE]  (writes docs/config.md's text to FILE or stdout)\n",
                 argv[0]);
    return 2;
  }
  const std::string text = diffctl::RenderConfigReference();
  if (argc == 1) {
    std::cout << text;
    return std::cout.good() ? 0 : 1;
  }
  std::ofstream out(argv[1], std::ios::binary);
  out << text;
  out.close();
  if (!out) {
    std::fprintf(stderr, "%s: cannot write %s\n", argv[0], argv[1]);
    return 1;
  }
  return 0;
}
