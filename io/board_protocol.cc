#include "io/board_protocol.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace diffctl::board {
namespace {

// Little-endian writers and readers over a byte cursor.
class Writer {
 public:
  explicit Writer(std::uint8_t* p) : p_(p) {}
  void U8(std::uint8_t v) { *p_++ = v; }
  void U16(std::uint16_t v) {
    U8(static_cast<std::uint8_t>(v & 0xFF));
    U8(static_cast<std::uint8_t>(v >> 8));
  }
  void U32(std::uint32_t v) {
    U16(static_cast<std::uint16_t>(v & 0xFFFF));
    U16(static_cast<std::uint16_t>(v >> 16));
  }
  void I16(std::int16_t v) { U16(static_cast<std::uint16_t>(v)); }
  void I32(std::int32_t v) { U32(static_cast<std::uint32_t>(v)); }
  void Bytes(const char* s, std::size_t n) {
    std::memcpy(p_, s, n);
    p_ += n;
  }
  std::uint8_t* at() const { return p_; }

 private:
  std::uint8_t* p_;
};

class Reader {
 public:
  explicit Reader(const std::uint8_t* p) : p_(p) {}
  std::uint8_t U8() { return *p_++; }
  std::uint16_t U16() {
    const std::uint16_t lo = U8();
    return static_cast<std::uint16_t>(lo | (static_cast<std::uint16_t>(U8()) << 8));
  }
  std::uint32_t U32() {
    const std::uint32_t lo = U16();
    return lo | (static_cast<std::uint32_t>(U16()) << 16);
  }
  std::int16_t I16() { return static_cast<std::int16_t>(U16()); }
  std::int32_t I32() { return static_cast<std::int32_t>(U32()); }
  void Bytes(char* out, std::size_t n) {
    std::memcpy(out, p_, n);
    p_ += n;
  }

 private:
  const std::uint8_t* p_;
};

// type + body + crc, COBS-encoded, then the 0x00.
Wire Finish(std::uint8_t type, const std::uint8_t* body, std::size_t body_size) {
  std::array<std::uint8_t, kMaxFrameBytes> frame{};
  const std::size_t n = std::min(body_size, kMaxFrameBytes - 3);
  frame[0] = type;
  if (n > 0) std::memcpy(frame.data() + 1, body, n);  // an empty body may have no pointer
  const std::uint16_t crc = Crc16({frame.data(), n + 1});
  frame[n + 1] = static_cast<std::uint8_t>(crc & 0xFF);
  frame[n + 2] = static_cast<std::uint8_t>(crc >> 8);
  Wire w;
  w.size = CobsEncode({frame.data(), n + 3}, {w.bytes.data(), w.bytes.size() - 1});
  w.bytes[w.size++] = 0x00;
  return w;
}

template <std::size_t N, class F>
Wire Build(FrameType type, F&& fill) {
  std::array<std::uint8_t, N + 1> body{};  // +1: N may be 0
  Writer w(body.data());
  fill(w);
  return Finish(static_cast<std::uint8_t>(type), body.data(), N);
}

bool Body(const Frame& f, FrameType type, std::size_t need) {
  return f.type == static_cast<std::uint8_t>(type) && f.body_size >= need;
}

}  // namespace

std::uint16_t Crc16(std::span<const std::uint8_t> data) {
  std::uint16_t crc = 0xFFFF;
  for (const std::uint8_t byte : data) {
    crc ^= static_cast<std::uint16_t>(byte) << 8;
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x8000) != 0 ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021)
                                : static_cast<std::uint16_t>(crc << 1);
    }
  }
  return crc;
}

std::size_t CobsEncode(std::span<const std::uint8_t> in, std::span<std::uint8_t> out) {
  // Worst case: one code byte per 254 data bytes, plus the first.
  if (out.size() < in.size() + in.size() / 254 + 1) return 0;
  std::size_t code_at = 0, o = 1;
  std::uint8_t code = 1;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const std::uint8_t byte = in[i];
    if (byte == 0) {
      out[code_at] = code;
      code_at = o++;
      code = 1;
      continue;
    }
    out[o++] = byte;
    if (++code == 0xFF) {
      out[code_at] = code;
      if (i + 1 == in.size()) return o;  // a full block that ends the data: no code after it
      code_at = o++;
      code = 1;
    }
  }
  out[code_at] = code;
  return o;
}

int CobsDecode(std::span<const std::uint8_t> in, std::span<std::uint8_t> out) {
  std::size_t i = 0, o = 0;
  while (i < in.size()) {
    const std::uint8_t code = in[i++];
    if (code == 0) return -1;
    const std::size_t run = code - 1u;
    if (i + run > in.size() || o + run > out.size()) return -1;
    for (std::size_t k = 0; k < run; ++k) {
      if (in[i] == 0) return -1;
      out[o++] = in[i++];
    }
    // A code below 0xFF stands for a 0x00 after its run, unless the block ends.
    if (code != 0xFF && i < in.size()) {
      if (o >= out.size()) return -1;
      out[o++] = 0;
    }
  }
  return static_cast<int>(o);
}

