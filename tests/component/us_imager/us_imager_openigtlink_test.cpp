// us_imager's openigtlink backend: the IMAGE → UsImage conversion (igtl_image.hpp) against
// closed forms, and the node in a SimExecutor stepped with real time against the fake
// OpenIGTLink server (tests/fakes) on loopback: images, stamps, connection loss and retry,
// dropped messages, silence and bad parameters.
#include <nsteer/us_imager/igtl_image.hpp>
#include <nsteer/us_imager/us_imager_node.hpp>

#include <fstream>
#include <memory>
#include <sstream>

#include <gtest/gtest.h>

#include <nsteer/fakes/fake_igtl_server.hpp>
#include <nsteer/msgs/eigen.hpp>
#include <nsteer/msgs/types.hpp>
#include <nsteer/runtime/component.hpp>
#include <nsteer/runtime/sim_executor.hpp>

#include "../drivers/support.hpp"

namespace nsteer::us_imager {
namespace {

namespace igtl = devices::igtl;
using drivers_test::run_realtime;
using drivers_test::run_realtime_until;
using runtime::NodeState;
using runtime::Qos;
using runtime::Severity;

// A 2D uint8 image of the probe y–z plane: columns 0.2 mm along +y, rows 0.3 mm along +z,
// centre at probe (0, 1, 30) mm.
igtl::Image probe_image(std::uint16_t w, std::uint16_t h) {
  igtl::Image im = fakes::make_test_image(w, h, 0.2f);
  im.matrix = {0, 0.2f, 0, 0, 0, 0.3f, 0.5f, 0, 0, 0, 1.0f, 30.0f};
  return im;
}

igtl::Image uint16_image(std::uint16_t w, std::uint16_t h, std::uint8_t endian) {
  igtl::Image im = probe_image(w, h);
  im.scalar_type = igtl::uint16;
  im.endian = endian;
  im.data.resize(2 * std::size_t{w} * h);
  for (std::size_t i = 0; i < std::size_t{w} * h; ++i) {
    const auto value = static_cast<std::uint16_t>(((i * 7) & 0xFF) << 8 | 0x5A);  // high byte (i·7) mod 256
    im.data[2 * i + (endian == 1 ? 0 : 1)] = static_cast<std::uint8_t>(value >> 8);
    im.data[2 * i + (endian == 1 ? 1 : 0)] = static_cast<std::uint8_t>(value & 0xFF);
  }
  return im;
}

std::string refusal(const igtl::Image& im, GeometrySource source = GeometrySource::message) {
  std::string error;
  const auto f = to_frame(im, ultrasound::ImageGeometry{}, source, &error);
  EXPECT_FALSE(f.has_value());
  return error;
}

TEST(UsImagerIgtlFrame, MatrixGeometryPutsTheMatrixCentreAtTheImageCentre) {
  const igtl::Image im = probe_image(64, 48);
  std::string error;
  const auto f = to_frame(im, ultrasound::ImageGeometry{}, GeometrySource::message, &error);
  ASSERT_TRUE(f) << error;
  EXPECT_TRUE(f->geometry_from_matrix);
  EXPECT_EQ(f->geometry.width, 64);
  EXPECT_EQ(f->geometry.height, 48);
  EXPECT_NEAR(f->geometry.spacing_u, 0.2e-3, 1e-9);
  EXPECT_NEAR(f->geometry.spacing_v, 0.3e-3, 1e-9);
  // Pixel (0, 0) by hand: 1 − 0.2·31.5 = −5.3 mm, 30 − 0.3·23.5 = 22.95 mm.
  EXPECT_NEAR(f->geometry.origin_u, -5.3e-3, 1e-9);
  EXPECT_NEAR(f->geometry.origin_v, 22.95e-3, 1e-9);
  EXPECT_EQ(f->geometry.slice_x, 0.0);  // the plane's probe x (UsImage.origin_x): p.x = 0
  // The image centre maps back to the matrix position p.
  const Eigen::Vector2d centre = f->geometry.pixel_to_plane({31.5, 23.5});
  EXPECT_NEAR(centre.x(), 1.0e-3, 1e-9);
  EXPECT_NEAR(centre.y(), 30.0e-3, 1e-9);
  ASSERT_EQ(f->mono8.type(), CV_8UC1);
  EXPECT_TRUE(std::equal(im.data.begin(), im.data.end(), f->mono8.ptr<std::uint8_t>(0)));
}

TEST(UsImagerIgtlFrame, IdentityOrZeroMatrixOrGeometrySourceConfigUsesTheParameters) {
  ultrasound::ImageGeometry configured;
  configured.spacing_u = 0.11e-3;
  configured.origin_v = 5e-3;
  configured.slice_x = -17.5e-3;
  igtl::Image identity = fakes::make_test_image(32, 16, 1.0f);
  identity.matrix = {1, 0, 0, 0, 1, 0, 0, 0, 1, 7, 8, 9};
  igtl::Image zero = identity;
  zero.matrix = {};
  std::string error;
  for (const auto& [im, source] :
       {std::pair{identity, GeometrySource::message}, std::pair{zero, GeometrySource::message},
        std::pair{probe_image(32, 16), GeometrySource::config}}) {
    const auto f = to_frame(im, configured, source, &error);
    ASSERT_TRUE(f) << error;
    EXPECT_FALSE(f->geometry_from_matrix);
    EXPECT_DOUBLE_EQ(f->geometry.spacing_u, 0.11e-3);
    EXPECT_DOUBLE_EQ(f->geometry.origin_v, 5e-3);
    EXPECT_DOUBLE_EQ(f->geometry.slice_x, -17.5e-3);
    EXPECT_EQ(f->geometry.width, 32);
    EXPECT_EQ(f->geometry.height, 16);
  }
}

TEST(UsImagerIgtlFrame, Uint16KeepsTheHighByteInEitherByteOrder) {
  for (const std::uint8_t endian : {std::uint8_t{1}, std::uint8_t{2}}) {
    std::string error;
    const auto f =
        to_frame(uint16_image(20, 10, endian), ultrasound::ImageGeometry{}, GeometrySource::message, &error);
    ASSERT_TRUE(f) << error;
    for (std::size_t i = 0; i < 200; ++i)
      ASSERT_EQ(f->mono8.ptr<std::uint8_t>(0)[i], static_cast<std::uint8_t>((i * 7) & 0xFF))
          << int{endian} << " " << i;
  }
}

TEST(UsImagerIgtlFrame, RefusesWhatAUsImageCannotCarry) {
  igtl::Image im = probe_image(16, 16);
  im.components = 3;
  im.data.resize(3 * im.data.size());
  EXPECT_NE(refusal(im).find("3 components"), std::string::npos);
  im = probe_image(16, 16);
  im.size[2] = im.subvolume_size[2] = 2;
  EXPECT_NE(refusal(im).find("volume of 2 slices"), std::string::npos);
  im = probe_image(16, 16);
  im.subvolume_size[1] = 8;
  EXPECT_NE(refusal(im).find("partial update"), std::string::npos);
  for (const std::uint8_t type :
       {std::uint8_t{igtl::int8}, std::uint8_t{igtl::int16}, std::uint8_t{igtl::float32}}) {
    im = probe_image(16, 16);
    im.scalar_type = type;
    EXPECT_NE(refusal(im).find("is not supported (uint8, uint16)"), std::string::npos) << int{type};
  }
  // Columns along probe x (the sender's image axes, not the probe frame), rows flipped, a
  // 1° in-plane rotation: not a UsImage geometry.
  im = probe_image(16, 16);
  im.matrix = {0.2f, 0, 0, 0, 0.2f, 0, 0, 0, 0.2f, 0, 0, 30};
  EXPECT_NE(refusal(im).find("geometry_source: config"), std::string::npos);
  im.matrix = {0, 0.2f, 0, 0, 0, -0.3f, 0.5f, 0, 0, 0, 1, 30};
  EXPECT_NE(refusal(im).find("not an image of the probe y-z plane"), std::string::npos);
  const float c = std::cos(0.0175f) * 0.2f, s = std::sin(0.0175f) * 0.2f;
  im.matrix = {0, c, s, 0, -s, c, 0.5f, 0, 0, 0, 1, 30};
  EXPECT_NE(refusal(im).find("not an image of the probe y-z plane"), std::string::npos);
  // A plane 0.6 m off the probe, a spacing of 20 mm.
  im.matrix = {0, 0.2f, 0, 0, 0, 0.3f, 0.5f, 0, 0, 600.0f, 1, 30};
  EXPECT_NE(refusal(im).find("plane at probe x = 0.6"), std::string::npos);
  im.matrix = {0, 20.0f, 0, 0, 0, 0.3f, 0.5f, 0, 0, 0, 1, 30};
  EXPECT_NE(refusal(im).find("outside [1e-6, 0.01] m"), std::string::npos);
  // The same matrices are fine when the parameters give the geometry.
  std::string error;
  EXPECT_TRUE(to_frame(im, ultrasound::ImageGeometry{}, GeometrySource::config, &error));
}

// --- the node against the fake server ---

const Eigen::Vector3d kProbeP(0.45, 0.02, 0.30);

// extra: more keys (YAML keeps the first of duplicate keys: none of those here).
std::string yaml(std::uint16_t port, const std::string& extra = "", double silence_timeout_s = 0.5) {
  return "{host: 127.0.0.1, port: " + std::to_string(port) +
         ", reconnect_period_s: 0.05, connect_timeout_s: 0.2, silence_timeout_s: " +
         std::to_string(silence_timeout_s) +
         ", poll_period_s: 0.001, X_0_probe_p_m: [0.45, 0.02, 0.30], X_0_probe_q_wxyz: [0, 0.7071068, "
         "0.7071068, 0]" +
         (extra.empty() ? "" : ", " + extra) + "}";
}

UsImagerNode::Params params(const std::string& text) {
  runtime::ParamReader r(YAML::Load(text), "test.yaml", "params");
  auto p = UsImagerNode::Params::load(r, "openigtlink");
  r.finish();
  return p;
}

struct Rig {
  runtime::SimExecutor sim{{.codecs = &msgs::codecs()}};
  drivers_test::Capture<imaging::UsImage> images{sim, "imaging/us_image", Qos::image};
  UsImagerNode& node;
  explicit Rig(const std::string& text)
      : node(sim.add<UsImagerNode>({"imager", "us_imager", "openigtlink", "sim"}, params(text))) {}
  NodeState state() const { return sim.node_state("imager"); }
  int events(Severity severity, const std::string& part) const {
    int n = 0;
    for (const auto& e : sim.events())
      n += e.severity == severity && e.text.find(part) != std::string::npos ? 1 : 0;
    return n;
  }
  bool wait_for_images(std::size_t n) {
    return run_realtime_until(sim, [&] { return images.got.size() >= n; });
  }
  double now_s() const { return runtime::to_seconds(sim.now()); }
};

TEST(UsImagerOpenIgtlink, ImagesArriveWithSizeDataGeometryPoseAndReceiveStamps) {
  fakes::FakeIgtlServer server;
  Rig rig(yaml(server.port(), "device_name: Image_Probe, latency_s: 0.05, slice_x_m: 0.002"));
  ASSERT_TRUE(run_realtime_until(rig.sim, [&] { return server.client_connected(); }));
  EXPECT_EQ(rig.events(Severity::info, "connected to 127.0.0.1:" + std::to_string(server.port())), 1);
  const igtl::Image im = probe_image(64, 48);
  const runtime::Nanos sent = rig.sim.now();
  server.send_image(im, "Image_Probe", 12.0, 1);
  server.send_image(im, "Other_Probe", 12.0, 1);  // another device: ignored
  server.send_image(uint16_image(20, 10, 2), "Image_Probe", 12.1, 2);
  ASSERT_TRUE(rig.wait_for_images(2));
  run_realtime(rig.sim, 50'000'000);
  const runtime::Nanos received_by = rig.sim.now();
  ASSERT_EQ(rig.images.got.size(), 2u);
  EXPECT_EQ(rig.node.igtl_ignored(), 1u);
  EXPECT_EQ(rig.node.igtl_dropped(), 0u);
  const imaging::UsImage& a = rig.images.got[0];
  EXPECT_EQ(a.width(), 64u);
  EXPECT_EQ(a.height(), 48u);
  EXPECT_EQ(a.encoding(), imaging::ENCODING_MONO8);
  EXPECT_TRUE(a.data() == im.data);
  EXPECT_NEAR(a.pixel_spacing_u(), 0.2e-3, 1e-9);
  EXPECT_NEAR(a.pixel_spacing_v(), 0.3e-3, 1e-9);
  EXPECT_NEAR(a.origin_u(), -5.3e-3, 1e-9);
  EXPECT_NEAR(a.origin_v(), 22.95e-3, 1e-9);
  EXPECT_EQ(a.origin_x(), 0.0);  // the matrix's plane, not slice_x_m ...
  // ... which it contradicts: said once (both images), not silently dropped.
  EXPECT_EQ(rig.events(Severity::warn, "slice_x_m is 0.002"), 1);
  EXPECT_LT((msgs::to_eigen(a.X_0_probe().p()) - kProbeP).norm(), 1e-12);
  // stamp = receive time − latency_s, the receive time between the send and now.
  for (const auto& m : rig.images.got) {
    EXPECT_GE(m.stamp(), sent - 50'000'000);
    EXPECT_LE(m.stamp(), received_by - 50'000'000);
  }
  const imaging::UsImage& b = rig.images.got[1];  // uint16, version-2 header
  ASSERT_EQ(b.data().size(), 200u);
  EXPECT_EQ(b.width(), 20u);
  EXPECT_EQ(b.data()[3], 21u);  // high byte of pixel 3: 3·7
  EXPECT_EQ(rig.state(), NodeState::ok);
  EXPECT_EQ(rig.events(Severity::info, "pixel geometry from the IMAGE matrix"), 1);
}

TEST(UsImagerOpenIgtlink, MessageStampsAreConvertedToThisClockAndImplausibleOnesDropped) {
  fakes::FakeIgtlServer server;
  Rig rig(yaml(server.port(), "stamp_source: message, clock_offset_s: -1000, max_stamp_offset_s: 1.0"));
  ASSERT_TRUE(run_realtime_until(rig.sim, [&] { return server.client_connected(); }));
  // The server's clock is 1000 s ahead; the frame was acquired 0.3 s before it is sent.
  const double acquired = rig.now_s() - 0.3;
  server.send_image(probe_image(16, 16), "Image", acquired + 1000.0);
  ASSERT_TRUE(rig.wait_for_images(1));
  EXPECT_NEAR(runtime::to_seconds(rig.images.got[0].stamp()), acquired, 1e-6);
  // A timestamp 1000 s off (clock offset not applied by the sender's clock): dropped.
  server.send_image(probe_image(16, 16), "Image", rig.now_s());
  ASSERT_TRUE(run_realtime_until(rig.sim, [&] { return rig.node.igtl_dropped() == 1; }));
  EXPECT_EQ(rig.events(Severity::warn, "clocks not synchronised"), 1);
  server.send_image(probe_image(16, 16), "Image", rig.now_s() + 1000.0);
  ASSERT_TRUE(rig.wait_for_images(2));
}

TEST(UsImagerOpenIgtlink, ServerDownAtStartIsRetriedWithOneErrorThenConnects) {
  std::uint16_t port;
  {
    fakes::FakeIgtlServer gone;
    port = gone.port();
  }
  Rig rig(yaml(port));
  run_realtime(rig.sim, 400'000'000);  // 8 reconnect periods
  EXPECT_EQ(rig.state(), NodeState::degraded);
  EXPECT_EQ(rig.events(Severity::error, "connect to 127.0.0.1:" + std::to_string(port)), 1);
  EXPECT_EQ(rig.images.got.size(), 0u);
  fakes::FakeIgtlServer server(port);
  ASSERT_TRUE(run_realtime_until(rig.sim, [&] { return server.client_connected(); }));
  run_realtime(rig.sim, 20'000'000);
  EXPECT_EQ(rig.events(Severity::info, "connected to 127.0.0.1:" + std::to_string(port)), 1);
  EXPECT_EQ(rig.state(), NodeState::ok);
  server.send_image(probe_image(16, 16), "Image", 1.0);
  ASSERT_TRUE(rig.wait_for_images(1));
  EXPECT_EQ(rig.events(Severity::error, "connect to"), 1);
}

TEST(UsImagerOpenIgtlink, ADroppedConnectionIsReportedAndRemade) {
  fakes::FakeIgtlServer server;
  Rig rig(yaml(server.port()));
  ASSERT_TRUE(run_realtime_until(rig.sim, [&] { return server.client_connected(); }));
  server.send_image(probe_image(16, 16), "Image", 1.0);
  ASSERT_TRUE(rig.wait_for_images(1));
  server.drop_connection();
  ASSERT_TRUE(run_realtime_until(rig.sim, [&] { return rig.state() == NodeState::degraded; }));
  EXPECT_GE(rig.events(Severity::error, "OpenIGTLink"), 1);
  ASSERT_TRUE(
      run_realtime_until(rig.sim, [&] { return server.client_connected() && rig.state() == NodeState::ok; }));
  EXPECT_EQ(server.connections(), 2);
  EXPECT_EQ(rig.events(Severity::info, "reconnected to"), 1);
  server.send_image(probe_image(16, 16), "Image", 2.0);
  ASSERT_TRUE(rig.wait_for_images(2));
}

TEST(UsImagerOpenIgtlink, CrcErrorsOversizedAndUnsupportedMessagesAreDroppedAndTheNextImageGoesOut) {
  fakes::FakeIgtlServer server;
  Rig rig(yaml(server.port(), "max_body_size_bytes: 8192", /*silence_timeout_s=*/5.0));
  ASSERT_TRUE(run_realtime_until(rig.sim, [&] { return server.client_connected(); }));
  const igtl::Image good = probe_image(32, 32);  // 1096-byte body
  server.send_image(good, "Image", 1.0, 1, /*corrupt_crc=*/true);
  server.send_image(good, "Image", 1.1);
  ASSERT_TRUE(rig.wait_for_images(1));
  EXPECT_EQ(rig.node.igtl_dropped(), 1u);
  EXPECT_EQ(rig.events(Severity::warn, "body CRC mismatch"), 1);
  // Unsupported scalar type: five in a burst, one warning (at most one a second)…
  igtl::Image int16 = uint16_image(16, 16, 2);
  int16.scalar_type = igtl::int16;
  for (int k = 0; k < 5; ++k) server.send_image(int16, "Image", 1.2);
  server.send_image(good, "Image", 1.3);
  ASSERT_TRUE(rig.wait_for_images(2));
  EXPECT_EQ(rig.node.igtl_dropped(), 6u);
  EXPECT_EQ(rig.events(Severity::warn, "scalar type int16 is not supported"),
            0);  // the CRC warning was < 1 s ago
  run_realtime(rig.sim, 1'000'000'000);
  server.send_image(int16, "Image", 1.4);
  ASSERT_TRUE(run_realtime_until(rig.sim, [&] { return rig.node.igtl_dropped() == 7u; }));
  // …which then counts the ones it did not report.
  EXPECT_EQ(
      rig.events(Severity::warn, "scalar type int16 is not supported (uint8, uint16) (and 5 more dropped"),
      1);
  EXPECT_EQ(rig.state(), NodeState::ok);
  // A body above max_body_size_bytes: the framing is lost, the connection is remade, the next
  // image goes out.
  ASSERT_EQ(server.connections(), 1);
  server.send_image(probe_image(128, 128), "Image", 2.0);
  ASSERT_TRUE(run_realtime_until(rig.sim, [&] { return rig.state() == NodeState::degraded; }));
  EXPECT_EQ(rig.events(Severity::error, "above max_body_size"), 1);
  ASSERT_TRUE(
      run_realtime_until(rig.sim, [&] { return server.connections() == 2 && server.client_connected(); }));
  server.send_image(good, "Image", 2.1);
  ASSERT_TRUE(rig.wait_for_images(3)) << [&] {
    std::string all;
    for (const auto& e : rig.sim.events()) all += std::to_string(e.stamp) + " " + e.text + "\n";
    return all;
  }();
  EXPECT_EQ(rig.node.igtl_dropped(), 8u);
  EXPECT_TRUE(rig.images.got[2].data() == good.data);
  EXPECT_EQ(rig.state(), NodeState::ok);
}

TEST(UsImagerOpenIgtlink, NoImageForTheSilenceTimeoutDegradesAndNamesTheIgnoredDevice) {
  fakes::FakeIgtlServer server;
  Rig rig(yaml(server.port(), "device_name: Image_Probe"));
  ASSERT_TRUE(run_realtime_until(rig.sim, [&] { return server.client_connected(); }));
  server.send_image(probe_image(16, 16), "Image_Probe", 1.0);
  ASSERT_TRUE(rig.wait_for_images(1));
  // Images of another device keep the connection alive but are not ours.
  const runtime::Nanos start = rig.sim.now();
  ASSERT_TRUE(run_realtime_until(rig.sim, [&] {
    if ((rig.sim.now() - start) % 50'000'000 == 0)
      server.send_image(probe_image(16, 16), "Image_Reference", 1.0);
    return rig.state() == NodeState::degraded;
  }));
  EXPECT_GE(rig.sim.now() - start, 450'000'000);  // silence_timeout_s 0.5, 1 ms polls
  EXPECT_EQ(rig.events(Severity::warn, "no image from 127.0.0.1"), 1);
  EXPECT_EQ(rig.events(Severity::warn, "last 'Image_Reference'; device_name is 'Image_Probe'"), 1);
  EXPECT_GE(rig.node.igtl_ignored(), 5u);
  EXPECT_EQ(server.connections(), 1);
  server.send_image(probe_image(16, 16), "Image_Probe", 2.0);
  ASSERT_TRUE(rig.wait_for_images(2));
  run_realtime(rig.sim, 5'000'000);
  EXPECT_EQ(rig.state(), NodeState::ok);
  EXPECT_EQ(rig.events(Severity::info, "images from 127.0.0.1"), 1);
}

TEST(UsImagerOpenIgtlink, ASilentServerStaysDegradedWhileTheClientRemakesTheConnection) {
  fakes::FakeIgtlServer server;
  Rig rig(yaml(server.port()));
  ASSERT_TRUE(run_realtime_until(rig.sim, [&] { return server.client_connected(); }));
  server.send_image(probe_image(16, 16), "Image", 1.0);
  ASSERT_TRUE(rig.wait_for_images(1));
  ASSERT_TRUE(run_realtime_until(rig.sim, [&] { return rig.state() == NodeState::degraded; }));
  // No message at all: the client remakes the connection every silence_timeout_s +
  // reconnect_period_s; without images the node must not report ok in between.
  const runtime::Nanos end = rig.sim.now() + 1'500'000'000;
  bool ok_seen = false;
  while (rig.sim.now() < end) {
    run_realtime(rig.sim, 1'000'000);
    ok_seen |= rig.state() == NodeState::ok;
  }
  EXPECT_FALSE(ok_seen);
  EXPECT_GE(server.connections(), 3);
  EXPECT_EQ(rig.events(Severity::warn, "no image from"), 1);
  ASSERT_TRUE(run_realtime_until(rig.sim, [&] { return server.client_connected(); }));
  server.send_image(probe_image(16, 16), "Image", 2.0);
  ASSERT_TRUE(rig.wait_for_images(2));
  run_realtime(rig.sim, 5'000'000);
  EXPECT_EQ(rig.state(), NodeState::ok);
}

TEST(UsImagerOpenIgtlink, BadParametersNameTheKeyAndTheReadmeDocumentsEveryKey) {
  auto fails_naming = [](const std::string& text, const std::string& key) {
    try {
      params(text);
      ADD_FAILURE() << "accepted " << text;
    } catch (const runtime::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  fails_naming("{host: 127.0.0.1}", "X_0_probe_p_m");
  fails_naming(yaml(0), "port");
  fails_naming("{port: 18944, X_0_probe_p_m: [0, 0, 0], X_0_probe_q_wxyz: [1, 0, 0, 0]}", "host");
  fails_naming(yaml(18944, "stamp_source: server"), "stamp_source");
  fails_naming(yaml(18944, "geometry_source: both"), "geometry_source");
  fails_naming("{host: h, silence_timeout_s: 0, X_0_probe_p_m: [0, 0, 0], X_0_probe_q_wxyz: [1, 0, 0, 0]}",
               "silence_timeout_s");
  const runtime::ComponentDef* def = runtime::ComponentRegistry::global().find("us_imager");
  ASSERT_NE(def, nullptr);
  EXPECT_NE(std::find(def->backends.begin(), def->backends.end(), "openigtlink"), def->backends.end());
  std::ifstream in(NSTEER_USI_README);
  ASSERT_TRUE(in) << NSTEER_USI_README;
  std::ostringstream text;
  text << in.rdbuf();
  const std::string readme = text.str();
  EXPECT_NE(readme.find("- `openigtlink`"), std::string::npos);
  runtime::ParamReader r(YAML::Load(yaml(18944)), "test.yaml", "params");
  UsImagerNode::Params::load(r, "openigtlink");
  for (const auto& d : r.docs()) EXPECT_NE(readme.find("`" + d.key + "`"), std::string::npos) << d.key;
}

}  // namespace
}  // namespace nsteer::us_imager
