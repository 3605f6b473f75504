// The page -> studio messages: what is accepted and what closes the connection.
#include <string>

#include <gtest/gtest.h>

#include "scenes/error.h"
#include "studio/messages.h"

namespace occ::studio {
namespace {

TEST(StudioMessages, ParsesEveryEventKind) {
  auto e = parse_client_message(R"({"t":"resize","w":1280,"h":720,"dpr":2})");
  EXPECT_EQ(e.kind, EventKind::Resize);
  EXPECT_EQ(e.width, 1280);
  EXPECT_FLOAT_EQ(e.pixel_ratio, 2.0f);
  e = parse_client_message(R"({"t":"down","x":3.5,"y":4,"b":2})");
  EXPECT_EQ(e.kind, EventKind::MouseDown);
  EXPECT_EQ(e.button, 1);  // DOM right -> ImGui right
  e = parse_client_message(R"({"t":"up","x":0,"y":0,"b":1})");
  EXPECT_EQ(e.button, 2);  // DOM middle -> ImGui middle
  e = parse_client_message(R"({"t":"wheel","dx":0,"dy":-1.5})");
  EXPECT_FLOAT_EQ(e.dy, -1.5f);
  e = parse_client_message(R"({"t":"key","code":"Space","down":true,"shift":true})");
  EXPECT_EQ(e.key, "Space");
  EXPECT_TRUE(e.down && e.shift && !e.ctrl);
  e = parse_client_message(R"({"t":"text","s":"é"})");
  EXPECT_EQ(e.text, "é");
  EXPECT_EQ(parse_client_message(R"({"t":"leave"})").kind, EventKind::Leave);
  // The pixel ratio is clamped, not refused.
  EXPECT_FLOAT_EQ(parse_client_message(R"({"t":"resize","w":1,"h":1,"dpr":9})").pixel_ratio, 4.0f);
}

TEST(StudioMessages, RejectsMalformedMessages) {
  for (const char* bad :
       {"", "{", "[]", "42", R"({"x":1})", R"({"t":7})", R"({"t":"jump"})",
        R"({"t":"move","x":"1","y":2})", R"({"t":"move","x":1})", R"({"t":"move","x":1e300,"y":0})",
        R"({"t":"resize","w":0,"h":10,"dpr":1})", R"({"t":"resize","w":100000,"h":10,"dpr":1})",
        R"({"t":"key","code":"A","down":1})", R"({"t":"text","s":5})"}) {
    EXPECT_THROW(parse_client_message(bad), Error) << bad;
  }
  const std::string long_text = R"({"t":"text","s":")" + std::string(300, 'a') + "\"}";
  EXPECT_THROW(parse_client_message(long_text), Error);
  const std::string huge(kMaxClientMessageBytes + 1, ' ');
  EXPECT_THROW(parse_client_message(huge), Error);
}

}  // namespace
}  // namespace occ::studio
