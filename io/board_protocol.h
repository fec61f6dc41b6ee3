// The motor board's wire protocol v1 (docs/board.md): COBS-framed messages
// with a CRC-16/CCITT-FALSE, between the host (io/board_drive.h) and a board
// (the reference firmware, io/board_emulator.h, or anyone's board built from
// docs/board.md). Pure functions and a byte-at-a-time frame decoder: no I/O,
// no allocation, fuzzable (fuzz/board_fuzz.cc).
//
// A decoded frame is `type` (u8), `body`, `crc` (u16, little-endian) over
// type and body, at most kMaxFrameBytes; on the wire it is COBS-encoded and
// followed by one 0x00. All integers little-endian, two's complement.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace diffctl::board {

inline constexpr std::uint8_t kProtocolVersion = 1;
/// Largest decoded frame (type + body + crc) [bytes].
inline constexpr std::size_t kMaxFrameBytes = 64;
/// Largest frame on the wire: COBS adds one byte per 254, then the 0x00.
inline constexpr std::size_t kMaxWireBytes = kMaxFrameBytes + 1 + 1;

enum class FrameType : std::uint8_t {
  kHello = 0x01,
  kConfig = 0x02,
  kDuty = 0x03,
  kStop = 0x04,
  kInfo = 0x81,
  kState = 0x82,
};

// CONFIG / INFO flags.
inline constexpr std::uint8_t kFlagInvertLeftEncoder = 1u << 0;
inline constexpr std::uint8_t kFlagInvertRightEncoder = 1u << 1;
inline constexpr std::uint8_t kFlagInvertLeftMotor = 1u << 2;
inline constexpr std::uint8_t kFlagInvertRightMotor = 1u << 3;
inline constexpr std::uint8_t kFlagBrake = 1u << 4;

// STATE status bits.
inline constexpr std::uint8_t kStatusWatchdog = 1u << 0;       // watchdog stop in force
inline constexpr std::uint8_t kStatusBadTransition = 1u << 1;  // impossible encoder transition
inline constexpr std::uint8_t kStatusRxError = 1u << 2;      // a receive error since the last STATE
inline constexpr std::uint8_t kStatusReset = 1u << 3;        // from power-up until the first HELLO
inline constexpr std::uint8_t kStatusClamped = 1u << 4;      // a duty was clamped
inline constexpr std::uint8_t kStatusOverCurrent = 1u << 5;  // where the board measures it

// Limits of CONFIG.
inline constexpr int kWatchdogMinMs = 10, kWatchdogMaxMs = 5000;
// The protocol's range for stream_period_us says 500–100 000, but the field
// is a u16: 65 535 µs is the longest period a CONFIG can carry.
inline constexpr int kStreamPeriodMinUs = 500, kStreamPeriodMaxUs = 65'535;
/// Duty units: 0.01 % of full PWM; ±kDutyFull is full forward / reverse.
inline constexpr int kDutyFull = 10'000;

// Defaults before any CONFIG.
inline constexpr int kDefaultWatchdogMs = 200;
inline constexpr int kDefaultStreamPeriodUs = 2000;

struct Hello {
  std::uint8_t protocol_version = kProtocolVersion;
};
struct Config {
  std::uint16_t watchdog_ms = kDefaultWatchdogMs;
  std::uint16_t stream_period_us = kDefaultStreamPeriodUs;
  std::uint8_t flags = 0;
};
struct Duty {
  std::uint8_t seq = 0;
  std::int16_t left = 0;  // 0.01 % units, −10 000…10 000
  std::int16_t right = 0;
};
struct Stop {};
struct Info {
  std::uint8_t protocol_version = kProtocolVersion;
  std::uint16_t watchdog_ms = kDefaultWatchdogMs;
  std::uint16_t stream_period_us = kDefaultStreamPeriodUs;
  std::uint8_t flags = 0;
  std::array<char, 8> firmware{};  // ASCII, NUL-padded
};
struct State {
  std::uint32_t t_us = 0;  // the board's clock when the counts were latched, wrapping
  std::int32_t count_left = 0, count_right = 0;  // accumulated edges, wrapping
  std::uint8_t last_seq = 0;
  std::uint16_t battery_mv = 0;
  std::uint8_t status = 0;
  std::uint8_t rx_errors = 0;  // modulo 256
};

