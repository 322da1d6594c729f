// The reply parsers of the actuator text protocol on good replies and on the bad ones the fuzz
// target (native/fuzz/fuzz_protocol.cpp) found or could find: each refused with a reason, none
// taken for something it is not, nothing thrown.
#include "control/protocol_replies.hpp"

#include <gtest/gtest.h>

#include <string>

namespace semtwin::control {
namespace {

TEST(ProtocolReplies, ParsesStatus) {
  const StatusReply r = parse_status_reply("STATUS X MOVING -120", "X");
  ASSERT_EQ(r.error, "");
  EXPECT_EQ(r.status.state, MotionState::moving);
  EXPECT_EQ(r.status.counted_steps, -120);
  EXPECT_EQ(r.status.message, "");
  const StatusReply f = parse_status_reply("STATUS Z FAULT 7 end switch  hit", "Z");
  ASSERT_EQ(f.error, "");
  EXPECT_EQ(f.status.state, MotionState::fault);
  EXPECT_EQ(f.status.message, "end switch  hit");
  EXPECT_EQ(parse_status_reply("STATUS X DONE 9223372036854775807", "X").status.counted_steps, 9223372036854775807LL);
}

// Counts std::stoll used to take in part ("12abc" as 12, "5-" as 5) or throw a standard exception
// for ("-", "--5", "1-2", 20 digits): found by fuzz_protocol, corpus files regression_count_*.
TEST(ProtocolReplies, RefusesCountsThatAreNotWholeNumbers) {
  for (const char* count : {"-", "--5", "1-2", "5-", "12abc", "+5", "99999999999999999999", "-9223372036854775809", ""}) {
    const StatusReply r = parse_status_reply(std::string("STATUS X IDLE ") + count, "X");
    EXPECT_NE(r.error.find("the step count is not a whole number"), std::string::npos) << count << ": " << r.error;
  }
}

TEST(ProtocolReplies, RefusesOtherChannelsAndStates) {
  EXPECT_NE(parse_status_reply("STATUS Y IDLE 0", "X").error.find("expected 'STATUS X <state> <steps>'"), std::string::npos);
  EXPECT_NE(parse_status_reply("STATUS X WOBBLY twelve", "X").error.find("unknown state 'WOBBLY'"), std::string::npos);
  EXPECT_NE(parse_status_reply("", "X").error, "");
  EXPECT_NE(parse_status_reply("STATUS", "X").error, "");
  EXPECT_NE(parse_status_reply("STATUS X", "X").error, "");
}

// Bytes outside printable ASCII reach error messages and the fault message escaped (as \xNN): a
// controller's garbage once went into them raw, invalid UTF-8 that Python cannot decode.
TEST(ProtocolReplies, EscapesWhatIsNotPrintable) {
  const StatusReply r = parse_status_reply(std::string("STATUS X FAULT 3 motor \xff\x01hot"), "X");
  ASSERT_EQ(r.error, "");
  EXPECT_EQ(r.status.message, "motor \\xff\\x01hot");
  const StatusReply bad = parse_status_reply(std::string("STATUS X \xc3\x28 1"), "X");
  EXPECT_NE(bad.error.find("\\xc3("), std::string::npos) << bad.error;
  EXPECT_LE(printable_reply(std::string(5000, 'A')).size(), 203u);
}

// "HELLO 12" is not version 1 (it used to be taken for it, with "2 ..." the controller's name).
TEST(ProtocolReplies, GreetingIsVersionOneExactly) {
  EXPECT_EQ(parse_hello_reply("HELLO 1 piezo rack").controller, "piezo rack");
  EXPECT_EQ(parse_hello_reply("HELLO 1").error, "");
  EXPECT_NE(parse_hello_reply("HELLO 12 x").error.find("expected 'HELLO 1 <name>'"), std::string::npos);
  EXPECT_NE(parse_hello_reply("HELLO").error, "");
  EXPECT_NE(parse_hello_reply("hello 1").error, "");
}

// A refusal is "ERR" or "ERR <reason>"; "ERROR 5" is a malformed reply, not a refusal "OR 5".
TEST(ProtocolReplies, RefusalIsTheErrWord) {
  std::string reason;
  ASSERT_TRUE(is_refusal("ERR emergency stop engaged", &reason));
  EXPECT_EQ(reason, "emergency stop engaged");
  ASSERT_TRUE(is_refusal("ERR", &reason));
  EXPECT_EQ(reason, "(no reason given)");
  EXPECT_FALSE(is_refusal("ERROR 5", &reason));
  EXPECT_FALSE(is_refusal("OK", &reason));
}

}  // namespace
}  // namespace semtwin::control
