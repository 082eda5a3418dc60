#include <google/protobuf/descriptor.pb.h>
#include <gtest/gtest.h>
#include <websocketpp/base64/base64.hpp>

#include <cstring>

#include "core/common/error.h"
#include "core/common/options.h"
#include "foxglove/schemas.pb.h"
#include "tools/foxglove/bridge_options.h"
#include "tools/foxglove/scene_encoding.h"
#include "tools/foxglove/ws_protocol.h"

namespace edgecarve::foxglove {
namespace {

// Two triangles sharing an edge, at heights 0 and 10 m.
ChangedMesh Square() {
  ChangedMesh mesh;
  mesh.id = "r1-c7";
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 10}, {0, 1, 10}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  return mesh;
}

TEST(FoxgloveEncoding, SceneUpdateCarriesEachMeshAsAnIndexedTriangleList) {
  const ChangedMesh square = Square();
  ChangedMesh live;
  live.id = "live";
  live.vertices = {{5, 5, 1}, {6, 5, 1}, {5, 6, 1}};
  live.triangles = {{0, 1, 2}};
  MeshStyle style;
  style.height_min_m = 0;
  style.height_max_m = 10;
  const std::string bytes = EncodeSceneUpdate({&square, &live}, 1'500'000'123, 42, style, true);
  ::foxglove::SceneUpdate update;
  ASSERT_TRUE(update.ParseFromString(bytes));
  ASSERT_EQ(update.deletions_size(), 1);
  EXPECT_EQ(update.deletions(0).type(), ::foxglove::SceneEntityDeletion::ALL);
  ASSERT_EQ(update.entities_size(), 2);
  const ::foxglove::SceneEntity& entity = update.entities(0);
  EXPECT_EQ(entity.id(), "r1-c7");
  EXPECT_EQ(entity.frame_id(), "world");
  EXPECT_EQ(entity.timestamp().seconds(), 1);
  EXPECT_EQ(entity.timestamp().nanos(), 500'000'123);
  ASSERT_EQ(entity.metadata_size(), 2);
  EXPECT_EQ(entity.metadata(0).key(), "map_version");
  EXPECT_EQ(entity.metadata(0).value(), "42");
  ASSERT_EQ(entity.triangles_size(), 1);
  const ::foxglove::TriangleListPrimitive& list = entity.triangles(0);
  ASSERT_EQ(list.points_size(), 4);
  ASSERT_EQ(list.colors_size(), 4);
  ASSERT_EQ(list.indices_size(), 6);
  EXPECT_EQ(list.indices(4), 2U);
  EXPECT_DOUBLE_EQ(list.points(2).z(), 10.0);
  EXPECT_DOUBLE_EQ(list.pose().orientation().w(), 1.0);
  // The height ramp: blue at the bottom, red at the top.
  EXPECT_GE(list.colors(0).b(), 0.5);
  EXPECT_LT(list.colors(0).r(), 0.1);
  EXPECT_GE(list.colors(2).r(), 0.5);
  EXPECT_LT(list.colors(2).b(), 0.1);
  EXPECT_DOUBLE_EQ(list.colors(1).a(), 1.0);
  EXPECT_EQ(update.entities(1).id(), "live");
}

TEST(FoxgloveEncoding, NormalColouringIsFlatPerTriangle) {
  const ChangedMesh square = Square();
  MeshStyle style;
  style.color = MeshColor::kNormal;
  ::foxglove::SceneUpdate update;
  ASSERT_TRUE(update.ParseFromString(EncodeSceneUpdate({&square}, 0, 1, style, false)));
  EXPECT_EQ(update.deletions_size(), 0);
  const auto& list = update.entities(0).triangles(0);
  EXPECT_EQ(list.points_size(), 6);  // three per triangle, no indices
  EXPECT_EQ(list.indices_size(), 0);
  EXPECT_DOUBLE_EQ(list.colors(0).r(), list.colors(2).r());  // one colour per face
}

TEST(FoxgloveEncoding, TransformPosesAndLog) {
  ReplyPose pose;
  pose.time_ns = 3'000'000'007;
  pose.position = {1, 2, 3};
  pose.rotation_xyzw = {0, 0, 0.6, 0.8};
  ::foxglove::FrameTransform transform;
  ASSERT_TRUE(transform.ParseFromString(EncodeFrameTransform(pose)));
  EXPECT_EQ(transform.parent_frame_id(), "world");
  EXPECT_EQ(transform.child_frame_id(), "camera");
  EXPECT_DOUBLE_EQ(transform.translation().y(), 2.0);
  EXPECT_DOUBLE_EQ(transform.rotation().w(), 0.8);
  EXPECT_EQ(transform.timestamp().nanos(), 7);
  ::foxglove::PosesInFrame poses;
  ASSERT_TRUE(poses.ParseFromString(EncodePosesInFrame({pose, pose}, 5)));
  EXPECT_EQ(poses.poses_size(), 2);
  EXPECT_EQ(poses.frame_id(), "world");
  ::foxglove::CompressedImage image;
  ASSERT_TRUE(image.ParseFromString(EncodeCompressedImage(11, std::string("\xff\xd8\xff", 3))));
  EXPECT_EQ(image.format(), "jpeg");
  EXPECT_EQ(image.frame_id(), "camera");
  EXPECT_EQ(image.data().size(), 3U);
  ::foxglove::Log log;
  ASSERT_TRUE(log.ParseFromString(EncodeLog(9, 4, "bridge", "daemon lost")));
  EXPECT_EQ(log.level(), ::foxglove::Log::ERROR);
  EXPECT_EQ(log.message(), "daemon lost");
}

TEST(FoxgloveEncoding, AdvertisedSchemaIsAFileDescriptorSetWithItsImports) {
  const std::string set_bytes = websocketpp::base64_decode(SchemaBase64("foxglove.SceneUpdate"));
  google::protobuf::FileDescriptorSet set;
  ASSERT_TRUE(set.ParseFromString(set_bytes));
  bool has_timestamp = false, has_scene_update = false;
  for (const auto& file : set.file()) {
    has_timestamp |= file.name() == "google/protobuf/timestamp.proto";
    for (const auto& message : file.message_type()) {
      has_scene_update |= file.package() == "foxglove" && message.name() == "SceneUpdate";
    }
  }
  EXPECT_TRUE(has_timestamp);
  EXPECT_TRUE(has_scene_update);
  EXPECT_EQ(set.file(set.file_size() - 1).name(), "foxglove/schemas.proto");  // imports first
  EXPECT_THROW(SchemaBase64("foxglove.NoSuchThing"), std::invalid_argument);
  EXPECT_EQ(Base64("ab"), "YWI=");
}

TEST(FoxgloveProtocol, MessageDataFrameLayout) {
  const std::string frame = MessageDataFrame(0x01020304, 0x1122334455667788ULL, "xyz");
  ASSERT_EQ(frame.size(), 16U);
  EXPECT_EQ(frame[0], 1);
  std::uint32_t id = 0;
  std::uint64_t time = 0;
  std::memcpy(&id, frame.data() + 1, 4);
  std::memcpy(&time, frame.data() + 5, 8);
  EXPECT_EQ(id, 0x01020304U);
  EXPECT_EQ(static_cast<unsigned char>(frame[1]), 0x04);  // little endian
  EXPECT_EQ(time, 0x1122334455667788ULL);
  EXPECT_EQ(frame.substr(13), "xyz");
}

TEST(FoxgloveProtocol, ServerMessagesAreTheSpecsJson) {
  const auto info = nlohmann::json::parse(ServerInfoJson("s1"));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_TRUE(info["capabilities"].is_array());
  EXPECT_EQ(info["sessionId"], "s1");
  const auto advertise = nlohmann::json::parse(
      AdvertiseJson({{7, "/tf", "protobuf", "foxglove.FrameTransform", "QUJD", "protobuf"}}));
  EXPECT_EQ(advertise["op"], "advertise");
  ASSERT_EQ(advertise["channels"].size(), 1U);
  EXPECT_EQ(advertise["channels"][0]["id"], 7);
  EXPECT_EQ(advertise["channels"][0]["schemaName"], "foxglove.FrameTransform");
  EXPECT_EQ(advertise["channels"][0]["schemaEncoding"], "protobuf");
  EXPECT_EQ(nlohmann::json::parse(StatusJson(2, "bad"))["level"], 2);
}

TEST(FoxgloveProtocol, ClientRequestsParseAndGarbageIsRejected) {
  const ClientRequest subscribe = ParseClientText(
      R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":1},{"id":5,"channelId":3}]})");
  ASSERT_TRUE(std::holds_alternative<Subscribe>(subscribe));
  EXPECT_EQ(std::get<Subscribe>(subscribe).subscriptions.size(), 2U);
  EXPECT_EQ(std::get<Subscribe>(subscribe).subscriptions[1].second, 3U);
  const ClientRequest unsubscribe =
      ParseClientText(R"({"op":"unsubscribe","subscriptionIds":[5]})");
  ASSERT_TRUE(std::holds_alternative<Unsubscribe>(unsubscribe));
  EXPECT_EQ(std::get<Unsubscribe>(unsubscribe).subscription_ids[0], 5U);
  EXPECT_TRUE(
      std::holds_alternative<Unsupported>(ParseClientText(R"({"op":"advertise","channels":[]})")));
  for (const std::string bad :
       {"", "null", "[]", "{not json", R"({"op":3})", R"({"subscriptions":[]})",
        R"({"op":"subscribe"})", R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})",
        R"({"op":"subscribe","subscriptions":[{"id":1}]})",
        R"({"op":"subscribe","subscriptions":[{"id":4294967296,"channelId":1}]})",
        R"({"op":"unsubscribe","subscriptionIds":["a"]})", "\xff\xfe"}) {
    EXPECT_THROW(ParseClientText(bad), InputError) << bad;
  }
}