// Body sizes (bytes after `type`, before `crc`).
inline constexpr std::size_t kHelloBody = 1, kConfigBody = 5, kDutyBody = 5, kStopBody = 0,
                             kInfoBody = 14, kStateBody = 17;

/// CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no final XOR
/// (check value of "123456789": 0x29B1).
std::uint16_t Crc16(std::span<const std::uint8_t> data);

/// COBS-encodes `in` (≤ 254·k bytes) into `out` without the trailing 0x00.
/// Returns the bytes written; 0 when `out` is too small.
std::size_t CobsEncode(std::span<const std::uint8_t> in, std::span<std::uint8_t> out);
/// Decodes one COBS block (no 0x00 in it) into `out`. Returns the bytes
/// written, or −1 for a bad encoding (a code pointing past the end, a 0x00)
/// or when `out` is too small.
int CobsDecode(std::span<const std::uint8_t> in, std::span<std::uint8_t> out);

/// A message on the wire: COBS-encoded frame and its 0x00.
struct Wire {
  std::array<std::uint8_t, kMaxWireBytes> bytes{};
  std::size_t size = 0;
  std::span<const std::uint8_t> view() const { return {bytes.data(), size}; }
};
Wire Encode(const Hello& m);
Wire Encode(const Config& m);
Wire Encode(const Duty& m);
Wire Encode(const Stop& m);
Wire Encode(const Info& m);
Wire Encode(const State& m);
/// A frame of any type and body (≤ kMaxFrameBytes − 3), its CRC added: for
/// tests and for extensions.
Wire EncodeFrame(std::uint8_t type, std::span<const std::uint8_t> body);

/// A frame whose COBS and CRC checked out: its type and body (the CRC removed).
struct Frame {
  std::uint8_t type = 0;
  std::array<std::uint8_t, kMaxFrameBytes> body{};
  std::size_t body_size = 0;
  std::span<const std::uint8_t> body_view() const { return {body.data(), body_size}; }
};

/// The body of a frame as its message: false when the type differs or the
/// body is shorter than the type needs (surplus bytes are ignored: a later
/// protocol may append fields).
bool Parse(const Frame& f, Hello* out);
bool Parse(const Frame& f, Config* out);
bool Parse(const Frame& f, Duty* out);
bool Parse(const Frame& f, Stop* out);
bool Parse(const Frame& f, Info* out);
bool Parse(const Frame& f, State* out);

/// Splits a byte stream into frames, one byte at a time. A frame with a bad
/// COBS encoding, a bad CRC, fewer than 3 decoded bytes or more than
/// kMaxFrameBytes is dropped and counted, as is garbage between delimiters
/// (it ends as such a frame). An empty frame (two 0x00 in a row, as a sender
/// sends to resynchronise) is neither a frame nor an error.
class FrameDecoder {
 public:
  /// Takes one byte; true when it completed a valid frame, now in *out.
  bool Push(std::uint8_t byte, Frame* out);
  /// Frames dropped since construction (the receiver's Reject()s included).
  std::uint64_t errors() const { return errors_; }
  /// The receiver drops a valid frame it cannot use (unknown type, short
  /// body): counted with the rest.
  void Reject() { ++errors_; }
  /// Forget a partial frame (after a reconnect).
  void Reset() {
    size_ = 0;
    overflow_ = false;
  }

 private:
  std::array<std::uint8_t, kMaxWireBytes> buffer_{};
  std::size_t size_ = 0;
  bool overflow_ = false;
  std::uint64_t errors_ = 0;
};

/// The name of STATE status bit `bit` (0…5: "watchdog", "bad_transition",
/// "rx_error", "reset", "clamped", "over_current"); "bit6", "bit7" beyond.
const char* StatusBitName(int bit);

/// Host duty [%] (−100…100) to board units, rounded and clamped.
std::int16_t DutyUnits(double duty_pct);

}  // namespace diffctl::board
