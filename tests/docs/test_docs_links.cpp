// The docs stand alone: every relative link, `#anchor` and repository path named in README.md,
// docs/*.md and each folder's README.md exists in this repository (a user has only the repo).
#include <catch2/catch.hpp>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const fs::path kRoot = SWARMLOC_SOURCE_DIR;

std::string slurp(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

bool starts_with(const std::string& s, const std::string& p) {
  return s.rfind(p, 0) == 0;
}

// The lines outside ``` fences (fenced lines become empty, so line numbers stay).
std::vector<std::string> prose_lines(const std::string& text) {
  auto lines = lines_of(text);
  bool fenced = false;
  for (auto& l : lines) {
    const auto first = l.find_first_not_of(' ');
    const bool fence = first != std::string::npos && l.compare(first, 3, "```") == 0;
    if (fence) fenced = !fenced;
    if (fence || fenced) l.clear();
  }
  return lines;
}

// GitHub's heading anchor: lower case; letters, digits, '-', '_' and non-ASCII letters kept;
// spaces become '-'; other ASCII punctuation and the common typographic symbols dropped.
std::string slug(const std::string& heading) {
  static const std::vector<std::string> kDropped = {"—", "–", "→", "←", "×", "…", "’", "‘",
                                                    "“", "”", "≤", "≥", "·", "≈", "±", "§"};
  std::string s;
  for (std::size_t i = 0; i < heading.size();) {
    const unsigned char c = static_cast<unsigned char>(heading[i]);
    if (c >= 0x80) {
      bool dropped = false;
      for (const auto& d : kDropped)
        if (heading.compare(i, d.size(), d) == 0) {
          i += d.size();
          dropped = true;
          break;
        }
      if (!dropped) s += heading[i++];
      continue;
    }
    if (std::isalnum(c) || c == '-' || c == '_')
      s += static_cast<char>(std::tolower(c));
    else if (c == ' ')
      s += '-';
    ++i;
  }
  return s;
}

std::set<std::string> anchors(const std::string& text) {
  std::set<std::string> out;
  std::map<std::string, int> seen;
  for (const auto& l : prose_lines(text)) {
    if (l.empty() || l[0] != '#') continue;
    const auto start = l.find_first_not_of('#');
    if (start == std::string::npos || l[start] != ' ') continue;
    auto a = slug(l.substr(start + 1));
    const int n = seen[a]++;
    out.insert(n == 0 ? a : a + "-" + std::to_string(n));
  }
  return out;
}

// The repository's own top-level files and folders (what a repository path starts with).
std::set<std::string> top_level(const fs::path& root) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(root)) {
    const auto n = e.path().filename().string();
    if (n[0] != '.' && !starts_with(n, "build")) names.insert(n);
  }
  return names;
}

struct Checker {
  explicit Checker(fs::path r) : root(std::move(r)), top(top_level(root)) {}
  fs::path root;
  std::set<std::string> top;
  std::vector<std::string> problems;

  void problem(const fs::path& file, std::size_t line, const std::string& what) {
    problems.push_back(fs::relative(file, root).string() + ":" + std::to_string(line) + ": " +
                       what);
  }

  bool inside_repo(const fs::path& p) const {
    const auto rel = p.lexically_normal().lexically_relative(root);
    return !rel.empty() && !starts_with(rel.string(), "..");
  }

  // A [text](target) link: the file (relative to the page) and its #anchor must exist.
  void link(const fs::path& file, std::size_t line, const std::string& target) {
    if (std::regex_search(target, std::regex("^[a-zA-Z][a-zA-Z0-9+.-]*:"))) return;  // URL
    const auto hash = target.find('#');
    const std::string path = target.substr(0, hash);
    const std::string anchor = hash == std::string::npos ? "" : target.substr(hash + 1);
    const fs::path resolved = path.empty() ? file : (file.parent_path() / path).lexically_normal();
    if (!inside_repo(resolved) || !fs::exists(resolved)) {
      problem(file, line, "link to a missing file: " + target);
      return;
    }
    if (!anchor.empty() && resolved.extension() == ".md" && !anchors(slurp(resolved)).count(anchor))
      problem(file, line, "link to a missing heading: " + target);
  }

  // A word that names a repository path ("core/log/", "scripts/test"): it must exist.
  void path_word(const fs::path& file, std::size_t line, std::string w) {
    static const std::regex kPath("^[A-Za-z0-9_.-]+(/[A-Za-z0-9_.+-]+)*/?$");
    while (!w.empty() && std::string("([\"'").find(w.front()) != std::string::npos) w.erase(0, 1);
    while (!w.empty() && std::string(")]\"',.;:").find(w.back()) != std::string::npos) w.pop_back();
    if (const auto s = w.find("'s"); s != std::string::npos) w.erase(s);
    if (w.find('/') == std::string::npos || !std::regex_match(w, kPath)) return;
    if (!top.count(w.substr(0, w.find('/')))) return;
    if (!fs::exists(root / w) && !fs::exists(file.parent_path() / w))
      problem(file, line, "names a path that does not exist: " + w);
  }

