#include "udpm.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>

namespace ts::runtime {
namespace {

constexpr std::uint32_t kMagicShort = 0x4c433032;  // "LC02"
constexpr std::uint32_t kMagicLong = 0x4c433033;   // "LC03"

std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
}

bool to_int(std::string_view s, int& v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

}  // namespace

bool parse_udpm_url(std::string_view url, UdpmAddress& out, std::string& why) {
  constexpr std::string_view scheme = "udpm://";
  if (url.substr(0, scheme.size()) != scheme) {
    why = "not a udpm:// URL";
    return false;
  }
  std::string_view rest = url.substr(scheme.size());
  std::string_view query;
  if (const auto q = rest.find('?'); q != std::string_view::npos) {
    query = rest.substr(q + 1);
    rest = rest.substr(0, q);
  }
  UdpmAddress a;
  if (!rest.empty()) {
    const auto colon = rest.find(':');
    a.group = std::string(rest.substr(0, colon));
    if (colon != std::string_view::npos && !to_int(rest.substr(colon + 1), a.port)) {
      why = "port is not a number";
      return false;
    }
  }
  in_addr tmp{};
  if (inet_pton(AF_INET, a.group.c_str(), &tmp) != 1 || (ntohl(tmp.s_addr) >> 28) != 0xE) {
    why = "\"" + a.group + "\" is not an IPv4 multicast address";
    return false;
  }
  if (a.port < 1 || a.port > 65535) {
    why = "port out of range";
    return false;
  }
  while (!query.empty()) {
    const auto amp = query.find('&');
    const std::string_view kv = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view() : query.substr(amp + 1);
    const auto eq = kv.find('=');
    const std::string_view k = kv.substr(0, eq), v = eq == std::string_view::npos ? std::string_view() : kv.substr(eq + 1);
    int iv = 0;
    if (k == "ttl") {
      if (!to_int(v, iv) || iv < 0) {
        why = "ttl must be an integer >= 0";
        return false;
      }
    } else if (k == "recv_buf_size") {
      if (!to_int(v, iv) || iv <= 0) {
        why = "recv_buf_size must be a positive integer";
        return false;
      }
      a.recv_buf_size = iv;
    } else {
      why = "unknown option \"" + std::string(k) + "\"";
      return false;
    }
  }
  out = a;
  return true;
}

Datagram parse_datagram(const std::uint8_t* data, std::size_t size, std::string_view& channel, const std::uint8_t*& payload,
                        std::size_t& payload_size) {
  if (size < 8) return Datagram::NotLcm;
  const std::uint32_t magic = be32(data);
  if (magic == kMagicLong) return Datagram::Fragment;
  if (magic != kMagicShort) return Datagram::NotLcm;
  const std::uint8_t* name = data + 8;
  const std::size_t room = size - 8;
  const void* nul = std::memchr(name, 0, room);
  if (!nul) return Datagram::NotLcm;
  const std::size_t len = static_cast<std::size_t>(static_cast<const std::uint8_t*>(nul) - name);
  channel = std::string_view(reinterpret_cast<const char*>(name), len);
  payload = name + len + 1;
  payload_size = room - len - 1;
  return Datagram::Message;
}

UdpmReceiver::UdpmReceiver(const UdpmAddress& a) {
  auto fail = [&](const std::string& what) {
    const std::string msg = what + ": " + std::strerror(errno);
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    throw std::runtime_error("udpm://" + a.group + ":" + std::to_string(a.port) + ": " + msg);
  };
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) fail("socket");
  const int one = 1;
  if (setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) < 0) fail("SO_REUSEADDR");
#ifdef SO_REUSEPORT
  setsockopt(fd_, SOL_SOCKET, SO_REUSEPORT, &one, sizeof one);  // as LCM does, where it exists
#endif
  // As large a receive buffer as allowed: bursts wait in the kernel, not on the wire.
  int want = a.recv_buf_size;
  if (setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) < 0) setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &want, sizeof want);
  socklen_t len = sizeof rcvbuf_;
  getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf_, &len);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  addr.sin_port = htons(static_cast<std::uint16_t>(a.port));
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) fail("bind");
  ip_mreq mreq{};
  inet_pton(AF_INET, a.group.c_str(), &mreq.imr_multiaddr);
  mreq.imr_interface.s_addr = htonl(INADDR_ANY);
  if (setsockopt(fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) < 0) fail("IP_ADD_MEMBERSHIP");
  for (int i = 0; i < kBatch; ++i) {
    const std::size_t u = static_cast<std::size_t>(i);
    iov_[u].iov_base = buf_[u].data();
    iov_[u].iov_len = kMaxDatagram;
    msgs_[u].msg_hdr.msg_iov = &iov_[u];
    msgs_[u].msg_hdr.msg_iovlen = 1;
  }
}

UdpmReceiver::~UdpmReceiver() {
  if (fd_ >= 0) ::close(fd_);
}

int UdpmReceiver::receive_batch() {
  for (auto& m : msgs_) m.msg_hdr.msg_flags = 0;
  const int n = ::recvmmsg(fd_, msgs_.data(), kBatch, MSG_DONTWAIT, nullptr);
  if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)
    throw std::runtime_error(std::string("udpm receive: ") + std::strerror(errno));
  return n;
}

}  // namespace ts::runtime
