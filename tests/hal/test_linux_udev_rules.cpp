// udev/*.rules: a syntax lint (Debian 12's udevadm has no `verify`) and the rules the HAL relies
// on (stable /dev/swarmloc names, 1 ms FTDI latency, group access).
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Assignment {
  std::string key;   // "ATTRS"
  std::string attr;  // "idVendor" (inside the braces), may be empty
  std::string op;    // ==, !=, =, +=, -=, :=
  std::string value;
};

struct Rule {
  int line = 0;
  std::vector<Assignment> parts;
  [[nodiscard]] std::string get(const std::string& key, const std::string& attr = {},
                                const std::string& op = {}) const {
    for (const auto& p : parts)
      if (p.key == key && p.attr == attr && (op.empty() || p.op == op)) return p.value;
    return {};
  }
};

// Splits one logical rule line on commas outside double quotes.
std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') quoted = !quoted;
    if (c == ',' && !quoted) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

// Returns the rules, or throws std::runtime_error naming the line and what is wrong.
std::vector<Rule> lint_rules(const std::string& text) {
  static const std::set<std::string> match_only{
      "ACTION",  "DEVPATH", "KERNEL", "KERNELS", "SUBSYSTEM", "SUBSYSTEMS", "DRIVER",
      "DRIVERS", "ATTRS",   "TAGS",   "RESULT",  "CONST",     "TEST",       "PROGRAM"};
  static const std::set<std::string> assign_only{"OWNER", "GROUP",   "MODE",   "RUN",     "LABEL",
                                                 "GOTO",  "OPTIONS", "IMPORT", "SECLABEL"};
  static const std::set<std::string> either{"NAME", "SYMLINK", "ENV", "TAG", "ATTR", "SYSCTL"};
  static const std::set<std::string> need_attr{"ATTR", "ATTRS", "ENV", "SYSCTL", "CONST"};
  static const std::regex field{
      R"(^\s*([A-Z_]+)(\{([^}]+)\})?\s*(==|!=|\+=|-=|:=|=)\s*\"([^\"]*)\"\s*$)"};

  std::vector<Rule> rules;
  std::istringstream in(text);
  std::string physical, logical;
  int lineno = 0, start = 0;
  while (std::getline(in, physical)) {
    ++lineno;
    if (logical.empty()) start = lineno;
    if (!physical.empty() && physical.back() == '\\') {
      logical += physical.substr(0, physical.size() - 1);
      continue;
    }
    logical += physical;
    const auto first = logical.find_first_not_of(" \t");
    if (first == std::string::npos || logical[first] == '#') {
      logical.clear();
      continue;
    }
    const auto where = "line " + std::to_string(start) + ": ";
    Rule rule;
    rule.line = start;
    bool has_match = false, has_assign = false;
    for (const auto& f : split_fields(logical)) {
      std::smatch m;
      if (!std::regex_match(f, m, field))
        throw std::runtime_error(where + "cannot parse '" + f + "'");
      Assignment a{m[1], m[3], m[4], m[5]};
      const bool is_match = a.op == "==" || a.op == "!=";
      if (!match_only.count(a.key) && !assign_only.count(a.key) && !either.count(a.key))
        throw std::runtime_error(where + "unknown key " + a.key);
      if (match_only.count(a.key) && !is_match)
        throw std::runtime_error(where + a.key + " can only be matched (== or !=)");
      if (assign_only.count(a.key) && is_match)
        throw std::runtime_error(where + a.key + " can only be assigned");
      if (need_attr.count(a.key) && a.attr.empty())
        throw std::runtime_error(where + a.key + " needs {attribute}");
      if ((a.attr == "idVendor" || a.attr == "idProduct") &&
          !std::regex_match(a.value, std::regex{"[0-9a-f]{4}"}))
        throw std::runtime_error(where + a.attr + " '" + a.value +
                                 "' is not 4 lower-case hex digits");
      if (a.key == "MODE" && !std::regex_match(a.value, std::regex{"0?[0-7]{3}"}))
        throw std::runtime_error(where + "MODE '" + a.value + "' is not octal");
      (is_match ? has_match : has_assign) = true;
      rule.parts.push_back(a);
    }
    if (!has_match || !has_assign)
      throw std::runtime_error(where + "a rule needs at least one match and one assignment");
    rules.push_back(rule);
    logical.clear();
  }
  if (!logical.empty())
    throw std::runtime_error("line " + std::to_string(start) + ": dangling continuation");
  return rules;
}

std::vector<Rule> project_rules() {
  std::vector<Rule> all;
  const fs::path dir = fs::path(SWARMLOC_SOURCE_DIR) / "udev";
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".rules") continue;
    std::ifstream in(e.path());
    std::stringstream ss;
    ss << in.rdbuf();
    INFO(e.path().string());
    auto rules = lint_rules(ss.str());
    all.insert(all.end(), rules.begin(), rules.end());
  }
  return all;
}

