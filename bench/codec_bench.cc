// Cost of the command protocol codec (io/protocol.h, docs/protocol.md): one
// request line parsed and validated, one reply encoded. Target: at least
// 200 000 ParseRequest calls a second on one core for typical commands.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "core/params.h"
#include "io/protocol.h"

namespace diffctl {
namespace {

// A 50-point follow_path: a circle of radius 1 m sampled every 7.2°.
std::string FollowPath50() {
  std::string line = R"({"cmd":"follow_path","v":0.3,"points":[)";
  for (int i = 0; i < 50; ++i) {
    const double a = 2.0 * M_PI * i / 50.0;
    char point[48];
    std::snprintf(point, sizeof point, "%s[%.4f,%.4f]", i == 0 ? "" : ",", std::cos(a),
                  std::sin(a));
    line += point;
  }
  line += R"(],"id":42})";
  return line;
}

std::string Line(int which) {
  switch (which) {
    case 0:
      return R"({"cmd":"set_velocity","v":0.3,"angle":0.5,"id":7})";
    case 1:
      return R"({"cmd":"set_point","x":1.2,"y":-0.4,"h":1.57,"id":"p-17"})";
    case 2:
      return R"({"cmd":"status"})";
    default:
      return FollowPath50();
  }
}

void BM_CodecParse(benchmark::State& state) {
  const Params params;
  const std::string line = Line(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    ParseResult result = ParseRequest(line, params);
    if (!result.ok) {
      state.SkipWithError(result.error.c_str());
      break;
    }
    benchmark::DoNotOptimize(result);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(line.size()));
  static const char* const kLabels[] = {"set_velocity+id", "set_point+id", "status",
                                        "follow_path_50"};
  state.SetLabel(kLabels[state.range(0)]);
}
BENCHMARK(BM_CodecParse)->DenseRange(0, 3);

// Replies: ok with an id, an error message with an id, a status-like object.
void BM_CodecEncode(benchmark::State& state) {
  const std::string error = "set_velocity: v = 0.9 m/s is outside [-0.5, 0.5] m/s (limits.v_max)";
  const std::string body =
      R"("ok":true,"pose":[0.12,-0.03,1.57],"mode":"ghost","target":[1.0,0.5,0.0])";
  for (auto _ : state) {
    std::string reply;
    switch (state.range(0)) {
      case 0:
        reply = EncodeOk("7");
        break;
      case 1:
        reply = EncodeError(error, "\"p-17\"");
        break;
      default:
        reply = EncodeObject(body, "7");
        break;
    }
    benchmark::DoNotOptimize(reply);
  }
  state.SetItemsProcessed(state.iterations());
  static const char* const kLabels[] = {"ok", "error", "object"};
  state.SetLabel(kLabels[state.range(0)]);
}
BENCHMARK(BM_CodecEncode)->DenseRange(0, 2);

}  // namespace
}  // namespace diffctl