TEST(FoxgloveOptions, DefaultsAreValidAndFlagsParse) {
  EXPECT_NO_THROW(BridgeOptions{}.Check());
  EXPECT_EQ(BridgeOptions{}.address, "127.0.0.1");
  EXPECT_EQ(BridgeOptions{}.port, 8765);
  BridgeOptions options;
  bool help = false;
  EXPECT_EQ(
      ParseBridgeArgs({"edgecarve-foxglove", "--address", "0.0.0.0", "--port", "9000", "--socket",
                       "/tmp/s.sock", "--color", "normal", "--height-range", "-1,5"},
                      &options, &help),
      "");
  EXPECT_EQ(options.address, "0.0.0.0");
  EXPECT_EQ(options.port, 9000);
  EXPECT_EQ(options.socket_path, "/tmp/s.sock");
  EXPECT_EQ(options.color, MeshColor::kNormal);
  EXPECT_DOUBLE_EQ(options.height_max_m, 5.0);
  auto error = [&help](const std::vector<std::string>& args) {
    BridgeOptions fresh;
    return ParseBridgeArgs(args, &fresh, &help);
  };
  EXPECT_NE(error({"x", "--port", "70000"}).find("port"), std::string::npos);
  EXPECT_NE(error({"x", "--bogus", "1"}).find("unknown"), std::string::npos);
  EXPECT_NE(error({"x", "--height-range", "5,1"}).find("height_max_m"), std::string::npos);
  EXPECT_NE(error({"x", "--port"}).find("needs a value"), std::string::npos);
  BridgeOptions bad;
  BridgeOptions small;
  small.max_queue_bytes = 100;
  EXPECT_THROW(small.Check(), OptionError);
  EXPECT_EQ(ParseBridgeArgs({"x", "--help"}, &bad, &help), "");
  EXPECT_TRUE(help);
}

}  // namespace
}  // namespace edgecarve::foxglove
