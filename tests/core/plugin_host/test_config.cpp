#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include "swarmloc/plugin_host/config.hpp"

using namespace swarmloc::plugin_host;

TEST_CASE("the base-station YAML selects the plugin and its params") {
  auto root = YAML::Load(R"(
estimator:
  plugin: joint
  params: {max_iterations: 20, robust: "huber", tolerance: 1e-9, verbose: false, name: "7"}
)");
  auto sel = estimator_selection_from_yaml(root, "base.yaml");
  REQUIRE(sel.ok());
  CHECK(sel->plugin == "joint");
  const auto j = nlohmann::json::parse(sel->params_json);
  CHECK(j["max_iterations"] == 20);
  CHECK(j["robust"] == "huber");
  CHECK(j["tolerance"].get<double>() == 1e-9);
  CHECK(j["verbose"] == false);
  CHECK(j["name"] == "7");  // quoted: stays a string
}

TEST_CASE("no estimator section selects the gaussian plugin") {
  auto sel = estimator_selection_from_yaml(YAML::Load("transport: {kind: mqtt}"), "base.yaml");
  REQUIRE(sel.ok());
  CHECK(sel->plugin == "gaussian");
  CHECK(sel->params_json == "{}");
}

TEST_CASE("a bad estimator section names the file and the key") {
  auto a = estimator_selection_from_yaml(YAML::Load("estimator: {params: {}}"), "base.yaml");
  REQUIRE_FALSE(a.ok());
  CHECK(a.error().message == "base.yaml: estimator.plugin: missing");
  auto b = estimator_selection_from_yaml(YAML::Load("estimator: {plugin: g, parms: {}}"), "b.yaml");
  REQUIRE_FALSE(b.ok());
  CHECK_THAT(b.error().message, Catch::Contains("b.yaml: estimator.parms: unknown key"));
  auto c = estimator_selection_from_yaml(YAML::Load("estimator: {plugin: g, params: [1]}"), "c");
  REQUIRE_FALSE(c.ok());
  CHECK_THAT(c.error().message, Catch::Contains("estimator.params: must be a mapping"));
  auto d = estimator_selection_from_yaml_file("/nonexistent/base.yaml");
  REQUIRE_FALSE(d.ok());
  CHECK_THAT(d.error().message, Catch::Contains("/nonexistent/base.yaml"));
}

TEST_CASE("command-line plugin and params override the config") {
  EstimatorSelection base{"joint", R"({"a":1})"};
  auto s = override_selection(base, std::string{"gaussian"}, std::string{R"({"b": 2})"});
  REQUIRE(s.ok());
  CHECK(s->plugin == "gaussian");
  CHECK(s->params_json == R"({"b":2})");
  auto keep = override_selection(base, std::nullopt, std::nullopt);
  REQUIRE(keep.ok());
  CHECK(keep->plugin == "joint");
  auto bad = override_selection(base, std::nullopt, std::string{"[1,2]"});
  REQUIRE_FALSE(bad.ok());
  CHECK_THAT(bad.error().message, Catch::Contains("--params: must be a JSON object"));
}

// Regression found by fuzz/fuzz_base_config.cpp: nlohmann::json::dump() throws on strings that
// are not UTF-8, and the exception escaped every loader that reads estimator params.
TEST_CASE("estimator params that are not UTF-8 are refused naming the file and line") {
  auto root = YAML::Load("estimator:\n  plugin: joint\n  params: {name: \"caf\xe9\"}\n");
  auto sel = estimator_selection_from_yaml(root, "base.yaml");
  REQUIRE_FALSE(sel.ok());
  CHECK_THAT(sel.error().message,
             Catch::StartsWith("base.yaml:3: estimator: params must be UTF-8 text"));
  CHECK_THROWS_AS(yaml_to_json(root["estimator"]["params"]), YAML::Exception);
}