Wire Encode(const Hello& m) {
  return Build<kHelloBody>(FrameType::kHello, [&](Writer& w) { w.U8(m.protocol_version); });
}
Wire Encode(const Config& m) {
  return Build<kConfigBody>(FrameType::kConfig, [&](Writer& w) {
    w.U16(m.watchdog_ms);
    w.U16(m.stream_period_us);
    w.U8(m.flags);
  });
}
Wire Encode(const Duty& m) {
  return Build<kDutyBody>(FrameType::kDuty, [&](Writer& w) {
    w.U8(m.seq);
    w.I16(m.left);
    w.I16(m.right);
  });
}
Wire Encode(const Stop&) {
  return Build<kStopBody>(FrameType::kStop, [](Writer&) {});
}
Wire Encode(const Info& m) {
  return Build<kInfoBody>(FrameType::kInfo, [&](Writer& w) {
    w.U8(m.protocol_version);
    w.U16(m.watchdog_ms);
    w.U16(m.stream_period_us);
    w.U8(m.flags);
    w.Bytes(m.firmware.data(), m.firmware.size());
  });
}
Wire Encode(const State& m) {
  return Build<kStateBody>(FrameType::kState, [&](Writer& w) {
    w.U32(m.t_us);
    w.I32(m.count_left);
    w.I32(m.count_right);
    w.U8(m.last_seq);
    w.U16(m.battery_mv);
    w.U8(m.status);
    w.U8(m.rx_errors);
  });
}
Wire EncodeFrame(std::uint8_t type, std::span<const std::uint8_t> body) {
  return Finish(type, body.data(), body.size());
}

bool Parse(const Frame& f, Hello* out) {
  if (!Body(f, FrameType::kHello, kHelloBody)) return false;
  out->protocol_version = f.body[0];
  return true;
}
bool Parse(const Frame& f, Config* out) {
  if (!Body(f, FrameType::kConfig, kConfigBody)) return false;
  Reader r(f.body.data());
  out->watchdog_ms = r.U16();
  out->stream_period_us = r.U16();
  out->flags = r.U8();
  return true;
}
bool Parse(const Frame& f, Duty* out) {
  if (!Body(f, FrameType::kDuty, kDutyBody)) return false;
  Reader r(f.body.data());
  out->seq = r.U8();
  out->left = r.I16();
  out->right = r.I16();
  return true;
}
bool Parse(const Frame& f, Stop*) { return Body(f, FrameType::kStop, kStopBody); }
bool Parse(const Frame& f, Info* out) {
  if (!Body(f, FrameType::kInfo, kInfoBody)) return false;
  Reader r(f.body.data());
  out->protocol_version = r.U8();
  out->watchdog_ms = r.U16();
  out->stream_period_us = r.U16();
  out->flags = r.U8();
  r.Bytes(out->firmware.data(), out->firmware.size());
  return true;
}
bool Parse(const Frame& f, State* out) {
  if (!Body(f, FrameType::kState, kStateBody)) return false;
  Reader r(f.body.data());
  out->t_us = r.U32();
  out->count_left = r.I32();
  out->count_right = r.I32();
  out->last_seq = r.U8();
  out->battery_mv = r.U16();
  out->status = r.U8();
  out->rx_errors = r.U8();
  return true;
}

bool FrameDecoder::Push(std::uint8_t byte, Frame* out) {
  if (byte != 0x00) {
    if (size_ < buffer_.size()) {
      buffer_[size_++] = byte;
    } else {
      overflow_ = true;  // counted once, at its delimiter
    }
    return false;
  }
  const std::size_t n = size_;
  const bool overflow = overflow_;
  Reset();
  if (n == 0 && !overflow) return false;  // an empty frame: resynchronisation
  std::array<std::uint8_t, kMaxFrameBytes + 1> frame{};
  const int m = overflow ? -1 : CobsDecode({buffer_.data(), n}, frame);
  if (m < 3 || static_cast<std::size_t>(m) > kMaxFrameBytes) {
    ++errors_;
    return false;
  }
  const std::size_t len = static_cast<std::size_t>(m);
  const std::uint16_t crc = static_cast<std::uint16_t>(
      frame[len - 2] | (static_cast<std::uint16_t>(frame[len - 1]) << 8));
  if (Crc16({frame.data(), len - 2}) != crc) {
    ++errors_;
    return false;
  }
  out->type = frame[0];
  out->body_size = len - 3;
  std::copy(frame.begin() + 1, frame.begin() + static_cast<std::ptrdiff_t>(len - 2),
            out->body.begin());
  return true;
}

const char* StatusBitName(int bit) {
  static constexpr const char* kNames[8] = {"watchdog", "bad_transition", "rx_error", "reset",
                                            "clamped",  "over_current",   "bit6",     "bit7"};
  return bit >= 0 && bit < 8 ? kNames[bit] : "?";
}

std::int16_t DutyUnits(double duty_pct) {
  if (!std::isfinite(duty_pct)) return 0;
  const double units =
      std::clamp(duty_pct * (kDutyFull / 100.0), -double{kDutyFull}, double{kDutyFull});
  return static_cast<std::int16_t>(std::lround(units));
}

}  // namespace diffctl::board
