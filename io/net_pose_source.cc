#include "io/net_pose_source.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <time.h>

#include "io/udp_pose.h"

namespace diffctl {
namespace {

constexpr std::int64_t kNs = 1'000'000'000;
constexpr std::int64_t kPublishEvery_ns = 100'000'000;  // the health, 10 times a second

std::int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNs + ts.tv_nsec;
}

template <std::size_t N>
void CopyText(std::array<char, N>* out, const std::string& text) {
  out->fill('\0');
  std::copy_n(text.data(), std::min(text.size(), N - 1), out->data());
}

std::string ListenOf(const PoseSourceParams& p) {
  if (!p.listen.empty()) return p.listen;
  return std::string(p.type == PoseSourceType::kSslVision ? kSslVisionDefaultListen
                                                          : kUdpPoseDefaultListen);
}

[[noreturn]] void Fail(const std::string& what) {
  throw std::runtime_error(what + ": " + std::strerror(errno));
}

// p-th quantile (0..1) of the first n values, by selection on a copy.
double Quantile(std::array<double, 256> values, std::size_t n, double p) {
  if (n == 0) return NAN;
  const auto k = static_cast<std::size_t>(std::llround(p * static_cast<double>(n - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k),
                   values.begin() + static_cast<std::ptrdiff_t>(n));
  return values[k];
}

}  // namespace

NetPoseSource::NetPoseSource(const NetPoseSourceOptions& options) : options_(options) {
  const PoseSourceParams& p = options_.source;
  if (p.type != PoseSourceType::kSslVision && p.type != PoseSourceType::kUdp) {
    throw std::invalid_argument("pose_source.type: a network source is ssl_vision or udp");
  }
  std::string why;
  const std::string listen = ListenOf(p);
  if (!ParseEndpoint(listen, &endpoint_, &why)) {
    throw std::invalid_argument("pose_source.listen: " + why + " (got " + listen + ")");
  }
  select_.yellow = p.team == SslTeam::kYellow;
  select_.robot_id = static_cast<std::uint32_t>(p.robot_id);
  select_.min_confidence = p.min_confidence;
  if (!p.cameras.empty()) {
    select_.cameras = 0;
    for (const int id : p.cameras) select_.cameras |= std::uint64_t{1} << (id & 63);
  }
  CopyText(&health_.type, p.type == PoseSourceType::kSslVision ? "ssl_vision" : "udp");
  CopyText(&health_.listen, listen);
  tokens_ = std::max(1.0, 0.1 * p.max_rate_hz);
  published_.Reset(health_);
}

NetPoseSource::~NetPoseSource() { Deactivate(); }

std::string NetPoseSource::Describe() const {
  return std::string(health_.type.data()) + " on " + health_.listen.data();
}

void NetPoseSource::Activate(std::int64_t t0_ns) {
  if (fd_ >= 0) return;
  t0_ns_ = t0_ns;
  const int family = endpoint_.ipv6 ? AF_INET6 : AF_INET;
  fd_ = socket(family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) Fail("pose_source: cannot make a UDP socket");
  const int one = 1;
  // Several listeners of one vision group on a machine (a team's tools).
  if (endpoint_.multicast) setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  const int buffer = 1 << 20;  // a burst of a second at 1000 datagrams/s waits in the kernel
  setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
  sockaddr_storage addr{};
  socklen_t len = 0;
  if (endpoint_.ipv6) {
    auto* a = reinterpret_cast<sockaddr_in6*>(&addr);
    a->sin6_family = AF_INET6;
    a->sin6_port = htons(endpoint_.port);
    inet_pton(AF_INET6, endpoint_.address.c_str(), &a->sin6_addr);
    len = sizeof *a;
  } else {
    auto* a = reinterpret_cast<sockaddr_in*>(&addr);
    a->sin_family = AF_INET;
    a->sin_port = htons(endpoint_.port);
    inet_pton(AF_INET, endpoint_.address.c_str(), &a->sin_addr);
    len = sizeof *a;
  }
  const std::string where = "pose_source.listen " + std::string(health_.listen.data());
  if (bind(fd_, reinterpret_cast<const sockaddr*>(&addr), len) != 0) {
    const int e = errno;
    close(fd_);
    fd_ = -1;
    errno = e;
    Fail("cannot listen on " + where);
  }
  if (endpoint_.multicast) {
    // A real field's vision group (never joined by the tests).
    int rc = 0;
    if (endpoint_.ipv6) {
      ipv6_mreq m{};
      m.ipv6mr_multiaddr = reinterpret_cast<sockaddr_in6*>(&addr)->sin6_addr;
      rc = setsockopt(fd_, IPPROTO_IPV6, IPV6_JOIN_GROUP, &m, sizeof m);
    } else {
      ip_mreq m{};
      m.imr_multiaddr = reinterpret_cast<sockaddr_in*>(&addr)->sin_addr;
      m.imr_interface.s_addr = htonl(INADDR_ANY);
      if (!options_.source.interface.empty()) {
        inet_pton(AF_INET, options_.source.interface.c_str(), &m.imr_interface);
      }
      rc = setsockopt(fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &m, sizeof m);
    }
    if (rc != 0) {
      const int e = errno;
      close(fd_);
      fd_ = -1;
      errno = e;
      Fail("cannot join the multicast group of " + where);
    }
  }
  {  // the port actually bound (0: the system's choice)
    sockaddr_storage bound{};
    socklen_t blen = sizeof bound;
    if (getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &blen) == 0) {
      endpoint_.port = ntohs(endpoint_.ipv6 ? reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port
                                            : reinterpret_cast<sockaddr_in*>(&bound)->sin_port);
    }
  }
  stop_.store(false);
  receiver_ = std::thread([this] { ReceiveLoop(); });
  if (options_.priority > 0) {
    sched_param sp{};
    sp.sched_priority = options_.priority;
    pthread_setschedparam(receiver_.native_handle(), SCHED_FIFO, &sp);  // unprivileged: unchanged
  }
}

