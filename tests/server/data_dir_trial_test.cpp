// One data dir: a server started with only server.data_dir (and its web root) set keeps a
// trial's captured clip and its speech under that data dir — and the store's copies too.
#include <gtest/gtest.h>

#include <set>

#include "tests/server/real_site.hpp"

namespace startle::test {
namespace {
using nlohmann::json;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

bool under(const fs::path& p, const fs::path& dir) {
  const auto rel = fs::relative(fs::weakly_canonical(p), fs::weakly_canonical(dir));
  return !rel.empty() && *rel.begin() != "..";
}

TEST(DataDir, ATrialsClipAndSpeechAreUnderTheDataDir) {
  STARTLE_REQUIRE_FEAR_MODULE();
  RealSite site("data-dir-trial");
  ServerProcess p(site.dir, site.args());
  HttpClient c(p.host(), p.port());
  auto ws = subscribe_trials(p);
  auto r = c.post_json("/api/scenarios/dog_bark/run", json::object(), site.token());
  ASSERT_EQ(r.status, 202) << r.body;
  const std::string id = r.json()["trial_id"];
  ASSERT_TRUE(read_trial_event(*ws, id, "trial_done", 180s)) << "the trial did not finish";
  wait_idle(c);

  const auto rec = c.get("/api/trials/" + id).json();
  fs::path clip, speech;
  for (const auto& e : rec["events"]) {
    if (e["type"] == "sound_classes") clip = e["data"].value("clip_path", "");
    if (e["type"] == "speech") speech = e["data"].value("wav", "");
  }
  ASSERT_FALSE(clip.empty()) << "sound_classes names the clip file";
  ASSERT_FALSE(speech.empty()) << "speech names its WAV";
  EXPECT_TRUE(fs::is_regular_file(clip)) << clip;
  EXPECT_TRUE(fs::is_regular_file(speech)) << speech;
  EXPECT_TRUE(under(clip, site.data)) << clip << " is not under " << site.data;
  EXPECT_TRUE(under(speech, site.data)) << speech << " is not under " << site.data;
  EXPECT_EQ(clip.parent_path().filename(), "clips");
  EXPECT_EQ(speech.parent_path().filename(), "speech");
  // The stored media (what the API serves) is under the data dir as well.
  std::set<std::string> kinds;
  for (const auto& m : rec["media"]) kinds.insert(m["kind"].get<std::string>());
  EXPECT_TRUE(kinds.count("clip")) << rec["media"].dump();
  EXPECT_TRUE(kinds.count("speech")) << rec["media"].dump();
  // The served config says the same.
  const auto cfg = c.get("/api/config").json()["config"];
  EXPECT_TRUE(under(cfg["pipeline"]["clip_dir"].get<std::string>(), site.data));
  EXPECT_TRUE(under(cfg["sim"]["speech_dir"].get<std::string>(), site.data));
  EXPECT_EQ(p.kill(SIGTERM), 0);
}

}  // namespace
}  // namespace startle::test
