// libFuzzer target of the motor board's wire protocol (io/board_protocol.h,
// docs/board.md): arbitrary bytes through a FrameDecoder, every frame parsed
// as each of the six messages, every parsed message re-encoded and decoded
// again; COBS on the raw blocks between zeros. A violated invariant traps (a
// finding), as does any crash or sanitizer report.
//
// Invariants: each non-empty run of bytes ended by a 0x00 gives exactly one
// frame or one error, a frame exactly when the run is a COBS block of 3 to
// kMaxFrameBytes decoded bytes whose CRC checks out; a frame re-encodes with
// EncodeFrame to the very run it came from; at most one Parse accepts a frame
// (the one of its type, when the body is long enough); a parsed message's
// wire decodes to one frame of the same type, its body the first bytes of the
// original body, which parses to the same fields; CobsDecode of a block, when
// it succeeds, is undone by CobsEncode (the same block, but for a redundant
// final 01 after a full 0xFF block), and fails with one byte less room.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <span>
#include <tuple>
#include <vector>

#include "io/board_protocol.h"

namespace {

using namespace diffctl::board;

void Check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "board_fuzz invariant violated: %s\n", what);
  __builtin_trap();
}

bool Equal(std::span<const std::uint8_t> a, std::span<const std::uint8_t> b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end());
}

// Each message's fields, to compare.
auto Fields(const Hello& m) { return std::tie(m.protocol_version); }
auto Fields(const Config& m) { return std::tie(m.watchdog_ms, m.stream_period_us, m.flags); }
auto Fields(const Duty& m) { return std::tie(m.seq, m.left, m.right); }
auto Fields(const Stop&) { return std::tuple<>(); }
auto Fields(const Info& m) {
  return std::tie(m.protocol_version, m.watchdog_ms, m.stream_period_us, m.flags, m.firmware);
}
auto Fields(const State& m) {
  return std::tie(m.t_us, m.count_left, m.count_right, m.last_seq, m.battery_mv, m.status,
                  m.rx_errors);
}

// Wire bytes through a fresh decoder: the frame, which must come at the last byte.
Frame DecodeOne(const Wire& w) {
  Check(w.size >= 2 && w.size <= kMaxWireBytes, "wire size");
  Check(w.bytes[w.size - 1] == 0x00, "wire does not end in 0x00");
  FrameDecoder d;
  Frame f;
  for (std::size_t i = 0; i + 1 < w.size; ++i) {
    Check(w.bytes[i] != 0x00, "0x00 inside a wire");
    Check(!d.Push(w.bytes[i], &f), "frame before its delimiter");
  }
  Check(d.Push(0x00, &f), "an encoded wire does not decode");
  Check(d.errors() == 0, "an encoded wire counted as an error");
  return f;
}

// Parses `f` as M; when it is one, re-encodes and checks the round trip. 1 when parsed.
template <class M>
int ParseAndRecode(const Frame& f, FrameType type, std::size_t body) {
  M m;
  if (!Parse(f, &m)) return 0;
  Check(f.type == static_cast<std::uint8_t>(type), "parsed a frame of another type");
  Check(f.body_size >= body, "parsed a short body");
  const Frame g = DecodeOne(Encode(m));
  Check(g.type == f.type, "re-encoded type differs");
  Check(g.body_size == body, "re-encoded body size");
  Check(Equal(g.body_view(), f.body_view().first(body)), "re-encoded body differs");
  M back;
  Check(Parse(g, &back), "re-encoded message does not parse");
  Check(Fields(back) == Fields(m), "re-encoded fields differ");
  return 1;
}

bool KnownAndLongEnough(const Frame& f) {
  switch (static_cast<FrameType>(f.type)) {
    case FrameType::kHello:
      return f.body_size >= kHelloBody;
    case FrameType::kConfig:
      return f.body_size >= kConfigBody;
    case FrameType::kDuty:
      return f.body_size >= kDutyBody;
    case FrameType::kStop:
      return f.body_size >= kStopBody;
    case FrameType::kInfo:
      return f.body_size >= kInfoBody;
    case FrameType::kState:
      return f.body_size >= kStateBody;
  }
  return false;
}

