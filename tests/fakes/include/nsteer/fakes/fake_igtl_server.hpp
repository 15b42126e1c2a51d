// Fake OpenIGTLink server (the role of PLUS on the ultrasound station): a loopback TCP server
// that accepts one client and sends it whatever the test queues — IMAGE messages encoded per
// the protocol description (version 1 or 2 headers), other message types, corrupted CRCs or raw
// bytes — and can drop the connection.
#pragma once

#include <cstdint>
#include <mutex>
#include <vector>

#include <nsteer/devices/openigtlink.hpp>
#include <nsteer/fakes/device_thread.hpp>

namespace nsteer::fakes {

class FakeIgtlServer {
 public:
  // port 0: an ephemeral port; a given port lets a test bring a server up where a client
  // already tries to connect.
  explicit FakeIgtlServer(std::uint16_t port = 0);
  ~FakeIgtlServer();
  std::uint16_t port() const { return port_; }

  void send_image(const devices::igtl::Image& image, const std::string& device, double timestamp_s,
                  std::uint16_t version = 1, bool corrupt_crc = false);
  void send_raw(std::vector<std::uint8_t> bytes);
  void drop_connection();
  bool client_connected() const;
  int connections() const;
  std::size_t pending() const;  // queued bytes not yet written

 private:
  void step();

  mutable std::mutex mutex_;
  devices::TcpListener listener_;
  devices::TcpStream client_;
  std::uint16_t port_ = 0;
  std::vector<std::vector<std::uint8_t>> queue_;
  int connections_ = 0;
  DeviceThread thread_;
};

// A test image: width × height MONO8 with a gradient, spacing in mm, centre at p (mm).
devices::igtl::Image make_test_image(std::uint16_t width, std::uint16_t height, float spacing_mm);

}  // namespace nsteer::fakes
