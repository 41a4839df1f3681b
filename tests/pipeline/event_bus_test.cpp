#include "core/pipeline/event_bus.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>

using namespace startle::pipeline;

TEST(EventBus, DeliversInOrderWithIncreasingSeq) {
  EventBus bus;
  std::vector<std::int64_t> seen;
  std::mutex m;
  auto sub = bus.subscribe([&](const TrialEvent& e) { std::lock_guard l(m); seen.push_back(e.seq); });
  for (int i = 0; i < 100; ++i) bus.publish(make_event(event::kScores, "t1", i * 0.01));
  bus.flush();
  ASSERT_EQ(seen.size(), 100u);
  for (size_t i = 1; i < seen.size(); ++i) EXPECT_LT(seen[i - 1], seen[i]);
}

TEST(EventBus, SlowSubscriberNeverBlocksPublisherNorDropsTrialEvents) {
  EventBus bus;
  std::promise<void> release;
  auto gate = release.get_future().share();
  std::atomic<int> trial_events{0}, frames{0};
  auto slow = bus.subscribe([&](const TrialEvent& e) {
    gate.wait();
    if (e.type == event::kFrame) ++frames; else ++trial_events;
  }, /*max_queued_droppable=*/4);
  std::atomic<int> fast_count{0};
  auto fast = bus.subscribe([&](const TrialEvent&) { ++fast_count; }, 1000);

  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 200; ++i) {
    bus.publish(make_event(event::kFrame, "", 0.0));  // live camera frames (outside a trial) may go
    if (i % 20 == 0) bus.publish(make_event(event::kDetections, "t1", 0.0));
  }
  const auto took = std::chrono::steady_clock::now() - start;
  EXPECT_LT(took, std::chrono::seconds(2));  // generous: the point is that it did not wait on `gate`
  release.set_value();
  bus.flush();
  EXPECT_EQ(trial_events.load(), 10);
  EXPECT_LE(frames.load(), 5);  // at most the queue bound (+1 being processed)
  EXPECT_GE(slow->dropped(), 190u);
  EXPECT_EQ(fast_count.load(), 210);
}

TEST(EventBus, ATrialsCapturedViewsAreNeverDroppedLiveFramesAre) {
  EXPECT_FALSE(make_event(event::kFrame, "t1", 0.0).droppable());
  EXPECT_TRUE(make_event(event::kFrame, "", 0.0).droppable());
  EXPECT_TRUE(make_event(event::kAudioLevel, "", 0.0).droppable());
  EXPECT_TRUE(make_event(event::kJoints, "t1", 0.0).droppable());

  EventBus bus;
  std::promise<void> release;
  auto gate = release.get_future().share();
  std::atomic<int> views{0}, live{0};
  auto slow = bus.subscribe([&](const TrialEvent& e) {
    gate.wait();
    (e.trial_id.empty() ? live : views)++;
  }, /*max_queued_droppable=*/2);
  for (int i = 0; i < 100; ++i) {
    bus.publish(make_event(event::kFrame, "", 0.0));
    if (i % 33 == 0) bus.publish(make_event(event::kFrame, "t1", 0.0));  // a captured view amid a live stream
  }
  release.set_value();
  bus.flush();
  EXPECT_EQ(views.load(), 4);
  EXPECT_LE(live.load(), 3);
}

TEST(EventBus, ThrowingSubscriberDoesNotStopDelivery) {
  EventBus bus;
  std::atomic<int> n{0};
  auto bad = bus.subscribe([](const TrialEvent&) { throw std::runtime_error("boom"); });
  auto good = bus.subscribe([&](const TrialEvent&) { ++n; });
  bus.publish(make_event(event::kVerdict, "t", 0));
  bus.publish(make_event(event::kVerdict, "t", 0));
  bus.flush();
  EXPECT_EQ(n.load(), 2);
  bus.unsubscribe(bad);
}