void CheckFrame(const Frame& f, std::span<const std::uint8_t> run) {
  Check(f.body_size <= kMaxFrameBytes - 3, "frame body too long");
  // The COBS of a frame this short has one form: EncodeFrame gives back the run.
  const Wire w = EncodeFrame(f.type, f.body_view());
  Check(w.size == run.size() + 1 && Equal(w.view().first(run.size()), run),
        "EncodeFrame of a frame differs from its run");
  const int parsed = ParseAndRecode<Hello>(f, FrameType::kHello, kHelloBody) +
                     ParseAndRecode<Config>(f, FrameType::kConfig, kConfigBody) +
                     ParseAndRecode<Duty>(f, FrameType::kDuty, kDutyBody) +
                     ParseAndRecode<Stop>(f, FrameType::kStop, kStopBody) +
                     ParseAndRecode<Info>(f, FrameType::kInfo, kInfoBody) +
                     ParseAndRecode<State>(f, FrameType::kState, kStateBody);
  Check(parsed == (KnownAndLongEnough(f) ? 1 : 0), "Parse accepted the wrong frames");
}

// What the decoder must make of a non-empty run: a frame or not.
bool ReferenceValid(std::span<const std::uint8_t> run) {
  if (run.size() > kMaxWireBytes) return false;
  std::uint8_t frame[kMaxFrameBytes];
  const int n = CobsDecode(run, frame);
  if (n < 3) return false;
  const std::size_t len = static_cast<std::size_t>(n);
  const std::uint16_t crc = static_cast<std::uint16_t>(frame[len - 2] | frame[len - 1] << 8);
  return Crc16({frame, len - 2}) == crc;
}

// CobsDecode of one block between zeros and, on success, back through CobsEncode.
void CheckCobsBlock(std::span<const std::uint8_t> block) {
  std::vector<std::uint8_t> out(block.size());
  const int n = CobsDecode(block, out);
  if (n < 0) return;
  const std::size_t len = static_cast<std::size_t>(n);
  Check(len < block.size(), "decoded longer than its block");
  if (len > 0) {
    Check(CobsDecode(block, std::span(out).first(len - 1)) == -1, "decoded into too little room");
  }
  out.resize(len);
  std::vector<std::uint8_t> enc(len + len / 254 + 1);
  const std::size_t m = CobsEncode(out, enc);
  Check(m > 0 && m <= enc.size(), "CobsEncode size");
  enc.resize(m);
  Check(std::find(enc.begin(), enc.end(), 0x00) == enc.end(), "0x00 in a COBS encoding");
  std::vector<std::uint8_t> again(len);
  Check(CobsDecode(enc, again) == n && again == out, "CobsEncode does not round-trip");
  // The same block, unless the block ends in a redundant 01 after a full 0xFF block.
  std::uint8_t last = 0, before = 0;
  for (std::size_t i = 0; i < block.size(); i += block[i]) {
    before = last;
    last = block[i];
  }
  const bool redundant = last == 0x01 && before == 0xFF;
  Check(Equal(enc, redundant ? block.first(block.size() - 1) : block),
        "CobsEncode is not the block decoded");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> input(data, size);

  // The stream, one byte at a time; each run ended by a 0x00 checked against the reference.
  FrameDecoder decoder;
  Frame frame;
  std::size_t start = 0, runs = 0, frames = 0;
  for (std::size_t i = 0; i < size; ++i) {
    const bool got = decoder.Push(data[i], &frame);
    if (data[i] != 0x00) {
      Check(!got, "frame before a delimiter");
      continue;
    }
    const std::span<const std::uint8_t> run = input.subspan(start, i - start);
    start = i + 1;
    if (run.empty()) {
      Check(!got, "frame from an empty run");
      continue;
    }
    ++runs;
    Check(got == ReferenceValid(run), "decoder differs from the reference");
    if (got) {
      ++frames;
      CheckFrame(frame, run);
    }
  }
  Check(frames + decoder.errors() == runs, "not one frame or one error per run");

  // COBS on every non-empty block between zeros, the unterminated tail included.
  start = 0;
  for (std::size_t i = 0; i <= size; ++i) {
    if (i < size && data[i] != 0x00) continue;
    if (i > start) CheckCobsBlock(input.subspan(start, i - start));
    start = i + 1;
  }

  // The input as data: COBS round trip, and as a frame's type and body.
  std::vector<std::uint8_t> enc(size + size / 254 + 1), dec(size);
  const std::size_t m = CobsEncode(input, enc);
  Check(m > 0 && CobsDecode(std::span(enc).first(m), dec) == static_cast<int>(size) &&
            std::equal(dec.begin(), dec.end(), data),
        "CobsEncode of the input does not round-trip");
  if (size > 0) {
    const std::span<const std::uint8_t> body =
        input.subspan(1, std::min(size - 1, kMaxFrameBytes - 3));
    const Frame f = DecodeOne(EncodeFrame(data[0], body));
    Check(f.type == data[0] && Equal(f.body_view(), body), "EncodeFrame does not round-trip");
  }
  return 0;
}