void NetPoseSource::Deactivate() {
  stop_.store(true);
  if (receiver_.joinable()) {
    receiver_.join();
    PublishHealth(MonotonicNs());  // the final counts, for the summary
  }
  if (fd_ >= 0) close(fd_);
  fd_ = -1;
}

void NetPoseSource::ReceiveLoop() {
  // One byte more than the largest datagram we take: a longer one shows as
  // MSG_TRUNC and is counted oversized, never parsed in part.
  std::array<std::uint8_t, kMaxDatagramBytes + 1> buffer{};
  while (!stop_.load(std::memory_order_relaxed)) {
    pollfd p{fd_, POLLIN, 0};
    const int ready = poll(&p, 1, 50);
    const std::int64_t now = MonotonicNs();
    if (ready > 0) {
      for (int k = 0; k < 4096; ++k) {  // drain, but come back to publish and look at stop_
        const ssize_t n = recv(fd_, buffer.data(), buffer.size(), MSG_TRUNC);
        if (n < 0) break;  // EAGAIN: drained (other errors: the next poll says)
        const std::int64_t arrival = MonotonicNs();
        const auto size = static_cast<std::size_t>(n);
        const bool truncated = size > buffer.size() - 1;
        Handle({buffer.data(), std::min(size, buffer.size())}, truncated, arrival);
      }
    }
    if (now - last_publish_ns_ >= kPublishEvery_ns) PublishHealth(MonotonicNs());
  }
}

bool NetPoseSource::TakeToken(std::int64_t now_ns) {
  // A token bucket: max_rate a second, a burst of a tenth of a second.
  const double rate = options_.source.max_rate_hz;
  const double burst = std::max(1.0, 0.1 * rate);
  if (tokens_at_ns_ != 0) {
    tokens_ = std::min(burst, tokens_ + rate * static_cast<double>(now_ns - tokens_at_ns_) * 1e-9);
  }
  tokens_at_ns_ = now_ns;
  if (tokens_ < 1.0) return false;
  tokens_ -= 1.0;
  return true;
}

void NetPoseSource::CountReject(PoseReject reason) {
  PoseSourceHealth& h = health_;
  switch (reason) {
    case PoseReject::kNone: break;
    case PoseReject::kMalformed: ++h.malformed; break;
    case PoseReject::kOversized: ++h.oversized; break;
    case PoseReject::kNoDetection: ++h.no_detection; break;
    case PoseReject::kCamera: ++h.camera; break;
    case PoseReject::kWrongRobot: ++h.wrong_robot; break;
    case PoseReject::kLowConfidence: ++h.low_confidence; break;
    case PoseReject::kNonFinite: ++h.non_finite; break;
    case PoseReject::kNoOrientation: ++h.no_orientation; break;
  }
}