  void page(const fs::path& file) {
    const auto text = slurp(file);
    const auto lines = prose_lines(text);
    static const std::regex kLink(R"(\]\(([^()\s]+)(\s+"[^"]*")?\))");
    static const std::regex kCode("`([^`]+)`");
    static const std::regex kOutside("(DESIGN\\.md|\\.\\./shared|\\bfacts/|udev/README)");
    for (std::size_t i = 0; i < lines.size(); ++i) {
      std::string l = lines[i];
      const std::size_t n = i + 1;
      if (std::smatch m; std::regex_search(l, m, kOutside))
        problem(file, n, "refers to a file outside the repository: " + m.str(1));
      // Code spans: paths, never links.
      std::string prose;
      std::size_t last = 0;
      for (auto it = std::sregex_iterator(l.begin(), l.end(), kCode); it != std::sregex_iterator();
           ++it) {
        std::istringstream words((*it)[1].str());
        for (std::string w; words >> w;) path_word(file, n, w);
        prose += l.substr(last, static_cast<std::size_t>(it->position()) - last) + " ";
        last = static_cast<std::size_t>(it->position() + it->length());
      }
      prose += l.substr(last);
      for (auto it = std::sregex_iterator(prose.begin(), prose.end(), kLink);
           it != std::sregex_iterator(); ++it)
        link(file, n, (*it)[1].str());
      // In prose only what is unmistakably a path ("sim/real" is English): a file with an
      // extension, or a folder with a trailing '/'.
      const auto without_links = std::regex_replace(prose, kLink, "]");
      std::istringstream words(without_links);
      for (std::string w; words >> w;)
        if (std::regex_search(w, std::regex(R"(/[^/]*\.[A-Za-z]+[)\].,;:'"]*$|/[)\].,;:'"]*$)")))
          path_word(file, n, w);
    }
  }
};

// README.md, docs/*.md and every folder's README.md (not the build trees).
std::vector<fs::path> pages(const fs::path& root) {
  std::vector<fs::path> out{root / "README.md"};
  for (const auto& e : fs::directory_iterator(root / "docs"))
    if (e.path().extension() == ".md") out.push_back(e.path());
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
       ++it) {
    const auto name = it->path().filename().string();
    if (it->is_directory() && (name[0] == '.' || starts_with(name, "build"))) {
      it.disable_recursion_pending();
      continue;
    }
    if (name == "README.md" && it->path().parent_path() != root) out.push_back(it->path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& p : v) s += p + "\n";
  return s;
}

}  // namespace

TEST_CASE("every link, anchor and repository path in the docs exists in the repository") {
  Checker c(kRoot);
  const auto files = pages(kRoot);
  REQUIRE(files.size() > 20);  // README.md, docs/, the folders' READMEs
  for (const auto& f : files) c.page(f);
  INFO(joined(c.problems));
  CHECK(c.problems.empty());
}

TEST_CASE("the docs link check reports dangling links, anchors and paths") {
  const auto dir = fs::temp_directory_path() / ("swarmloc-links-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "docs");
  std::ofstream(dir / "README.md") << "# Top\n";
  std::ofstream(dir / "docs" / "good.md") << "# A page\n\n## Time across machines\n";
  std::ofstream(dir / "docs" / "page.md")
      << "# Page\n\n## Exit codes\n\n"
         "[ok](good.md#time-across-machines) [ok](#exit-codes) [web](https://example.org/x.md)\n"
         "[gone](missing.md)\n"                      // 6
         "[no heading](good.md#no-such-part)\n"      // 7
         "[up](../../etc/passwd)\n"                  // 8
         "see `docs/nothing.md` and docs/good.md\n"  // 9
         "see DESIGN.md\n"                           // 10
         "```\n[not a link](nowhere.md)\n```\n";
  Checker c(dir);
  for (const auto& f : pages(dir)) c.page(f);
  INFO(joined(c.problems));
  REQUIRE(c.problems.size() == 5);
  CHECK_THAT(c.problems[0], Catch::StartsWith("docs/page.md:6: link to a missing file"));
  CHECK_THAT(c.problems[1], Catch::StartsWith("docs/page.md:7: link to a missing heading"));
  CHECK_THAT(c.problems[2], Catch::StartsWith("docs/page.md:8: link to a missing file"));
  CHECK_THAT(c.problems[3], Catch::Contains(":9: names a path that does not exist: docs/nothing"));
  CHECK_THAT(c.problems[4], Catch::Contains(":10: refers to a file outside the repository"));
  fs::remove_all(dir);
}

TEST_CASE("heading anchors are spelled as GitHub spells them") {
  CHECK(slug("Time across machines") == "time-across-machines");
  CHECK(slug("`swarmloc estimate`") == "swarmloc-estimate");
  CHECK(slug("Sensor pose calibration (§3.4.3)") == "sensor-pose-calibration-343");
  CHECK(slug("Angular σ(d) (§3.4.2.2)") == "angular-σd-3422");
  CHECK(slug("Exit codes — one table") == "exit-codes--one-table");
}
