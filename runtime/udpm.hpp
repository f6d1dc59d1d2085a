// Direct receiver for LCM's udpm:// transport (the LCM UDP multicast protocol: one datagram per
// small message, "LC02" magic, sequence number, NUL-terminated channel, payload). LCM 1.3.1's
// own udpm provider hands each datagram from a receive thread to the caller through a notify
// pipe: on this class of machine that costs tens of microseconds of system time per message
// (tools/bench/runtime_throughput.sh measures it). This reader takes the datagrams with
// recvmmsg() in batches on the daemon's one thread, into fixed buffers, with no allocation.
// Publishing still goes through LCM. Fragmented messages ("LC03", sent by LCM only for
// messages over about 64 KB; a load count is under 1 KB) are counted and dropped.
#pragma once

#include <sys/socket.h>
#include <sys/uio.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace ts::runtime {

struct UdpmAddress {
  std::string group = "239.255.76.67";
  int port = 7667;
  // Requested SO_RCVBUF: 32 MiB absorbs about 0.2 s of 100,000 msg/s while a commit runs (the
  // kernel holds only what is queued; without root it is capped at net.core.rmem_max).
  int recv_buf_size = 32 << 20;
};

// "udpm://GROUP:PORT?ttl=N&recv_buf_size=B" -> address; false (with why) if not a udpm URL or
// malformed. Options other than ttl and recv_buf_size are errors.
bool parse_udpm_url(std::string_view url, UdpmAddress& out, std::string& why);

enum class Datagram { Message, Fragment, NotLcm };
// One datagram: for Message, `channel` and `payload` view into `data`.
Datagram parse_datagram(const std::uint8_t* data, std::size_t size, std::string_view& channel,
                        const std::uint8_t*& payload, std::size_t& payload_size);

class UdpmReceiver {
 public:
  static constexpr int kBatch = 64;
  static constexpr std::size_t kMaxDatagram = 16384;  // larger ones are counted as truncated

  explicit UdpmReceiver(const UdpmAddress& a);  // throws std::runtime_error naming the problem
  ~UdpmReceiver();
  UdpmReceiver(const UdpmReceiver&) = delete;
  UdpmReceiver& operator=(const UdpmReceiver&) = delete;

  int fd() const { return fd_; }
  int socket_buffer_bytes() const { return rcvbuf_; }

  // Reads what is waiting, up to max_batches x kBatch datagrams, without blocking. Calls
  // on_message(channel, payload, size) for each complete LCM message and on_bad() for each
  // datagram that is not one (not LCM, fragment, truncated). Returns datagrams read.
  template <class OnMessage, class OnBad>
  int drain(OnMessage&& on_message, OnBad&& on_bad, int max_batches) {
    int total = 0;
    for (int b = 0; b < max_batches; ++b) {
      const int n = receive_batch();
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) {
        std::string_view channel;
        const std::uint8_t* payload = nullptr;
        std::size_t size = 0;
        const bool truncated = (msgs_[static_cast<std::size_t>(i)].msg_hdr.msg_flags & MSG_TRUNC) != 0;
        if (!truncated && parse_datagram(buf_[static_cast<std::size_t>(i)].data(), msgs_[static_cast<std::size_t>(i)].msg_len,
                                         channel, payload, size) == Datagram::Message) {
          on_message(channel, payload, size);
        } else {
          on_bad();
        }
      }
      total += n;
      if (n < kBatch) break;
    }
    return total;
  }

 private:
  int receive_batch();
  int fd_ = -1;
  int rcvbuf_ = 0;
  std::array<mmsghdr, kBatch> msgs_{};
  std::array<iovec, kBatch> iov_{};
  std::array<std::array<std::uint8_t, kMaxDatagram>, kBatch> buf_{};
};

}  // namespace ts::runtime
