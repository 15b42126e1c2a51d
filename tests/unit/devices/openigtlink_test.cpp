// OpenIGTLink: CRC-64 check value, header and IMAGE layout, the image client against the fake
// server over loopback TCP (v1 and v2 headers, CRC errors, other types, bad content, garbage,
// disconnect and reconnect).
#include <nsteer/devices/openigtlink.hpp>

#include <gtest/gtest.h>

#include <nsteer/devices/bytes.hpp>
#include <nsteer/fakes/fake_igtl_server.hpp>

#include "poll_until.hpp"

namespace nsteer::devices::igtl {
namespace {

using test::poll_until;

TEST(IgtlCodec, Crc64IsEcma182) {
  const std::string check = "123456789";
  EXPECT_EQ(crc64(std::span(reinterpret_cast<const std::uint8_t*>(check.data()), check.size())),
            0x6C40DF5F0B497347ull);  // CRC-64/ECMA-182 check value
  EXPECT_EQ(crc64({}), 0u);
}

TEST(IgtlCodec, HeaderLayoutAndValidation) {
  Header h;
  h.type = "IMAGE";
  h.device_name = "Image_Reference";
  h.timestamp = to_igtl_timestamp(1700000000.25);
  h.body_size = 0x0102;
  h.crc = 0xAABBCCDDEEFF0011ull;
  const auto b = encode_header(h);
  EXPECT_EQ(b[1], 1);
  EXPECT_EQ(b[2], 'I');
  EXPECT_EQ(b[7], 0);  // NUL padding after "IMAGE"
  EXPECT_EQ(b[14], 'I');
  EXPECT_EQ(load_be32(b.data() + 34), 1700000000u);
  EXPECT_EQ(load_be32(b.data() + 38), 0x40000000u);  // 0.25 s
  EXPECT_EQ(load_be64(b.data() + 42), 0x0102u);
  EXPECT_EQ(b[50], 0xAA);
  std::string error;
  const auto d = decode_header(b, &error);
  ASSERT_TRUE(d) << error;
  EXPECT_EQ(d->device_name, "Image_Reference");
  EXPECT_DOUBLE_EQ(from_igtl_timestamp(d->timestamp), 1700000000.25);
  auto bad = b;
  bad[1] = 7;
  EXPECT_FALSE(decode_header(bad, &error));
  bad = b;
  bad[8] = 'X';  // text after the NUL
  EXPECT_FALSE(decode_header(bad, &error));
}

TEST(IgtlCodec, ImageContentRoundTripAndConsistencyChecks) {
  const Image im = fakes::make_test_image(8, 4, 0.2f);
  const auto c = encode_image_content(im);
  ASSERT_EQ(c.size(), 72u + 32u);
  EXPECT_EQ(load_be16(c.data() + 6), 8);  // size i
  EXPECT_EQ(load_be_float(c.data() + 12), 0.2f);
  EXPECT_EQ(load_be_float(c.data() + 56), 40.0f);  // pz
  std::string error;
  const auto d = decode_image_content(c, &error);
  ASSERT_TRUE(d) << error;
  EXPECT_EQ(d->data, im.data);
  EXPECT_EQ(d->matrix, im.matrix);
  auto shorter = c;
  shorter.pop_back();
  EXPECT_FALSE(decode_image_content(shorter, &error));
  EXPECT_NE(error.find("needs 32"), std::string::npos);
  auto bad_type = c;
  bad_type[3] = 9;
  EXPECT_FALSE(decode_image_content(bad_type, &error));
  EXPECT_FALSE(decode_image_content(std::span(c).first(40), &error));
}

struct Harness {
  fakes::FakeIgtlServer server;
  ImageClient client;
  std::vector<ReceivedImage> images;
  std::vector<Event> events;
  PollResult last;
  explicit Harness(std::string device = {}) : client(config(server.port(), std::move(device))) {}
  static ClientConfig config(std::uint16_t port, std::string device) {
    ClientConfig c;
    c.port = port;
    c.device_name = std::move(device);
    c.silence_timeout = 100'000'000;
    c.reconnect_period = 20'000'000;
    c.max_body_size = 1 << 20;
    return c;
  }
  PollResult poll(std::int64_t now) {
    last = client.poll(now);
    for (auto& i : last.images) images.push_back(i);
    for (auto& e : last.events) events.push_back(e);
    return last;
  }
  bool connect() {
    client.start(fakes::steady_ns());
    return poll_until([&](auto now) { return poll(now).connected && server.client_connected(); });
  }
  bool saw(const std::string& part) const {
    for (const auto& e : events)
      if (e.text.find(part) != std::string::npos) return true;
    return false;
  }
};

TEST(IgtlImageClient, ReceivesImagesWithVersion1And2Headers) {
  Harness h;
  ASSERT_TRUE(h.connect());
  const Image im = fakes::make_test_image(64, 48, 0.1f);
  h.server.send_image(im, "Image_Reference", 1700000000.5, 1);
  h.server.send_image(im, "Image_Reference", 1700000000.6, 2);
  ASSERT_TRUE(poll_until([&](auto now) {
    h.poll(now);
    return h.images.size() == 2;
  }));
  EXPECT_EQ(h.images[0].image.data, im.data);
  EXPECT_EQ(h.images[0].image.size[0], 64);
  EXPECT_EQ(h.images[0].device_name, "Image_Reference");
  EXPECT_NEAR(h.images[0].timestamp, 1700000000.5, 1e-6);
  EXPECT_EQ(h.images[1].image.data, im.data);
  EXPECT_NEAR(h.images[1].timestamp, 1700000000.6, 1e-6);
}

TEST(IgtlImageClient, DropsCrcErrorsOtherTypesOtherDevicesAndBadContent) {
  Harness h("Image_Reference");
  ASSERT_TRUE(h.connect());
  const Image im = fakes::make_test_image(16, 16, 0.1f);
  h.server.send_image(im, "Image_Reference", 1.0, 1, /*corrupt_crc=*/true);
  h.server.send_image(im, "Other_Probe", 2.0);
  // A STATUS message (not an image) with a correct CRC: skipped.
  Header status;
  status.type = "STATUS";
  status.device_name = "Image_Reference";
  std::vector<std::uint8_t> body(30, 0);
  status.body_size = body.size();
  status.crc = crc64(body);
  const auto status_header = encode_header(status);
  std::vector<std::uint8_t> bytes(status_header.begin(), status_header.end());
  bytes.insert(bytes.end(), body.begin(), body.end());
  h.server.send_raw(bytes);
  // An IMAGE whose pixel count does not match its header.
  Image broken = im;
  broken.data.resize(10);
  h.server.send_image(broken, "Image_Reference", 3.0);
  h.server.send_image(im, "Image_Reference", 4.0);
  ASSERT_TRUE(poll_until([&](auto now) {
    h.poll(now);
    return !h.images.empty();
  }));
  ASSERT_EQ(h.images.size(), 1u);
  EXPECT_DOUBLE_EQ(h.images[0].timestamp, 4.0);
  EXPECT_EQ(h.client.crc_errors(), 1u);
  EXPECT_EQ(h.client.malformed(), 1u);
  EXPECT_EQ(h.client.other_device_images(), 1u);
  EXPECT_EQ(h.client.last_other_device(), "Other_Probe");
  EXPECT_TRUE(h.saw("body CRC mismatch"));
  EXPECT_TRUE(h.saw("pixel data of 10 bytes"));
  EXPECT_TRUE(h.last.connected);
}

TEST(IgtlImageClient, GarbageOrOversizedHeadersDropTheConnectionWhichIsRemade) {
  Harness h;
  ASSERT_TRUE(h.connect());
  h.server.send_raw(std::vector<std::uint8_t>(100, 0xEE));
  ASSERT_TRUE(poll_until([&](auto now) { return !h.poll(now).connected; }));
  EXPECT_TRUE(h.saw("framing lost"));
  ASSERT_TRUE(poll_until([&](auto now) { return h.poll(now).connected && h.server.client_connected(); }));
  Header huge;
  huge.type = "IMAGE";
  huge.body_size = 1ull << 40;
  const auto hb = encode_header(huge);
  h.server.send_raw(std::vector<std::uint8_t>(hb.begin(), hb.end()));
  ASSERT_TRUE(poll_until([&](auto now) { return !h.poll(now).connected; }));
  EXPECT_TRUE(h.saw("above max_body_size"));
  EXPECT_EQ(h.client.framing_errors(), 2u);
  ASSERT_TRUE(poll_until([&](auto now) { return h.poll(now).connected && h.server.client_connected(); }));
  h.server.send_image(fakes::make_test_image(8, 8, 0.1f), "x", 5.0);
  ASSERT_TRUE(poll_until([&](auto now) {
    h.poll(now);
    return !h.images.empty();
  }));
  EXPECT_GE(h.server.connections(), 3);
}

TEST(IgtlImageClient, DisconnectAndSilenceAreReportedAndTheClientReconnects) {
  Harness h;
  ASSERT_TRUE(h.connect());
  h.server.drop_connection();
  ASSERT_TRUE(poll_until([&](auto now) { return !h.poll(now).connected; }));
  EXPECT_FALSE(h.last.reason.empty());
  ASSERT_TRUE(poll_until([&](auto now) { return h.poll(now).connected; }));
  EXPECT_TRUE(h.saw("reconnected"));
  // No message for silence_timeout: reconnect.
  ASSERT_TRUE(poll_until([&](auto now) { return !h.poll(now).connected; }));
  EXPECT_TRUE(h.saw("no message for"));
}

TEST(IgtlImageClient, NoServerIsReportedNotThrown) {
  std::uint16_t port;
  {
    fakes::FakeIgtlServer gone;
    port = gone.port();
  }
  ImageClient client(Harness::config(port, {}));
  client.start(0);
  PollResult p;
  ASSERT_TRUE(poll_until([&](auto now) {
    p = client.poll(now);
    return !p.events.empty();
  }));
  EXPECT_FALSE(p.connected);
  EXPECT_NE(p.events[0].text.find("connect to 127.0.0.1"), std::string::npos);
}

}  // namespace
}  // namespace nsteer::devices::igtl
