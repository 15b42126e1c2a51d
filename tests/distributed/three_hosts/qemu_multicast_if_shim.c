/* LD_PRELOAD shim for the arm64 nid_driver under qemu-aarch64 (three_hosts_multicast_test).
 * qemu-user 7.2 (Debian 12) does not implement setsockopt(IPPROTO_IP, IP_MULTICAST_IF) and fails
 * it with ENOPROTOOPT; Fast DDS then opens no UDP output channel at all and the emulated
 * participant sends nothing. The Pi's namespace has one link carrying the multicast route, which
 * is the interface IP_MULTICAST_IF would select, so this shim turns exactly that failure into
 * success and passes every other call through. It exists for the emulator only: on a real Pi
 * the call works and nothing is preloaded. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <netinet/in.h>
#include <sys/socket.h>

typedef int (*setsockopt_fn)(int, int, int, const void*, socklen_t);

int setsockopt(int fd, int level, int name, const void* value, socklen_t length) {
  static setsockopt_fn real = 0;
  if (real == 0) real = (setsockopt_fn)dlsym(RTLD_NEXT, "setsockopt");
  const int result = real(fd, level, name, value, length);
  if (result != 0 && errno == ENOPROTOOPT && level == IPPROTO_IP && name == IP_MULTICAST_IF) return 0;
  return result;
}
