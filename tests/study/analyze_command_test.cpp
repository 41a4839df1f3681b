// `startle analyze`: the JSON contract, item selection, and clear failures on bad CSV.
#include <gtest/gtest.h>

#include <fstream>

#include "core/study/csv_table.hpp"
#include "core/study/group_comparison.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/test_env.hpp"

namespace st = startle::study;
using startle::test::run_startle;

namespace {

std::filesystem::path write_file(const std::string& name, const std::string& text) {
  const auto path = startle::test::scratch_dir("analyze-" + name) / (name + ".csv");
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

}  // namespace

TEST(Csv, QuotesCrlfBomAndBlankLines) {
  auto t = st::parse_csv("\xEF\xBB\xBFname,\"note, with comma\",x\r\n\"a \"\"b\"\"\", \" padded \" , 3 \r\n\r\nc,\"multi\nline\",4\n");
  ASSERT_EQ(t.header.size(), 3u);
  EXPECT_EQ(t.header[1], "note, with comma");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0][0], "a \"b\"");
  EXPECT_EQ(t.rows[0][1], " padded ");
  EXPECT_EQ(t.rows[0][2], "3");
  EXPECT_EQ(t.rows[1][1], "multi\nline");
  EXPECT_EQ(t.row_lines[1], 4u);
  EXPECT_EQ(st::csv_escape("a,b"), "\"a,b\"");
  EXPECT_EQ(st::csv_escape("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(st::csv_escape("plain"), "plain");
}

TEST(Csv, MalformedInputIsRejectedWithTheLine) {
  auto message = [](const std::string& text) {
    try {
      st::parse_csv(text);
    } catch (const st::CsvError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("a,b\n1,2,3\n").find("line 2"), std::string::npos);
  EXPECT_NE(message("a,b\n1,\"open\n").find("unterminated"), std::string::npos);
  EXPECT_NE(message("a,a\n1,2\n").find("duplicate"), std::string::npos);
  EXPECT_NE(message("a,,b\n").find("no name"), std::string::npos);
  EXPECT_NE(message("").find("empty"), std::string::npos);
  EXPECT_NE(message("a,b\n1,x\"y\n").find("quote"), std::string::npos);
  EXPECT_NE(message("a,b\n\"1\"x,2\n").find("closing quote"), std::string::npos);
  EXPECT_NE(message(std::string("a,b\n1,\0\n", 8)).find("NUL"), std::string::npos);
  st::CsvLimits small;
  small.max_bytes = 10;
  EXPECT_THROW(st::parse_csv("a,b,c,d,e,f\n", small), st::CsvError);
  EXPECT_THROW(st::parse_number_cell("3x"), st::CsvError);
  EXPECT_THROW(st::parse_number_cell("nan"), st::CsvError);
  EXPECT_THROW(st::parse_number_cell("1e999"), st::CsvError);
  EXPECT_EQ(st::parse_number_cell("-2.5e1"), -25.0);
  EXPECT_FALSE(st::parse_number_cell("").has_value());
}

TEST(GroupedData, ItemsAreNumericNonIdColumns) {
  auto t = st::parse_csv("participant,group,comment,Q1,Q2\n1,e,nice,4,\n2,n,,3,2\n3,e,\"ok, fine\",5,1\n");
  auto d = st::grouped_data_from_csv(t, "group");
  EXPECT_EQ(d.items, (std::vector<std::string>{"Q1", "Q2"}));
  EXPECT_EQ(st::group_labels(d), (std::vector<std::string>{"e", "n"}));
  EXPECT_FALSE(d.values[0][1].has_value());  // empty cell = not answered
  EXPECT_EQ(st::item_values(d, 0, "e"), (std::vector<double>{4, 5}));
  EXPECT_THROW(st::grouped_data_from_csv(t, "missing"), st::CsvError);
  EXPECT_THROW(st::grouped_data_from_csv(t, "group", {"comment"}), st::CsvError);  // not numeric
  EXPECT_THROW(st::grouped_data_from_csv(t, "group", {"Q1", "Q1"}), st::CsvError);
  EXPECT_THROW(st::grouped_data_from_csv(st::parse_csv("group,Q1\n,3\n"), "group"), st::CsvError);
  EXPECT_THROW(st::grouped_data_from_csv(st::parse_csv("group,Q1\n"), "group"), st::CsvError);
  auto c = st::compare_groups(d, "e", "n");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_FALSE(c[0].student.has_value());  // group n has one answer: no t-test
  EXPECT_TRUE(c[0].mann_whitney.has_value());
  EXPECT_FALSE(c[1].mann_whitney.has_value() && c[1].student.has_value());
  EXPECT_THROW(st::compare_groups(d, "e", "x"), std::invalid_argument);
}

TEST(AnalyzeCommand, JsonHasTheIssueKeys) {
  const auto csv = write_file("keys", "participant,group,Q1,Q2,age\n"
                                      "1,expert,4,2,30\n2,expert,5,1,41\n3,expert,4,2,25\n"
                                      "4,novice,2,4,33\n5,novice,3,5,52\n6,novice,1,4,19\n7,novice,2,3,28\n");
  auto r = run_startle({"analyze", "--csv", csv.string(), "--group", "group", "--items", "Q1,Q2", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = r.last_json();
  ASSERT_EQ(j.size(), 1u);
  ASSERT_EQ(j["items"].size(), 2u);
  const auto& q1 = j["items"]["Q1"];
  for (const char* key : {"groups", "student", "welch", "mann_whitney", "cohen_d"}) EXPECT_TRUE(q1.contains(key)) << key;
  EXPECT_EQ(q1.size(), 5u);
  for (const char* key : {"t", "df", "p"}) {
    EXPECT_TRUE(q1["student"][key].is_number()) << key;
    EXPECT_TRUE(q1["welch"][key].is_number()) << key;
  }
  EXPECT_EQ(q1["mann_whitney"].size(), 2u);
  EXPECT_DOUBLE_EQ(q1["mann_whitney"]["u"].get<double>(), 12.0);  // every expert answer beats every novice one
  const auto& e = q1["groups"]["expert"];
  EXPECT_EQ(e["n"], 3);
  for (const char* key : {"mean", "sd", "median", "iqr"}) EXPECT_TRUE(e.contains(key)) << key;
  EXPECT_NEAR(e["mean"].get<double>(), 13.0 / 3, 1e-12);
  EXPECT_DOUBLE_EQ(q1["groups"]["novice"]["median"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(q1["student"]["df"].get<double>(), 5);

  // Without --items: every numeric column but the id and group columns (here also `age`).
  auto all = run_startle({"analyze", "--csv", csv.string(), "--group", "group", "--json"});
  ASSERT_EQ(all.exit_code, 0) << all.err;
  EXPECT_EQ(all.last_json()["items"].size(), 3u);
  EXPECT_FALSE(all.last_json()["items"].contains("participant"));
  // Choosing the order flips the sign.
  auto flipped = run_startle({"analyze", "--csv", csv.string(), "--group", "group", "--items", "Q1", "--groups", "novice,expert", "--json"});
  ASSERT_EQ(flipped.exit_code, 0) << flipped.err;
  EXPECT_NEAR(flipped.last_json()["items"]["Q1"]["student"]["t"].get<double>(), -q1["student"]["t"].get<double>(), 1e-12);
  // The human-readable form is a table.
  auto text = run_startle({"analyze", "--csv", csv.string(), "--group", "group"});
  EXPECT_EQ(text.exit_code, 0);
  EXPECT_NE(text.out.find("expert mean (SD)"), std::string::npos);
}

TEST(AnalyzeCommand, BadInputFailsClearly) {
  const auto ragged = write_file("ragged", "group,Q1\nexpert,3\nnovice,2,9\n");
  auto r = run_startle({"analyze", "--csv", ragged.string(), "--group", "group", "--json"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("line 3"), std::string::npos) << r.err;

  const auto text = write_file("text", "group,Q1\nexpert,3\nnovice,lots\n");
  r = run_startle({"analyze", "--csv", text.string(), "--group", "group", "--items", "Q1", "--json"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("'lots' is not a number"), std::string::npos) << r.err;

  const auto three = write_file("three", "group,Q1\na,3\nb,2\nc,1\n");
  r = run_startle({"analyze", "--csv", three.string(), "--group", "group", "--json"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("3 groups"), std::string::npos) << r.err;

  r = run_startle({"analyze", "--csv", three.string(), "--group", "nope", "--json"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("'nope'"), std::string::npos) << r.err;

  r = run_startle({"analyze", "--csv", "/nonexistent/x.csv", "--group", "g", "--json"});
  EXPECT_NE(r.exit_code, 0);
  r = run_startle({"analyze", "--csv", three.string(), "--group", "group", "--groups", "a", "--json"});
  EXPECT_EQ(r.exit_code, 2);
}
