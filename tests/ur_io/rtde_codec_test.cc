#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "ur_io/rtde/codec.h"

namespace lyapac::ur_io::rtde {
namespace {

using Bytes = std::vector<std::uint8_t>;

FrameView Frame(const Bytes& b) {
  FrameView f;
  std::string why;
  EXPECT_TRUE(ParseSingleFrame(b, &f, &why)) << why;
  return f;
}

// The byte examples of ur-interface.md §1.4 (computed there from the published layouts).
TEST(RtdeCodec, MatchesTheDocumentedByteExamples) {
  Bytes b;
  EncodeRequest(ProtocolVersionRequest{2}, &b);
  EXPECT_EQ(b, (Bytes{0x00, 0x05, 0x56, 0x00, 0x02}));
  b.clear();
  EncodeAcceptReply(PackageType::kRequestProtocolVersion, {true}, &b);
  EXPECT_EQ(b, (Bytes{0x00, 0x04, 0x56, 0x01}));
  b.clear();
  EncodeRequestControllerVersion(&b);
  EXPECT_EQ(b, (Bytes{0x00, 0x03, 0x76}));
  b.clear();
  EncodeReply(ControllerVersion{3, 15, 7, 106331}, &b);
  ASSERT_EQ(b.size(), 19u);
  EXPECT_EQ(b[0], 0x00);
  EXPECT_EQ(b[1], 0x13);
  b.clear();
  EncodeRequest(SetupOutputsRequest{500.0, {"timestamp", "actual_q"}}, kProtocolV2, &b);
  Bytes head = {0x00, 0x1D, 0x4F, 0x40, 0x7F, 0x40, 0x00, 0x00, 0x00, 0x00, 0x00};
  ASSERT_EQ(b.size(), head.size() + 18);
  EXPECT_TRUE(std::equal(head.begin(), head.end(), b.begin()));
  EXPECT_EQ(std::string(b.begin() + 11, b.end()), "timestamp,actual_q");
  b.clear();
  EncodeRequest(SetupOutputsRequest{125.0, {"timestamp", "actual_q"}}, kProtocolV2, &b);
  EXPECT_EQ((Bytes(b.begin() + 3, b.begin() + 11)),
            (Bytes{0x40, 0x5F, 0x40, 0x00, 0x00, 0x00, 0x00, 0x00}));
  b.clear();
  EncodeSetupReply(PackageType::kSetupOutputs, {1, {"DOUBLE", "VECTOR6D"}}, kProtocolV2, &b);
  EXPECT_EQ(b[0], 0x00);
  EXPECT_EQ(b[1], 0x13);
  EXPECT_EQ(b[2], 0x4F);
  EXPECT_EQ(b[3], 0x01);
  EXPECT_EQ(std::string(b.begin() + 4, b.end()), "DOUBLE,VECTOR6D");
  Recipe r{1, {"timestamp", "actual_q"}, {DataType::kDouble, DataType::kVector6d}};
  b.clear();
  std::vector<Value> v = {1.5, std::array<double, 6>{1, 2, 3, 4, 5, 6}};
  EncodeDataPackage(r, v, true, &b);
  EXPECT_EQ(b.size(), 60u);
  // SDU speedJ package: int register + 8 doubles = 72 bytes.
  Recipe sdu{13, {}, {DataType::kInt32}};
  for (int i = 0; i < 8; ++i) sdu.types.push_back(DataType::kDouble);
  sdu.names.resize(9, "x");
  std::vector<Value> sv = {std::int32_t{9}};
  for (int i = 0; i < 8; ++i) sv.push_back(0.1 * i);
  b.clear();
  EncodeDataPackage(sdu, sv, true, &b);
  EXPECT_EQ(b.size(), 72u);
}

TEST(RtdeCodec, BigEndianLayoutOfEveryType) {
  Recipe r{7,
           {"b", "u8", "u32", "u64", "i32", "d", "v3", "v6", "v6i", "v6u"},
           {DataType::kBool, DataType::kUint8, DataType::kUint32, DataType::kUint64,
            DataType::kInt32, DataType::kDouble, DataType::kVector3d, DataType::kVector6d,
            DataType::kVector6Int32, DataType::kVector6Uint32}};
  std::vector<Value> v = {true,
                          std::uint8_t{0xAB},
                          std::uint32_t{0x01020304},
                          std::uint64_t{0x0102030405060708ull},
                          std::int32_t{-2},
                          1.0,
                          std::array<double, 3>{1.0, -2.0, 0.5},
                          std::array<double, 6>{0, 1, 2, 3, 4, 5},
                          std::array<std::int32_t, 6>{-1, 2, -3, 4, -5, 6},
                          std::array<std::uint32_t, 6>{1, 2, 3, 4, 5, 0xFFFFFFFFu}};
  Bytes b;
  EncodeDataPackage(r, v, true, &b);
  ASSERT_EQ(b.size(), 3 + 1 + r.FieldBytes());
  EXPECT_EQ(r.FieldBytes(), 1u + 1 + 4 + 8 + 4 + 8 + 24 + 48 + 24 + 24);
  EXPECT_EQ(b[3], 7);     // recipe id
  EXPECT_EQ(b[4], 1);     // bool
  EXPECT_EQ(b[5], 0xAB);  // uint8
  EXPECT_EQ((Bytes(b.begin() + 6, b.begin() + 10)), (Bytes{1, 2, 3, 4}));
  EXPECT_EQ((Bytes(b.begin() + 10, b.begin() + 18)), (Bytes{1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ((Bytes(b.begin() + 18, b.begin() + 22)), (Bytes{0xFF, 0xFF, 0xFF, 0xFE}));
  // 1.0 = 0x3FF0000000000000.
  EXPECT_EQ((Bytes(b.begin() + 22, b.begin() + 30)), (Bytes{0x3F, 0xF0, 0, 0, 0, 0, 0, 0}));

  DataPackage out;
  std::string why;
  ASSERT_TRUE(DecodeDataPackage(Frame(b), true, std::span<const Recipe>(&r, 1), &out, &why)) << why;
  EXPECT_EQ(out.recipe_id, 7);
  ASSERT_EQ(out.values.size(), v.size());
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_EQ(out.values[i], v[i]) << r.names[i];
}

TEST(RtdeCodec, EveryTypeRoundTripsRandomValuesIncludingExtremes) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> ud(-1e6, 1e6);
  for (int type = 0; type <= static_cast<int>(DataType::kVector6Uint32); ++type) {
    DataType t = static_cast<DataType>(type);
    EXPECT_EQ(DataTypeFromString(ToString(t)), t);
    EXPECT_EQ(TypeOf(ZeroValue(t)), t);
    for (int trial = 0; trial < 50; ++trial) {
      Value v = ZeroValue(t);
      std::uint64_t bits = rng();
      switch (t) {
        case DataType::kBool:
          v = (bits & 1) != 0;
          break;
        case DataType::kUint8:
          v = static_cast<std::uint8_t>(bits);
          break;
        case DataType::kUint32:
          v = static_cast<std::uint32_t>(bits);
          break;
        case DataType::kUint64:
          v = trial == 0 ? std::numeric_limits<std::uint64_t>::max() : bits;
          break;
        case DataType::kInt32:
          v = trial == 0 ? std::numeric_limits<std::int32_t>::min()
                         : static_cast<std::int32_t>(bits);
          break;
        case DataType::kDouble:
          v = trial == 0   ? std::numeric_limits<double>::denorm_min()
              : trial == 1 ? -std::numeric_limits<double>::max()
                           : ud(rng);
          break;
        case DataType::kVector3d:
          v = std::array<double, 3>{ud(rng), ud(rng), -0.0};
          break;
        case DataType::kVector6d: {
          std::array<double, 6> a;
          for (double& d : a) d = ud(rng);
          a[0] = std::numeric_limits<double>::infinity();  // the wire carries any binary64
          v = a;
          break;
        }
        case DataType::kVector6Int32: {
          std::array<std::int32_t, 6> a;
          for (auto& d : a) d = static_cast<std::int32_t>(rng());
          v = a;
          break;
        }
        case DataType::kVector6Uint32: {
          std::array<std::uint32_t, 6> a;
          for (auto& d : a) d = static_cast<std::uint32_t>(rng());
          v = a;
          break;
        }
      }
      Recipe r{3, {"x"}, {t}};
      Bytes b;
      EncodeDataPackage(r, std::span<const Value>(&v, 1), trial % 2 == 0, &b);
      EXPECT_EQ(b.size(), 3 + (trial % 2 == 0 ? 1u : 0u) + WireSize(t));
      DataPackage out;
      std::string why;
      ASSERT_TRUE(
          DecodeDataPackage(Frame(b), trial % 2 == 0, std::span<const Recipe>(&r, 1), &out, &why))
          << why;
      EXPECT_EQ(out.values[0], v) << ToString(t);
    }
  }
}

TEST(RtdeCodec, DoubleNaNBitPatternsSurvive) {
  Recipe r{1, {"d"}, {DataType::kDouble}};
  Value v = std::numeric_limits<double>::quiet_NaN();
  Bytes b;
  EncodeDataPackage(r, std::span<const Value>(&v, 1), true, &b);
  DataPackage out;
  std::string why;
  ASSERT_TRUE(DecodeDataPackage(Frame(b), true, std::span<const Recipe>(&r, 1), &out, &why));
  EXPECT_TRUE(std::isnan(std::get<double>(out.values[0])));
}

TEST(RtdeCodec, EveryPackageRoundTripsInBothProtocols) {
  for (std::uint16_t proto : {kProtocolV1, kProtocolV2}) {
    SCOPED_TRACE("protocol v" + std::to_string(proto));
    std::string why;
    Bytes b;
    EncodeRequest(ProtocolVersionRequest{proto}, &b);
    ProtocolVersionRequest pv;
    ASSERT_TRUE(DecodeRequest(Frame(b), &pv, &why)) << why;
    EXPECT_EQ(pv.version, proto);

    for (PackageType t :
         {PackageType::kRequestProtocolVersion, PackageType::kStart, PackageType::kPause}) {
      for (bool acc : {false, true}) {
        b.clear();
        EncodeAcceptReply(t, {acc}, &b);
        AcceptReply ar;
        ASSERT_TRUE(DecodeAcceptReply(Frame(b), t, &ar, &why)) << why;
        EXPECT_EQ(ar.accepted, acc);
      }
    }

    b.clear();
    EncodeRequestControllerVersion(&b);
    EXPECT_TRUE(DecodeEmptyRequest(Frame(b), PackageType::kGetUrcontrolVersion, &why)) << why;
    b.clear();
    EncodeReply(ControllerVersion{5, 11, 1, 108318}, &b);
    ControllerVersion cv;
    ASSERT_TRUE(DecodeReply(Frame(b), &cv, &why)) << why;
    EXPECT_EQ(cv.major, 5u);
    EXPECT_EQ(cv.minor, 11u);
    EXPECT_EQ(cv.bugfix, 1u);
    EXPECT_EQ(cv.build, 108318u);

    b.clear();
    EncodeRequestStart(&b);
    EXPECT_TRUE(DecodeEmptyRequest(Frame(b), PackageType::kStart, &why));
    b.clear();
    EncodeRequestPause(&b);
    EXPECT_TRUE(DecodeEmptyRequest(Frame(b), PackageType::kPause, &why));

    b.clear();
    SetupOutputsRequest so{250.0, {"timestamp", "actual_q", "safety_mode"}};
    EncodeRequest(so, proto, &b);
    SetupOutputsRequest so2;
    ASSERT_TRUE(DecodeRequest(Frame(b), proto, &so2, &why)) << why;
    EXPECT_EQ(so2.names, so.names);
    EXPECT_EQ(so2.frequency_hz, proto == kProtocolV2 ? 250.0 : 0.0);

    b.clear();
    SetupInputsRequest si{{"input_double_register_24", "input_int_register_24"}};
    EncodeRequest(si, &b);
    SetupInputsRequest si2;
    ASSERT_TRUE(DecodeRequest(Frame(b), &si2, &why)) << why;
    EXPECT_EQ(si2.names, si.names);

    for (PackageType t : {PackageType::kSetupOutputs, PackageType::kSetupInputs}) {
      b.clear();
      SetupReply sr{4, {"DOUBLE", "NOT_FOUND", "IN_USE"}};
      EncodeSetupReply(t, sr, proto, &b);
      SetupReply sr2;
      ASSERT_TRUE(DecodeSetupReply(Frame(b), t, proto, &sr2, &why)) << why;
      EXPECT_EQ(sr2.types, sr.types);
      bool has_id = t == PackageType::kSetupInputs || proto == kProtocolV2;
      EXPECT_EQ(sr2.recipe_id, has_id ? 4 : 1);
    }

    b.clear();
    TextMessage tm{"hello, controller", "lyapac", MessageLevel::kWarning};
    EncodeTextMessage(tm, proto, &b);
    TextMessage tm2;
    ASSERT_TRUE(DecodeTextMessage(Frame(b), proto, &tm2, &why)) << why;
    EXPECT_EQ(tm2.message, tm.message);
    EXPECT_EQ(tm2.level, tm.level);
    EXPECT_EQ(tm2.source, proto == kProtocolV2 ? tm.source : "");
  }
}

TEST(RtdeCodec, SplitListHandlesTheTrailingCommaOfSduUrRtde) {
  EXPECT_EQ(SplitList("a,b,"), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(SplitList("a,b"), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(SplitList(""), (std::vector<std::string>{}));
  EXPECT_EQ(SplitList("a,,b"), (std::vector<std::string>{"a", "", "b"}));
}

TEST(RtdeCodec, StreamFramingSplitsConcatenatedPackagesAndWaitsForPartialOnes) {
  Bytes b;
  EncodeRequestStart(&b);
  EncodeRequest(ProtocolVersionRequest{2}, &b);
  FrameView f;
  std::size_t used = 0;
  std::string why;
  for (std::size_t cut = 0; cut < 3; ++cut) {
    EXPECT_EQ(NextFrame(std::span(b.data(), cut), &f, &used, &why), FrameStatus::kNeedMore);
  }
  ASSERT_EQ(NextFrame(b, &f, &used, &why), FrameStatus::kOk);
  EXPECT_EQ(f.type, PackageType::kStart);
  EXPECT_EQ(used, 3u);
  std::span<const std::uint8_t> rest(b.data() + used, b.size() - used);
  EXPECT_EQ(NextFrame(rest.first(4), &f, &used, &why), FrameStatus::kNeedMore);
  ASSERT_EQ(NextFrame(rest, &f, &used, &why), FrameStatus::kOk);
  EXPECT_EQ(f.type, PackageType::kRequestProtocolVersion);
  EXPECT_EQ(f.payload.size(), 2u);
}

TEST(RtdeCodec, MalformedInputsAreRejectedWithAReason) {
  FrameView f;
  Bytes wire;  // the frame views it: it must outlive every use of f
  std::string why;
  std::size_t used = 0;
  // Size below the header.
  EXPECT_EQ(NextFrame(Bytes{0x00, 0x02, 0x56}, &f, &used, &why), FrameStatus::kMalformed);
  EXPECT_NE(why.find("below the 3-byte header"), std::string::npos) << why;
  // Oversize length.
  EXPECT_EQ(NextFrame(Bytes{0xFF, 0xFF, 0x55}, &f, &used, &why), FrameStatus::kMalformed);
  EXPECT_NE(why.find("exceeds the limit"), std::string::npos) << why;
  // Unknown type.
  EXPECT_EQ(NextFrame(Bytes{0x00, 0x03, 0x41}, &f, &used, &why), FrameStatus::kMalformed);
  EXPECT_NE(why.find("unknown package type byte 65"), std::string::npos) << why;
  // Truncated single package.
  EXPECT_FALSE(ParseSingleFrame(wire = Bytes{0x00, 0x05, 0x56, 0x00}, &f, &why));
  EXPECT_NE(why.find("truncated package"), std::string::npos) << why;
  EXPECT_FALSE(ParseSingleFrame(wire = Bytes{0x00}, &f, &why));
  EXPECT_NE(why.find("truncated header"), std::string::npos) << why;
  // Trailing bytes.
  EXPECT_FALSE(ParseSingleFrame(wire = Bytes{0x00, 0x03, 0x53, 0x00}, &f, &why));
  EXPECT_NE(why.find("trailing"), std::string::npos) << why;

  // Wrong payload sizes of fixed-size packages.
  ASSERT_TRUE(ParseSingleFrame(wire = Bytes{0x00, 0x05, 0x56, 0x01, 0x01}, &f, &why));
  AcceptReply ar;
  EXPECT_FALSE(DecodeAcceptReply(f, PackageType::kRequestProtocolVersion, &ar, &why));
  EXPECT_NE(why.find("expected 1 bytes, got 2"), std::string::npos) << why;
  ControllerVersion cv;
  ASSERT_TRUE(ParseSingleFrame(wire = Bytes{0x00, 0x07, 0x76, 0, 0, 0, 3}, &f, &why));
  EXPECT_FALSE(DecodeReply(f, &cv, &why));
  EXPECT_NE(why.find("expected 16 bytes"), std::string::npos) << why;
  // Wrong type for the decoder.
  ASSERT_TRUE(ParseSingleFrame(wire = Bytes{0x00, 0x03, 0x53}, &f, &why));
  EXPECT_FALSE(DecodeEmptyRequest(f, PackageType::kPause, &why));
  EXPECT_NE(why.find("expected a CONTROL_PACKAGE_PAUSE package"), std::string::npos) << why;
  // v2 setup outputs without a full frequency.
  ASSERT_TRUE(ParseSingleFrame(wire = Bytes{0x00, 0x05, 0x4F, 0x40, 0x5F}, &f, &why));
  SetupOutputsRequest so;
  EXPECT_FALSE(DecodeRequest(f, kProtocolV2, &so, &why));
  EXPECT_NE(why.find("8-byte frequency"), std::string::npos) << why;
  // Text message whose length byte points past the payload.
  ASSERT_TRUE(ParseSingleFrame(wire = Bytes{0x00, 0x06, 0x4D, 0x09, 'h', 'i'}, &f, &why));
  TextMessage tm;
  EXPECT_FALSE(DecodeTextMessage(f, kProtocolV2, &tm, &why));
  EXPECT_NE(why.find("lengths exceed"), std::string::npos) << why;
  // Text message with an invalid level.
  ASSERT_TRUE(ParseSingleFrame(wire = Bytes{0x00, 0x05, 0x4D, 0x07, 'x'}, &f, &why));
  EXPECT_FALSE(DecodeTextMessage(f, kProtocolV1, &tm, &why));
  EXPECT_NE(why.find("level"), std::string::npos) << why;

  // Data packages: wrong recipe id, wrong length, missing id, ambiguous v1 recipe.
  Recipe r{1, {"timestamp"}, {DataType::kDouble}};
  Bytes good;
  Value v = 2.0;
  EncodeDataPackage(r, std::span<const Value>(&v, 1), true, &good);
  Bytes wrong_id = good;
  wrong_id[3] = 9;
  DataPackage out;
  ASSERT_TRUE(ParseSingleFrame(wrong_id, &f, &why));
  EXPECT_FALSE(DecodeDataPackage(f, true, std::span<const Recipe>(&r, 1), &out, &why));
  EXPECT_NE(why.find("unknown recipe id 9"), std::string::npos) << why;
  Bytes short_pkg(good.begin(), good.end() - 1);
  short_pkg[1] = static_cast<std::uint8_t>(short_pkg.size());
  ASSERT_TRUE(ParseSingleFrame(short_pkg, &f, &why));
  EXPECT_FALSE(DecodeDataPackage(f, true, std::span<const Recipe>(&r, 1), &out, &why));
  EXPECT_NE(why.find("expected 8 field bytes, got 7"), std::string::npos) << why;
  ASSERT_TRUE(ParseSingleFrame(wire = Bytes{0x00, 0x03, 0x55}, &f, &why));
  EXPECT_FALSE(DecodeDataPackage(f, true, std::span<const Recipe>(&r, 1), &out, &why));
  EXPECT_NE(why.find("missing the recipe id"), std::string::npos) << why;
  std::vector<Recipe> two = {r, Recipe{2, {"x"}, {DataType::kBool}}};
  ASSERT_TRUE(ParseSingleFrame(good, &f, &why));
  EXPECT_FALSE(DecodeDataPackage(f, false, two, &out, &why));
  EXPECT_NE(why.find("exactly one recipe"), std::string::npos) << why;
}

TEST(RtdeCodec, EncoderRefusesWhatTheWireCannotCarry) {
  Recipe r{1, {"timestamp"}, {DataType::kDouble}};
  Bytes b;
  Value wrong = std::int32_t{1};
  EXPECT_THROW(EncodeDataPackage(r, std::span<const Value>(&wrong, 1), true, &b),
               std::invalid_argument);
  EXPECT_TRUE(b.empty());
  EXPECT_THROW(EncodeDataPackage(r, {}, true, &b), std::invalid_argument);
  TextMessage long_msg{std::string(300, 'x'), "s", MessageLevel::kInfo};
  EXPECT_THROW(EncodeTextMessage(long_msg, kProtocolV2, &b), std::invalid_argument);
  EXPECT_TRUE(b.empty());
  SetupInputsRequest huge;
  huge.names.assign(500, "input_double_register_24");
  EXPECT_THROW(EncodeRequest(huge, &b), std::invalid_argument);
  EXPECT_TRUE(b.empty());
  EXPECT_THROW(EncodeAcceptReply(PackageType::kDataPackage, {true}, &b), std::invalid_argument);
}

TEST(RtdeCodec, DecodingTheSameRecipeAgainReusesStorage) {
  Recipe r{1, {"actual_q", "timestamp"}, {DataType::kVector6d, DataType::kDouble}};
  std::vector<Value> v = {std::array<double, 6>{}, 0.0};
  Bytes b;
  EncodeDataPackage(r, v, true, &b);
  DataPackage out;
  std::string why;
  ASSERT_TRUE(DecodeDataPackage(Frame(b), true, std::span<const Recipe>(&r, 1), &out, &why));
  const Value* storage = out.values.data();
  ASSERT_TRUE(DecodeDataPackage(Frame(b), true, std::span<const Recipe>(&r, 1), &out, &why));
  EXPECT_EQ(out.values.data(), storage);
}

TEST(RtdeCodec, NamesRoundTrip) {
  for (std::uint8_t byte : {86, 118, 77, 85, 79, 73, 83, 80}) {
    std::optional<PackageType> t = PackageTypeFromByte(byte);
    ASSERT_TRUE(t.has_value());
    EXPECT_EQ(PackageTypeFromString(ToString(*t)), *t);
  }
  EXPECT_FALSE(PackageTypeFromByte(0).has_value());
  EXPECT_THROW(PackageTypeFromString("BOGUS"), std::invalid_argument);
  EXPECT_FALSE(DataTypeFromString("NOT_FOUND").has_value());
  EXPECT_FALSE(DataTypeFromString("IN_USE").has_value());
  EXPECT_EQ(ToString(MessageLevel::kError), "ERROR");
}

}  // namespace
}  // namespace lyapac::ur_io::rtde