const Rule* find_rule(const std::vector<Rule>& rules, const std::string& symlink) {
  for (const auto& r : rules)
    if (r.get("SYMLINK", {}, "+=") == symlink) return &r;
  return nullptr;
}

}  // namespace

TEST_CASE("the lint rejects what udev would reject or silently ignore") {
  CHECK_NOTHROW(lint_rules("# comment\n\nSUBSYSTEM==\"tty\", \\\n  GROUP=\"dialout\"\n"));
  CHECK_THROWS_WITH(lint_rules("SUBSYSTEM=\"tty\", GROUP=\"dialout\"\n"),
                    Catch::Contains("only be matched"));
  CHECK_THROWS_WITH(lint_rules("SUBSYSTEM==\"tty\", GROUP==\"dialout\"\n"),
                    Catch::Contains("only be assigned"));
  CHECK_THROWS_WITH(lint_rules("SUBSYSTEM==\"tty\" GROUP=\"dialout\"\n"),
                    Catch::Contains("cannot parse"));
  CHECK_THROWS_WITH(lint_rules("ATTRS{idVendor}==\"04D8\", MODE=\"0660\"\n"),
                    Catch::Contains("lower-case"));
  CHECK_THROWS_WITH(lint_rules("ATTRS==\"x\", MODE=\"0660\"\n"), Catch::Contains("{attribute}"));
  CHECK_THROWS_WITH(lint_rules("KERNEL==\"x\", MODE=\"rw\"\n"), Catch::Contains("octal"));
  CHECK_THROWS_WITH(lint_rules("KERNEL==\"x\", FOO=\"1\"\n"), Catch::Contains("unknown key"));
  CHECK_THROWS_WITH(lint_rules("KERNEL==\"x\"\n"), Catch::Contains("one match and one assignment"));
  CHECK_THROWS_WITH(lint_rules("KERNEL==\"x\", \\\n"), Catch::Contains("dangling"));
}

TEST_CASE("every udev rules file in udev/ passes the lint") {
  const auto rules = project_rules();
  CHECK(rules.size() >= 8);
  static const std::set<std::string> groups{"plugdev", "dialout", "i2c", "video", "gpio"};
  for (const auto& r : rules) {
    INFO("rule at line " << r.line);
    if (const auto g = r.get("GROUP"); !g.empty()) CHECK(groups.count(g) == 1);
    if (const auto s = r.get("SYMLINK", {}, "+="); !s.empty()) CHECK(s.rfind("swarmloc/", 0) == 0);
  }
}

TEST_CASE("the U2D2 gets /dev/swarmloc/dxl, group dialout and a 1 ms latency timer") {
  const auto rules = project_rules();
  const Rule* dxl = find_rule(rules, "swarmloc/dxl");
  REQUIRE(dxl != nullptr);
  CHECK(dxl->get("SUBSYSTEM") == "tty");
  CHECK(dxl->get("ATTRS", "idVendor") == "0403");
  CHECK(dxl->get("ATTRS", "idProduct") == "6014");
  CHECK(dxl->get("GROUP") == "dialout");
  bool latency = false;
  for (const auto& r : rules)
    if (r.get("SUBSYSTEM") == "usb-serial" && r.get("ATTR", "latency_timer", "=") == "1" &&
        r.get("ATTRS", "idProduct") == "6014")
      latency = true;
  CHECK(latency);
}

TEST_CASE("the camera and the MCP2221A get their stable names and group access") {
  const auto rules = project_rules();
  const Rule* cam = find_rule(rules, "swarmloc/camera");
  REQUIRE(cam != nullptr);
  CHECK(cam->get("SUBSYSTEM") == "video4linux");
  CHECK(cam->get("ATTRS", "idVendor") == "2560");
  CHECK(cam->get("ATTR", "index", "==") == "0");
  CHECK(cam->get("GROUP") == "video");
  const Rule* mcp = find_rule(rules, "swarmloc/mcp2221");
  REQUIRE(mcp != nullptr);
  CHECK(mcp->get("SUBSYSTEM") == "hidraw");
  CHECK(mcp->get("ATTRS", "idVendor") == "04d8");
  CHECK(mcp->get("ATTRS", "idProduct") == "00dd");
  CHECK(mcp->get("GROUP") == "plugdev");
  std::set<std::string> subsystems;
  for (const auto& r : rules)
    if (!r.get("GROUP").empty()) subsystems.insert(r.get("SUBSYSTEM"));
  CHECK(subsystems.count("i2c-dev") == 1);
  CHECK(subsystems.count("gpio") == 1);
}
