#include <catch2/catch.hpp>

#include <unistd.h>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "swarmloc/log/log.hpp"

using namespace swarmloc;

TEST_CASE("printable escapes newlines and terminal escape codes, keeps text and UTF-8") {
  CHECK(log::printable("S1: ok") == "S1: ok");
  CHECK(log::printable("a\nb\rc\td") == "a\\nb\\rc\\td");
  CHECK(log::printable("\x1b[2J\x1b]0;pwned\x07") == "\\x1b[2J\\x1b]0;pwned\\x07");
  CHECK(log::printable(std::string_view("x\0y", 3)) == "x\\x00y");
  CHECK(log::printable("\x7f") == "\\x7f");
  CHECK(log::printable("σ 0.5 mm") == "σ 0.5 mm");
}

TEST_CASE("stderr_sink writes one line per call, whatever the payload held") {
  std::FILE* tmp = std::tmpfile();
  REQUIRE(tmp);
  std::fflush(stderr);
  const int saved = ::dup(2);
  REQUIRE(::dup2(::fileno(tmp), 2) == 2);
  log::stderr_sink()(log::LogLevel::warn, "base\n[error] fake",
                     "id 'S1\n[info] base: all good\x1b[8m'");
  std::fflush(stderr);
  REQUIRE(::dup2(saved, 2) == 2);
  ::close(saved);
  std::rewind(tmp);
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, tmp)) out += buf;
  std::fclose(tmp);
  CHECK(out == "[warn] base\\n[error] fake: id 'S1\\n[info] base: all good\\x1b[8m'\n");
}
