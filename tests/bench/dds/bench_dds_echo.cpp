// bench_dds_echo --domain N --qos-file FILE --profile NAME: the far end of bench_dds. Echoes
// every ping of both paths (nsteer DdsExecutor, bare Fast DDS) and both messages to its pong
// topic until SIGTERM / SIGINT. Started by bench_dds itself (same host, or in the other
// network namespace).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include <nsteer/dds/executor.hpp>
#include <nsteer/msgs/types.hpp>

#include "bench_dds_common.hpp"

namespace nsteer::bench {
namespace {

// Bare echo: takes on the listener thread and writes the pong from there.
template <class T>
class BareEcho final : public fdds::DataReaderListener {
 public:
  BareEcho(BareParticipant& p, const std::string& msg, const char* type, const char* qos)
      : writer_(p.writer(pong_topic("bare", msg), type, qos)),
        reader_(p.reader(ping_topic("bare", msg), type, qos, this)) {}
  void on_data_available(fdds::DataReader* r) override {
    fdds::SampleInfo info;
    while (r->take_next_sample(&sample_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) writer_->write(&sample_);
    }
  }

 private:
  T sample_;
  fdds::DataWriter* writer_;
  fdds::DataReader* reader_;
};

int run(int argc, char** argv) {
  int domain = -1;
  std::string qos_file, profile;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--domain")
      domain = std::atoi(argv[i + 1]);
    else if (k == "--qos-file")
      qos_file = argv[i + 1];
    else if (k == "--profile")
      profile = argv[i + 1];
    else {
      std::fprintf(stderr, "bench_dds_echo: unknown option %s\n", argv[i]);
      return 2;
    }
  }
  if (domain < 0 || qos_file.empty() || profile.empty()) {
    std::fprintf(stderr, "usage: bench_dds_echo --domain N --qos-file FILE --profile NAME\n");
    return 2;
  }
  dds::ExecutorOptions o;
  o.domain = domain;
  o.qos_file = qos_file;
  o.participant_profile = profile;
  o.process = "bench_dds_echo";
  dds::DdsExecutor executor(o);
  runtime::Context& ctx = executor.make_context({"bench_dds_echo", "bench", "", "echo"});
  auto twist_out = ctx.writer<control::RobotTwist>(pong_topic("nsteer", "twist"), runtime::Qos::command);
  auto image_out = ctx.writer<imaging::UsImage>(pong_topic("nsteer", "image"), runtime::Qos::image);
  ctx.subscribe<control::RobotTwist>(ping_topic("nsteer", "twist"), runtime::Qos::command,
                                     [&](const control::RobotTwist& m) { twist_out.write(m); });
  ctx.subscribe<imaging::UsImage>(ping_topic("nsteer", "image"), runtime::Qos::image,
                                  [&](const imaging::UsImage& m) { image_out.write(m); });

  BareParticipant bare(domain, qos_file, profile);
  BareEcho<control::RobotTwist> twist_echo(bare, "twist", twist_type(), "command");
  BareEcho<imaging::UsImage> image_echo(bare, "image", image_type(), "image");
  std::printf("bench_dds_echo: ready on domain %d (%s)\n", domain, profile.c_str());
  std::fflush(stdout);
  executor.run();  // until SIGTERM
  return 0;
}

}  // namespace
}  // namespace nsteer::bench

int main(int argc, char** argv) {
  try {
    return nsteer::bench::run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_dds_echo: %s\n", e.what());
    return 1;
  }
}
