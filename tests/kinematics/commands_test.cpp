#include <gtest/gtest.h>

#include "tests/support/run_command.hpp"

using startle::test::run_startle;

TEST(KinematicsCommands, EvalIkPrintsExactlyTheIssuesKeys) {
  const auto r = run_startle({"eval", "ik", "--n", "400", "--seed", "3", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.last_json();
  ASSERT_EQ(j.size(), 5u) << j.dump();
  EXPECT_LE(j.at("fk_fixture_max_err_mm").get<double>(), 0.01);
  EXPECT_LE(j.at("roundtrip_max_dir_err_deg").get<double>(), 0.01);
  EXPECT_EQ(j.at("limit_violations").get<int>(), 0);
  EXPECT_EQ(j.at("self_collisions").get<int>(), 0);
  EXPECT_LE(j.at("reachable_max_dir_err_deg").get<double>(), 1.0);
  EXPECT_EQ(run_startle({"eval", "ik", "--n", "0", "--json"}).exit_code, 2);
}

TEST(KinematicsCommands, BenchKinematicsPrintsTheMedian) {
  const auto r = run_startle({"bench", "kinematics", "--repeats", "3", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.last_json();
  ASSERT_EQ(j.size(), 1u) << j.dump();
  EXPECT_GT(j.at("ms_per_5s_trajectory_median").get<double>(), 0.0);
}