DatagramOutcome NetPoseSource::Handle(std::span<const std::uint8_t> datagram, bool truncated,
                                      std::int64_t arrival_ns) {
  ++health_.datagrams;
  if (truncated || datagram.size() > kMaxDatagramBytes) {
    ++health_.oversized;
    return DatagramOutcome::kRejected;
  }
  PoseFix fix;
  double t_capture = NAN, t_sent = NAN;
  PoseReject reject = PoseReject::kNone;
  bool geometry = false;
  if (options_.source.type == PoseSourceType::kSslVision) {
    const SslDecoded d = DecodeSslVision(datagram, select_);
    geometry = d.geometry;
    if (geometry) ++health_.geometry;  // ignored: the field is the config's
    reject = d.reject;
    t_capture = d.t_capture_s;
    t_sent = d.t_sent_s;
    fix.pose = d.pose;
  } else {
    const UdpPoseDecoded d = DecodeUdpPose(datagram, options_.source.robot_id);
    reject = d.reject;
    t_capture = d.t_s;
    t_sent = std::isfinite(d.t_sent_s) ? d.t_sent_s : d.t_s;
    fix.pose = d.pose;
    fix.sigma_xy_m = d.sigma_xy;
    fix.sigma_h_rad = d.sigma_h;
  }
  // The sender's clock in ours: every datagram that says when it was sent
  // bounds the offset, ours or not (another robot's frame, a camera we do
  // not use). Sender times in ns: a Unix time (1.8e9 s) is 1.8e18 ns.
  const bool times_ok = std::abs(t_capture) < 9e9 && std::abs(t_sent) < 9e9;
  if (std::abs(t_sent) < 9e9) offset_.Add(std::llround(t_sent * 1e9), arrival_ns);
  if (reject == PoseReject::kNoDetection && geometry) return DatagramOutcome::kGeometry;
  if (reject != PoseReject::kNone) {
    CountReject(reject);
    return DatagramOutcome::kRejected;
  }
  if (!times_ok) {
    ++health_.non_finite;
    return DatagramOutcome::kRejected;
  }
  const FieldParams& f = options_.field;
  if (!(fix.pose.x >= f.x_min_m && fix.pose.x <= f.x_max_m && fix.pose.y >= f.y_min_m &&
        fix.pose.y <= f.y_max_m)) {
    ++health_.out_of_field;
    return DatagramOutcome::kOutOfField;
  }
  if (!TakeToken(arrival_ns)) {
    ++health_.flood;
    return DatagramOutcome::kFlood;
  }
  const std::int64_t capture_ns = std::llround(t_capture * 1e9) + offset_.offset_ns();
  fix.t_s = static_cast<double>(capture_ns - t0_ns_) * 1e-9;
  fix.arrival_s = static_cast<double>(arrival_ns - t0_ns_) * 1e-9;
  latencies_ms_[latency_count_ % latencies_ms_.size()] =
      static_cast<double>(arrival_ns - capture_ns) * 1e-6;
  ++latency_count_;
  if (!fixes_.TryPush(fix)) {
    ++health_.queue_full;
    return DatagramOutcome::kQueueFull;
  }
  ++health_.fixes;
  last_fix_ns_ = arrival_ns;
  return DatagramOutcome::kFix;
}

void NetPoseSource::PublishHealth(std::int64_t now_ns) {
  last_publish_ns_ = now_ns;
  PoseSourceHealth& h = health_;
  h.offset_valid = offset_.valid();
  h.clock_offset_s = offset_.valid() ? static_cast<double>(offset_.offset_ns()) * 1e-9 : NAN;
  const std::size_t n = std::min(latency_count_, latencies_ms_.size());
  h.latency_p50_ms = Quantile(latencies_ms_, n, 0.5);
  h.latency_p99_ms = Quantile(latencies_ms_, n, 0.99);
  h.last_fix_age_s = last_fix_ns_ != 0 ? static_cast<double>(now_ns - last_fix_ns_) * 1e-9 : NAN;
  // Fixes a second: against the snapshot of about a second ago.
  snapshots_[snapshot_head_] = {now_ns, h.fixes};
  snapshot_head_ = (snapshot_head_ + 1) % snapshots_.size();
  snapshot_count_ = std::min(snapshot_count_ + 1, snapshots_.size());
  const Snapshot& oldest =
      snapshots_[(snapshot_head_ + snapshots_.size() - snapshot_count_) % snapshots_.size()];
  h.fixes_per_s = now_ns > oldest.t_ns ? static_cast<double>(h.fixes - oldest.fixes) /
                                             (static_cast<double>(now_ns - oldest.t_ns) * 1e-9)
                                       : 0.0;
  published_.Write(h);
}

bool NetPoseSource::Poll(double /*now_s*/, PoseFix* out) { return fixes_.TryPop(out); }

bool NetPoseSource::ReadHealth(PoseSourceHealth* out) {
  published_.Update();
  *out = published_.front();
  return true;
}

}  // namespace diffctl
