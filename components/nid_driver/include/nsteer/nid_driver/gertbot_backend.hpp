// `gertbot` backend: two brushed DC motors on a Gertbot board (nsteer::devices::gertbot). The
// commanded velocity maps to PWM duty as velocity / full_speed (open loop; full_speed = speed at
// 100 % duty, measured on the NID), its sign to the direction; encoders give the positions.
//
// Deadman: the board holds a duty until told otherwise, so the backend keeps its own thread that
// stops both motors when a drive()'s `until` passes without a renewal. The node's watchdog runs
// on the executor thread, which also does every DDS write and can be held up inside Fast DDS
// (e.g. a shared-memory port health check, up to 1 s); the deadman does not depend on it. The
// deadline is kept on the steady clock (until − now from the drive() call), so it holds under
// the wall clock (DDS) and under virtual time alike. Every call into the board client takes
// the backend's mutex; the deadman holds it only to send the stop frames.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>

#include <nsteer/devices/gertbot.hpp>
#include <nsteer/nid_driver/backend.hpp>

namespace nsteer::nid_driver {

struct GertbotBackendConfig {
  devices::gertbot::ClientConfig client;
  double insertion_full_speed = 0.01;    // m/s at 100 % duty
  double roll_full_speed = 6.0;          // rad/s at 100 % duty
  double insertion_m_per_count = 1e-6;   // encoder scale (sign: + = inserting)
  double roll_rad_per_count = 1e-3;
};

class GertbotBackend final : public NidBackend {
 public:
  explicit GertbotBackend(GertbotBackendConfig config);  // throws devices::DeviceError
  ~GertbotBackend() override;
  GertbotBackend(const GertbotBackend&) = delete;
  GertbotBackend& operator=(const GertbotBackend&) = delete;
  void start(runtime::Nanos now) override;
  NidReading read(runtime::Nanos now) override;
  void drive(runtime::Nanos now, double insertion_velocity, double roll_velocity, runtime::Nanos until) override;
  void stop(runtime::Nanos now) override;
  void emergency_stop(runtime::Nanos now) override;
  void reset(runtime::Nanos now) override;

 private:
  void deadman();  // the deadman thread

  GertbotBackendConfig config_;
  std::mutex mutex_;  // client_, deadline_, deadman_stops_, quit_
  std::condition_variable wake_;
  devices::gertbot::Client client_;
  std::optional<std::chrono::steady_clock::time_point> deadline_;  // motors running until then
  int deadman_stops_ = 0;  // stops by the deadman not yet reported by read()
  bool quit_ = false;
  std::array<std::int32_t, 2> counts_{};
  bool have_counts_ = false;
  std::thread thread_;  // last: started once everything above exists
};

}  // namespace nsteer::nid_driver
