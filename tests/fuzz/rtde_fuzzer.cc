// libFuzzer target for the RTDE parser: frames a byte stream and runs every decoder on every
// frame, in both protocol versions, with and without recipe ids. A crash, a sanitizer report
// or a read past the buffer (ASan) is a finding; rejections are the expected outcome.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "ur_io/rtde/codec.h"

using namespace lyapac::ur_io::rtde;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::span<const std::uint8_t> stream(data, size);
  static const std::vector<Recipe> recipes = {
      Recipe{1, {"timestamp", "actual_q"}, {DataType::kDouble, DataType::kVector6d}},
      Recipe{2,
             {"b", "u8", "u32", "u64", "i32", "v3", "v6i", "v6u"},
             {DataType::kBool, DataType::kUint8, DataType::kUint32, DataType::kUint64,
              DataType::kInt32, DataType::kVector3d, DataType::kVector6Int32,
              DataType::kVector6Uint32}}};
  std::size_t pos = 0;
  std::string why;
  DataPackage pkg;
  while (pos <= stream.size()) {
    FrameView f;
    std::size_t used = 0;
    FrameStatus st = NextFrame(stream.subspan(pos), &f, &used, &why);
    if (st != FrameStatus::kOk) break;
    for (std::uint16_t proto : {kProtocolV1, kProtocolV2}) {
      ProtocolVersionRequest pv;
      DecodeRequest(f, &pv, &why);
      SetupOutputsRequest so;
      DecodeRequest(f, proto, &so, &why);
      SetupInputsRequest si;
      DecodeRequest(f, &si, &why);
      DecodeEmptyRequest(f, f.type, &why);
      AcceptReply ar;
      DecodeAcceptReply(f, f.type, &ar, &why);
      ControllerVersion cv;
      DecodeReply(f, &cv, &why);
      SetupReply sr;
      DecodeSetupReply(f, f.type, proto, &sr, &why);
      TextMessage tm;
      if (DecodeTextMessage(f, proto, &tm, &why) && tm.message.size() <= 255 &&
          tm.source.size() <= 255) {
        // Whatever decodes must re-encode and decode to the same message.
        std::vector<std::uint8_t> again;
        EncodeTextMessage(tm, proto, &again);
        FrameView g;
        TextMessage tm2;
        if (!ParseSingleFrame(again, &g, &why) || !DecodeTextMessage(g, proto, &tm2, &why) ||
            tm2.message != tm.message || tm2.level != tm.level) {
          __builtin_trap();
        }
      }
    }
    DecodeDataPackage(f, true, recipes, &pkg, &why);
    DecodeDataPackage(f, false, std::span<const Recipe>(recipes.data(), 1), &pkg, &why);
    pos += used;
  }
  FrameView single;
  ParseSingleFrame(stream, &single, &why);
  return 0;
}
