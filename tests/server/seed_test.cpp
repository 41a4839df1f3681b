// Trial seeds with the real server and fear module: runs that give no seed get one drawn from
// std::random_device — three runs across a server restart store three different seeds (below
// 2^53, so a browser keeps them exact) — and giving a stored seed back replays that trial's
// fear class and motion exactly.
#include <gtest/gtest.h>

#include <set>

#include "core/pipeline/fear_module.hpp"
#include "tests/server/real_site.hpp"

namespace startle::test {
namespace {
using nlohmann::json;
using namespace std::chrono_literals;
using verb = beast::http::verb;

constexpr std::uint64_t k2to53 = std::uint64_t(1) << 53;

TEST(Seeds, RandomSeedIsBelow2To53AndDoesNotRepeat) {
  std::set<std::uint64_t> seen;
  for (int i = 0; i < 2000; ++i) {
    const auto s = pipeline::random_seed();
    EXPECT_LT(s, k2to53);
    seen.insert(s);
  }
  EXPECT_EQ(seen.size(), 2000u);
  // Not stuck in the low bits: some seeds use the upper half of the 53 bits.
  EXPECT_TRUE(std::any_of(seen.begin(), seen.end(), [](std::uint64_t s) { return s >= k2to53 / 2; }));
}

struct TrialRun {
  std::string id;
  json motion;  // the motion_planned payload, when waited for
};

// Runs dog_bark (with `seed` unless null) to its end; returns its id and motion_planned payload.
// (Stopping trials early would be quicker, but the hearing still captures the stopped trial's
// clip for a few seconds, and the next scenario's sound would then go unheard.)
TrialRun run_once(const HttpClient& c, WsClient& ws, const std::string& token, const json& seed) {
  wait_idle(c);
  const json body = seed.is_null() ? json::object() : json{{"seed", seed}};
  auto r = c.post_json("/api/scenarios/dog_bark/run", body, token);
  if (r.status != 202) throw std::runtime_error("run: HTTP " + std::to_string(r.status) + " " + r.body);
  TrialRun out{r.json()["trial_id"], nullptr};
  const auto deadline = std::chrono::steady_clock::now() + 180s;
  while (std::chrono::steady_clock::now() < deadline) {
    auto m = ws.read(std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()));
    if (!m) break;
    if (m->binary) continue;
    const auto j = m->json();
    if (j["trial"] != out.id) continue;
    if (j["type"] == "motion_planned") out.motion = j;
    if (j["type"] == "trial_aborted") throw std::runtime_error("trial " + out.id + " aborted: " + j.dump());
    if (j["type"] == "trial_done") break;
  }
  if (out.motion.is_null()) throw std::runtime_error("no motion_planned for " + out.id);
  return out;
}

std::uint64_t stored_seed(const HttpClient& c, const std::string& id) {
  const auto t = c.get("/api/trials/" + id);
  if (t.status != 200) throw std::runtime_error("trial " + id + ": HTTP " + std::to_string(t.status));
  const auto j = t.json();
  const auto started = std::find_if(j["events"].begin(), j["events"].end(), [](const json& e) { return e["type"] == "trial_started"; });
  EXPECT_NE(started, j["events"].end());
  if (started != j["events"].end()) {
    EXPECT_EQ((*started)["data"]["seed"], j["info"]["seed"]) << id;
  }
  return j["info"]["seed"].get<std::uint64_t>();
}

TEST(Seeds, ThreeRandomRunsAcrossARestartStoreThreeSeedsAndAStoredSeedReplaysExactly) {
  STARTLE_REQUIRE_FEAR_MODULE();
  RealSite site("seeds");
  // Four whole trials with random seeds: a long generated motion on a loaded sanitizer build once
  // ran past the default 40 s trial timeout while the arms finished. This test is about seeds, so
  // it allows more; the timeout itself is tested in the pipeline tests.
  const std::vector<std::string> args = site.args({"--set", "pipeline.trial_timeout_s=120"});
  TrialRun first, second, third, replay;
  std::uint64_t s1 = 0, s2 = 0, s3 = 0;
  {
    ServerProcess p(site.dir, args);
    HttpClient c(p.host(), p.port());
    auto ws = subscribe_trials(p);
    first = run_once(c, *ws, site.token(), nullptr);
    second = run_once(c, *ws, site.token(), nullptr);
    wait_idle(c);
    s1 = stored_seed(c, first.id);
    s2 = stored_seed(c, second.id);
    EXPECT_EQ(p.kill(SIGTERM), 0);
  }
  {
    ServerProcess p(site.dir, args);
    HttpClient c(p.host(), p.port());
    auto ws = subscribe_trials(p);
    third = run_once(c, *ws, site.token(), nullptr);
    wait_idle(c);
    s3 = stored_seed(c, third.id);
    // The restarted server still has the first trial, and its seed replays it.
    EXPECT_EQ(stored_seed(c, first.id), s1);
    replay = run_once(c, *ws, site.token(), s1);
    wait_idle(c);
    EXPECT_EQ(stored_seed(c, replay.id), s1);
    EXPECT_EQ(p.kill(SIGTERM), 0);
  }
  EXPECT_EQ(std::set<std::uint64_t>({s1, s2, s3}).size(), 3u) << s1 << " " << s2 << " " << s3;
  for (auto s : {s1, s2, s3}) EXPECT_LT(s, k2to53);
  // The replay: same fear class, same generated human motion, same joint trajectory.
  EXPECT_EQ(replay.motion["seed"], first.motion["seed"]);
  EXPECT_EQ(replay.motion["fear_class"], first.motion["fear_class"]);
  EXPECT_EQ(replay.motion["human"], first.motion["human"]);
  EXPECT_EQ(replay.motion["joints"], first.motion["joints"]);
  EXPECT_FALSE(first.motion["joints"].empty());
}

}  // namespace
}  // namespace startle::test
