// The binary frame message layout, Range parsing, query parsing and multipart parsing.
#include <gtest/gtest.h>

#include "server/api/request_body.hpp"
#include "server/http/file_response.hpp"
#include "server/http/http_util.hpp"
#include "server/ws/frame_header.hpp"

namespace startle::server {
namespace {

TEST(FrameHeader, RoundTripsAndHasTheDocumentedLayout) {
  FrameHeader h{123456789012ull, 3.25, -17.5f, 2, "t-abc"};
  const std::string jpeg = "\xff\xd8 jpeg bytes \xff\xd9";
  const auto m = encode_frame(h, jpeg);
  ASSERT_EQ(m.size(), kFrameFixedHeader + 5 + jpeg.size());
  EXPECT_EQ(m.substr(0, 4), "STFR");
  EXPECT_EQ(static_cast<unsigned char>(m[6]), kFrameFixedHeader + 5);  // header_len, little-endian
  EXPECT_EQ(m.substr(kFrameFixedHeader, 5), "t-abc");
  const auto d = decode_frame(m);
  EXPECT_EQ(d.header.frame_id, h.frame_id);
  EXPECT_DOUBLE_EQ(d.header.t, 3.25);
  EXPECT_FLOAT_EQ(d.header.head_yaw_deg, -17.5f);
  EXPECT_EQ(d.header.view, 2);
  EXPECT_EQ(d.header.trial_id, "t-abc");
  EXPECT_EQ(d.jpeg, jpeg);
}

TEST(FrameHeader, RejectsMalformedMessages) {
  const auto good = encode_frame(FrameHeader{1, 0, 0, -1, ""}, "abc");
  EXPECT_THROW(decode_frame(good.substr(0, 10)), FrameDecodeError);
  EXPECT_THROW(decode_frame(good.substr(0, good.size() - 1)), FrameDecodeError);
  EXPECT_THROW(decode_frame(good + "x"), FrameDecodeError);
  std::string bad_magic = good;
  bad_magic[0] = 'X';
  EXPECT_THROW(decode_frame(bad_magic), FrameDecodeError);
  std::string bad_len = good;
  bad_len[6] = 99;
  EXPECT_THROW(decode_frame(bad_len), FrameDecodeError);
}

TEST(Range, ParsesSingleRangesAndRefusesTheRest) {
  auto r = parse_range("bytes=0-9", 100);
  EXPECT_EQ(r.first, 0u);
  EXPECT_EQ(r.last, 9u);
  r = parse_range("bytes=90-", 100);
  EXPECT_EQ(r.first, 90u);
  EXPECT_EQ(r.last, 99u);
  r = parse_range("bytes=-10", 100);
  EXPECT_EQ(r.first, 90u);
  r = parse_range("bytes=-1000", 100);
  EXPECT_EQ(r.first, 0u);
  r = parse_range("bytes=50-5000", 100);
  EXPECT_EQ(r.last, 99u);
  for (const char* bad : {"bytes=100-", "bytes=5-2", "items=0-1", "bytes=0-1,2-3", "bytes=x-1", "bytes=-0", "bytes=",
                          "bytes=1", "bytes=99999999999999999999-"})
    EXPECT_THROW(parse_range(bad, 100), HttpError) << bad;
}

TEST(Query, DecodesAndRejectsMalformedEscapes) {
  auto q = parse_query("a=1&b=x%20y&c=p+q&flag");
  EXPECT_EQ(q["a"], "1");
  EXPECT_EQ(q["b"], "x y");
  EXPECT_EQ(q["c"], "p q");
  EXPECT_EQ(q["flag"], "");
  EXPECT_THROW(parse_query("a=%zz"), HttpError);
  EXPECT_THROW(parse_query("a=%4"), HttpError);
  EXPECT_EQ(*percent_decode("%2e%2E%2f"), "../");
}

Request multipart_request(const std::string& body, const std::string& boundary = "BOUND") {
  Request req{http::verb::post, "/x", 11};
  req.set(http::field::content_type, "multipart/form-data; boundary=" + boundary);
  req.body() = body;
  return req;
}

TEST(Multipart, ParsesFieldsAndFiles) {
  const std::string body =
      "--BOUND\r\nContent-Disposition: form-data; name=\"azimuth_deg\"\r\n\r\n-30\r\n"
      "--BOUND\r\nContent-Disposition: form-data; name=\"sound\"; filename=\"a.wav\"\r\nContent-Type: audio/wav\r\n\r\n"
      "RIFF\r\n--not-the-boundary\r\n\r\n--BOUND--\r\n";
  const auto parts = multipart_body(multipart_request(body));
  ASSERT_EQ(parts.size(), 2u);
  EXPECT_EQ(parts[0].name, "azimuth_deg");
  EXPECT_EQ(parts[0].data, "-30");
  EXPECT_EQ(parts[1].name, "sound");
  EXPECT_EQ(parts[1].filename, "a.wav");
  EXPECT_EQ(parts[1].content_type, "audio/wav");
  EXPECT_EQ(parts[1].data, "RIFF\r\n--not-the-boundary\r\n");
}

TEST(Multipart, RejectsMalformedBodies) {
  EXPECT_THROW(multipart_body(multipart_request("no boundary at all")), HttpError);
  EXPECT_THROW(multipart_body(multipart_request("--BOUND\r\nContent-Disposition: form-data; name=\"a\"\r\n\r\nunterminated")),
               HttpError);
  EXPECT_THROW(multipart_body(multipart_request("--BOUND\r\nbroken header\r\n\r\nx\r\n--BOUND--")), HttpError);
  EXPECT_THROW(multipart_body(multipart_request("--BOUND\r\nContent-Disposition: form-data\r\n\r\nx\r\n--BOUND--")), HttpError);
  Request json_req{http::verb::post, "/x", 11};
  json_req.set(http::field::content_type, "application/json");
  try {
    multipart_body(json_req);
    FAIL();
  } catch (const HttpError& e) {
    EXPECT_EQ(e.status, http::status::unsupported_media_type);
  }
}

TEST(JsonBody, ChecksTypeAndShape) {
  Request req{http::verb::post, "/x", 11};
  req.set(http::field::content_type, "application/json; charset=utf-8");
  req.body() = R"({"a": 1})";
  EXPECT_EQ(json_body(req)["a"], 1);
  req.body() = "[1]";
  EXPECT_THROW(json_body(req), HttpError);
  req.body() = "{";
  EXPECT_THROW(json_body(req), HttpError);
  req.body() = "";
  EXPECT_TRUE(json_body(req, true).empty());
  EXPECT_THROW(required_string(nlohmann::json{{"a", 1}}, "a"), HttpError);
  EXPECT_THROW(optional_number(nlohmann::json{{"a", 5}}, "a", 0, 1), HttpError);
  EXPECT_EQ(*optional_integer(nlohmann::json{{"a", 5}}, "a", 0, 10), 5);
}

}  // namespace
}  // namespace startle::server
