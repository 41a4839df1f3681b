// POST /api/motion/retrain on the synthetic set plus one uploaded demonstration (small settings
// so it is fast): the job reports progress, its network passes `startle eval motion`, replaces
// the live file, and the old file is kept.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <thread>

#include "models/motion/demo_synthesiser.hpp"
#include "models/motion/motion_generator.hpp"
#include "tests/server/server_fixture.hpp"
#include "tests/support/run_command.hpp"

namespace startle::test {
namespace {
using nlohmann::json;
namespace fs = std::filesystem;

constexpr const char* kClass = "shield_sound_side";

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

json upload_of(const motion::MotionClip& clip) {
  json frames = json::array();
  for (const auto& f : clip.frames) {
    json row = json::array();
    for (const auto* p : {&f.l_shoulder, &f.r_shoulder, &f.l_elbow, &f.r_elbow, &f.l_wrist, &f.r_wrist})
      row.push_back({(*p)(0), (*p)(1), (*p)(2), 0.95});
    frames.push_back(std::move(row));
  }
  return {{"fear_class", clip.fear_class}, {"subject", "recorded01"}, {"fps", clip.fps}, {"frames", frames}};
}

struct RetrainServer {
  explicit RetrainServer(const std::string& name) : dir(scratch_dir(name)) {
    fs::create_directories(dir / "web");
    fs::create_directories(dir / "models");
    std::ofstream(dir / "web" / "index.html") << "<!doctype html><title>startle</title>";
    // The live network folder starts with the shipped network of the class (the "old file").
    fs::copy_file(source_dir() / "models" / "motion" / (std::string(kClass) + ".motion"), live());
    const json doc = {{"server", {{"port", 0}, {"data_dir", (dir / "data").string()}, {"web_root", (dir / "web").string()},
                                  {"threads", 2}}},
                      {"motion", {{"models_dir", (dir / "models").string()}}},
                      {"recorder", {{"min_duration_s", 0.5}}}};
    app = std::make_unique<server::ServerApp>(config::validate_config(doc, "test", dir), bus, nullptr,
                                              server::ServerAppOptions{});
    app->start();
    http = std::make_unique<HttpClient>("127.0.0.1", app->port());
  }
  ~RetrainServer() {
    app->stop();
    app.reset();
  }
  fs::path live() const { return dir / "models" / (std::string(kClass) + ".motion"); }
  fs::path dir;
  pipeline::EventBus bus;
  std::unique_ptr<server::ServerApp> app;
  std::unique_ptr<HttpClient> http;
};

json wait_done(const HttpClient& http, const std::string& id, std::vector<double>* progress) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  for (;;) {
    auto r = http.get("/api/motion/retrain/" + id);
    if (r.status != 200) throw std::runtime_error("job status: " + r.body);
    const json j = r.json();
    progress->push_back(j["progress"].get<double>());
    if (j["done"].get<bool>()) return j;
    if (std::chrono::steady_clock::now() > deadline) throw std::runtime_error("retraining did not finish: " + r.body);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

TEST(MotionRetrain, SyntheticSetPlusOneRecordedClipGivesANetworkThatPassesEvalMotion) {
  RetrainServer s("motion-retrain");
  const std::string old_bytes = bytes_of(s.live());
  const auto token = s.app->token();

  // The "recorded" clip: another body and seed than the synthetic set's.
  auto recorded = motion::synthesise_demo(kClass, motion::BodySize{"recorded01", 0.28, 0.24, 0.19, 0.5}, 987654, 30);
  auto up = s.http->post_json("/api/motion/demonstrations", upload_of(recorded), token);
  ASSERT_EQ(up.status, 201) << up.body;
  const std::string demo_id = up.json()["id"];
  // Too short for the network's 20-frame window at 15 fps: stored (min_duration_s is lowered
  // here) but left out of training and listed.
  auto short_clip = recorded;
  short_clip.frames.resize(25);
  auto up_short = s.http->post_json("/api/motion/demonstrations", upload_of(short_clip), token);
  ASSERT_EQ(up_short.status, 201) << up_short.body;

  const json request = {{"fear_class", kClass}, {"synthetic_demos", 16}, {"epochs", 30}, {"patience", 30},
                        {"hidden", 24}, {"mixtures", 8}, {"eval_samples", 10}, {"seed", 1}};
  auto started = s.http->post_json("/api/motion/retrain", request, token);
  ASSERT_EQ(started.status, 202) << started.body;
  const std::string id = started.json()["id"];
  EXPECT_EQ(started.json()["data"]["recorded"], 2);
  EXPECT_EQ(started.json()["data"]["synthetic"], 16);
  // One job at a time.
  auto second = s.http->post_json("/api/motion/retrain", request, token);
  if (second.status != 202) {
    EXPECT_EQ(second.status, 409) << second.body;
  }

  std::vector<double> progress;
  const json job = wait_done(*s.http, id, &progress);
  if (second.status == 202) {  // the first job was already done: let the second finish too
    std::vector<double> ignored;
    wait_done(*s.http, second.json()["id"], &ignored);
  }
  ASSERT_EQ(job["status"], "swapped") << job.dump(1);
  EXPECT_TRUE(job["passed"].get<bool>());
  EXPECT_EQ(job["data"]["recorded"], 1);
  EXPECT_EQ(job["data"]["skipped_short"], json::array({up_short.json()["id"]}));
  EXPECT_EQ(job["progress"], 1.0);
  EXPECT_GE(job["epochs"].size(), 1u);
  EXPECT_TRUE(std::is_sorted(progress.begin(), progress.end()));
  EXPECT_LE(job["eval"]["realism_ratio"].get<double>(), 1.5);
  EXPECT_GE(job["eval"]["diversity_ratio"].get<double>(), 0.5);

  // The old network is kept, byte for byte; the live file is the new one.
  ASSERT_TRUE(job.contains("previous_file"));
  EXPECT_EQ(bytes_of(job["previous_file"].get<std::string>()), old_bytes);
  EXPECT_NE(bytes_of(s.live()), old_bytes);
  if (second.status != 202) {
    EXPECT_EQ(bytes_of(s.live()), bytes_of(job["candidate_file"].get<std::string>()));
  }
  const auto gen = motion::MotionGenerator::load(s.dir / "models");  // the kept file is not picked up
  ASSERT_EQ(gen.fear_classes(), std::vector<std::string>{kClass});
  EXPECT_EQ(gen.network(kClass).shape.hidden, 24);
  EXPECT_EQ(gen.network(kClass).info["recorded_ids"], json::array({demo_id}));
  EXPECT_EQ(s.http->get("/api/motion/retrain").json()["jobs"].size(), second.status == 202 ? 2u : 1u);

  // And the real `startle eval motion` agrees that it passes.
  const auto r = run_startle({"eval", "motion", "--models", (s.dir / "models").string(), "--class", kClass, "--samples",
                              "10", "--plots", (s.dir / "plots").string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json scores = r.last_json()["classes"][kClass];
  EXPECT_LE(scores["realism_ratio"].get<double>(), 1.5) << scores;
  EXPECT_GE(scores["diversity_ratio"].get<double>(), 0.5) << scores;
  EXPECT_EQ(scores["identical_pairs"], 0);
}

}  // namespace
}  // namespace startle::test
