// The codec on the real sequences of ../shared/data (skipped where absent):
// round trips, encoder reconstruction equal to the decoder's output, and
// error falling as quality rises.
#include <gtest/gtest.h>

#include <cstring>

#include "meshseq/codec/decoder.h"
#include "meshseq/codec/encoder.h"
#include "meshseq/io/formats.h"
#include "meshseq/testing/testing.h"

namespace meshseq::codec {
namespace {

using testing::CollectSink;

class RealData : public ::testing::TestWithParam<const char*> {};

TEST_P(RealData, RoundTripsBitExactlyWithErrorFallingAsQualityRises) {
  const std::string name = GetParam();
  MESHSEQ_REQUIRE_DATA(pc2, name + "/" + name + ".pc2");
  MESHSEQ_REQUIRE_DATA(obj, name + "/" + name + ".obj");
  io::SourceOptions so;
  so.mesh_path = obj;
  auto source = io::open_source(pc2, so);
  ASSERT_TRUE(source.ok()) << source.status().message();
  for (Profile profile : {Profile::kPaper, Profile::kDefault}) {
    double previous_kg = 1e9;
    for (double quality : {7.0, 9.0, 11.0}) {
      EncoderOptions o;
      o.profile = profile;
      o.quality = quality;
      std::vector<uint8_t> bytes;
      CollectSink recon;
      auto r = encode_memory(**source, &bytes, o, &recon);
      ASSERT_TRUE(r.ok()) << r.status().message();
      auto d = Decoder::open(bytes, {}, name + ".msq");
      ASSERT_TRUE(d.ok()) << d.status().message();
      EXPECT_TRUE(same_faces(*d->connectivity(), *(*source)->connectivity()));
      const size_t stride = d->info().floats_per_frame();
      std::vector<float> frame(stride);
      for (uint32_t k = 0; k < d->info().frame_count; ++k) {
        ASSERT_TRUE(d->read_frame(k, frame).ok());
        ASSERT_EQ(std::memcmp(frame.data(), recon.frames.data() + k * stride, stride * sizeof(float)), 0)
            << name << " frame " << k;
      }
      EXPECT_LT(r->error.kg_error_percent, previous_kg) << name << " quality " << quality;
      previous_kg = r->error.kg_error_percent;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Sequences, RealData, ::testing::Values("chicken", "cow", "horse-gallop", "samba"),
                         [](const auto& p) {
                           std::string n = p.param;
                           for (char& c : n) c = c == '-' ? '_' : c;
                           return n;
                         });

}  // namespace
}  // namespace meshseq::codec
