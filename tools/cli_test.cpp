// The codec commands end to end: encode, decode, info on .msq, demo.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "meshseq/io/formats.h"
#include "meshseq/sample/sample.h"
#include "meshseq/testing/testing.h"

namespace meshseq {
namespace {

using testing::run_meshseq;
using testing::TempDir;

std::string write_sample(const TempDir& dir) {
  Sequence s = make_sample_animation({16, 12, 40});
  const std::string path = dir.file("in.glb");
  auto src = make_memory_source(s);
  auto sink = io::open_sink(path, s.info, &s.connectivity);
  EXPECT_TRUE(sink.ok());
  EXPECT_TRUE(copy_frames(*src, **sink).ok());
  return path;
}

void expect_one_error_line(const testing::CommandResult& r, const std::string& needle) {
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
}

TEST(CodecCli, EncodeDecodeInfoAndEval) {
  TempDir dir;
  const std::string in = write_sample(dir);
  const std::string msq = dir.file("out.msq"), report = dir.file("r.json"), out = dir.file("out.pc2");
  auto e = run_meshseq({"encode", "-i", in, "-o", msq, "--kg", "0.5", "-r", report});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  // One summary line: bytes, bpvf, ratio, seconds, KG error.
  EXPECT_EQ(std::count(e.out.begin(), e.out.end(), '\n'), 1) << e.out;
  for (const char* word : {"bytes", "bpvf", "smaller than float32", " s, ", "KG error"}) {
    EXPECT_NE(e.out.find(word), std::string::npos) << word << " in " << e.out;
  }
  auto j = nlohmann::json::parse(testing::read_bytes(report));
  for (const char* key : {"frames", "vertices", "faces", "bytes", "bpvf", "kg_error_percent", "max_abs_error", "rmse",
                          "psnr_db", "encode_seconds", "bits"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_NEAR(j["kg_error_percent"].get<double>(), 0.5, 0.025);
  EXPECT_EQ(j["bits"]["total"].get<uint64_t>(), 8 * j["bytes"].get<uint64_t>());

  auto info = run_meshseq({"info", "-i", msq, "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  auto ij = nlohmann::json::parse(info.out);
  EXPECT_EQ(ij["frames"], 40);
  EXPECT_EQ(ij["bytes"], j["bytes"]);
  uint64_t parts = 0;
  for (const char* part :
       {"header", "connectivity", "permutation", "compensation", "lf", "hf", "basis", "coefficients"}) {
    ASSERT_TRUE(ij["bits"].contains(part)) << part;
    parts += ij["bits"][part].get<uint64_t>();
  }
  EXPECT_EQ(parts, ij["bits"]["total"].get<uint64_t>());
  EXPECT_EQ(ij["bits"]["total"].get<uint64_t>(), 8 * ij["bytes"].get<uint64_t>());

  auto d = run_meshseq({"decode", "-i", msq, "-o", out});
  ASSERT_EQ(d.exit_code, 0) << d.err;
  auto ev = run_meshseq({"eval", "-i", in, "-t", out, "--json"});
  ASSERT_EQ(ev.exit_code, 0) << ev.err;
  EXPECT_NEAR(nlohmann::json::parse(ev.out)["kg_error_percent"].get<double>(), j["kg_error_percent"].get<double>(),
              1e-9);
  // An existing output is refused without -y, and left as it was.
  const auto before = testing::read_bytes(out);
  expect_one_error_line(run_meshseq({"decode", "-i", msq, "-o", out}), "use -y");
  EXPECT_EQ(testing::read_bytes(out), before);
  EXPECT_EQ(run_meshseq({"decode", "-i", msq, "-o", out, "-y"}).exit_code, 0);
}

// -v into a pipe (not a terminal): one progress line per update, each ending
// with a newline, the last at 100 %; no carriage returns.
TEST(CodecCli, VerboseProgressIntoAPipeIsOneLinePerUpdate) {
  TempDir dir;
  const std::string in = write_sample(dir);
  auto e = run_meshseq({"encode", "-i", in, "-o", dir.file("v.msq"), "--quality", "6", "--transform", "lifting",
                        "--gof", "8", "--levels", "3", "-v"});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_EQ(e.err.find('\r'), std::string::npos) << e.err;
  // 40 frames in GOFs of 8: five updates.
  EXPECT_EQ(std::count(e.err.begin(), e.err.end(), '\n'), 5) << e.err;
  EXPECT_NE(e.err.find("meshseq: encoded 40 of 40 frames (100 %)\n"), std::string::npos) << e.err;
}

// The encode report and `info` list every subband: step, model (GGD sigma
// and shape), predicted bits, and the actual bits of each level's stream.
TEST(CodecCli, SubbandReportsInEncodeAndInfo) {
  TempDir dir;
  const std::string in = write_sample(dir);
  for (const char* profile : {"default", "paper"}) {
    for (std::vector<std::string> mode : {std::vector<std::string>{"--bpvf", "3"}, {"--kg", "0.5"}}) {
      SCOPED_TRACE(std::string(profile) + " " + mode[0]);
      const std::string msq = dir.file("m.msq"), report = dir.file("m.json");
      std::vector<std::string> args{"encode", "-i",           in,   "-o",   msq,           "-y",     "--profile",
                                    profile,  "--keep-model", "-r", report, "--transform", "lifting"};
      args.insert(args.end(), mode.begin(), mode.end());
      auto e = run_meshseq(args);
      ASSERT_EQ(e.exit_code, 0) << e.err;
      auto j = nlohmann::json::parse(testing::read_bytes(report));
      const size_t levels = j["levels"].get<size_t>();
      ASSERT_TRUE(j.contains("subbands"));
      ASSERT_TRUE(j.contains("streams"));
      const auto& subbands = j["subbands"];
      const auto& streams = j["streams"];
      // Per GOF: LF and each HF level, x y z each.
      const size_t gofs = (j["frames"].get<size_t>() + j["gof"].get<size_t>() - 1) / j["gof"].get<size_t>();
      ASSERT_EQ(subbands.size(), gofs * 3 * (levels + 1));
      ASSERT_EQ(streams.size(), gofs * (levels + 1));
      for (const auto& s : subbands) {
        for (const char* key : {"gof", "level", "band", "axis", "step", "sigma", "shape", "rate_sigma", "rate_shape",
                                "predicted_bits", "correction"}) {
          EXPECT_TRUE(s.contains(key)) << key;
        }
        EXPECT_GT(s["step"].get<double>(), 0.0);
        EXPECT_GE(s["sigma"].get<double>(), 0.0);
        EXPECT_EQ(s["rate_sigma"].is_null(), std::string(profile) == "paper");
      }
      const uint64_t bits_streams = j["bits"]["lf"].get<uint64_t>() + j["bits"]["hf"].get<uint64_t>();
      EXPECT_EQ(j["actual_stream_bits_total"].get<uint64_t>(), bits_streams);
      const double predicted = j["predicted_bits_total"].get<double>();
      EXPECT_GT(predicted, 0.7 * bits_streams);
      EXPECT_LT(predicted, 1.3 * bits_streams);
      EXPECT_GT(j["bits"]["model"].get<uint64_t>(), 0u);
      EXPECT_EQ(j["bits"]["total"].get<uint64_t>(), 8 * j["bytes"].get<uint64_t>());

      // info reads the same from the file (the model from its 'M' chunk).
      auto info = run_meshseq({"info", "-i", msq, "--json"});
      ASSERT_EQ(info.exit_code, 0) << info.err;
      auto ij = nlohmann::json::parse(info.out);
      ASSERT_EQ(ij["subbands"].size(), subbands.size());
      for (size_t i = 0; i < subbands.size(); ++i) {
        EXPECT_EQ(ij["subbands"][i]["step"], subbands[i]["step"]);
        EXPECT_NEAR(ij["subbands"][i]["sigma"].get<double>(), subbands[i]["sigma"].get<double>(),
                    1e-3 * subbands[i]["sigma"].get<double>());
        EXPECT_NEAR(ij["subbands"][i]["predicted_bits"].get<double>(), subbands[i]["predicted_bits"].get<double>(),
                    1e-3 * subbands[i]["predicted_bits"].get<double>() + 1e-9);
      }
      for (size_t i = 0; i < streams.size(); ++i) EXPECT_EQ(ij["streams"][i]["actual_bits"], streams[i]["actual_bits"]);
      EXPECT_EQ(ij["bits"], j["bits"]);
      auto text = run_meshseq({"info", "-i", msq});
      ASSERT_EQ(text.exit_code, 0) << text.err;
      for (const char* word : {"sigma", "shape", "predicted", "actual", "HF4", "'M' chunk"}) {
        EXPECT_NE(text.out.find(word), std::string::npos) << word << " in " << text.out;
      }
    }
  }
  // Without --keep-model info still lists steps and actual bits, and says
  // where the model is; with --quality there is no model at all.
  const std::string msq = dir.file("q.msq"), report = dir.file("q.json");
  ASSERT_EQ(
      run_meshseq({"encode", "-i", in, "-o", msq, "--quality", "8", "--transform", "lifting", "-r", report}).exit_code,
      0);
  auto j = nlohmann::json::parse(testing::read_bytes(report));
  EXPECT_TRUE(j["predicted_bits_total"].is_null());
  EXPECT_NE(j["model"].get<std::string>().find("none"), std::string::npos);
  EXPECT_TRUE(j["subbands"][0]["predicted_bits"].is_null());
  EXPECT_GT(j["subbands"][0]["step"].get<double>(), 0.0);
  auto info = run_meshseq({"info", "-i", msq, "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  auto ij = nlohmann::json::parse(info.out);
  EXPECT_NE(ij["model"].get<std::string>().find("--keep-model"), std::string::npos);
  EXPECT_EQ(ij["actual_stream_bits_total"], j["actual_stream_bits_total"]);
  EXPECT_EQ(run_meshseq({"encode", "-i", in, "-o", dir.file("k.msq"), "--keep-model"}).exit_code, 2);
}

TEST(CodecCli, DamagedFilesAndBadOptions) {
  TempDir dir;
  const std::string in = write_sample(dir);
  const std::string msq = dir.file("a.msq");
  ASSERT_EQ(run_meshseq({"encode", "-i", in, "-o", msq, "--quality", "8"}).exit_code, 0);
  auto bytes = testing::read_bytes(msq);
  std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(bytes.size() / 2));
  testing::write_bytes(dir.file("cut.msq"), cut);
  expect_one_error_line(run_meshseq({"decode", "-i", dir.file("cut.msq"), "-o", dir.file("x.pc2")}), "cut.msq");
  EXPECT_FALSE(std::filesystem::exists(dir.file("x.pc2")));
  bytes[bytes.size() / 2] ^= 1;
  testing::write_bytes(dir.file("flip.msq"), bytes);
  expect_one_error_line(run_meshseq({"decode", "-i", dir.file("flip.msq"), "-o", dir.file("y.pc2")}), "CRC");
  // Usage errors exit 2.
  EXPECT_EQ(
      run_meshseq({"encode", "-i", in, "-o", dir.file("b.msq"), "--transform", "lifting", "--gof", "30"}).exit_code, 2);
  EXPECT_EQ(run_meshseq({"encode", "-i", in, "-o", dir.file("b.msq"), "--window", "257"}).exit_code, 2);
  EXPECT_EQ(
      run_meshseq({"encode", "-i", in, "-o", dir.file("b.msq"), "--profile", "paper", "--transform", "klt"}).exit_code,
      2);
  EXPECT_EQ(run_meshseq({"encode", "-i", in, "-o", dir.file("b.msq"), "--bpvf", "1", "--kg", "1"}).exit_code, 2);
  EXPECT_EQ(run_meshseq({"encode", "-i", in, "-o", dir.file("b.pc2")}).exit_code, 2);
  EXPECT_EQ(run_meshseq({"encode", "-i", in, "-o", dir.file("b.msq"), "--bpvf", "1", "--rate-plan", "frame"}).exit_code,
            2);
  EXPECT_EQ(run_meshseq({"encode", "-i", in, "-o", dir.file("b.msq"), "--bpvf", "1", "--rate-plan", "sequence",
                         "--profile", "paper"})
                .exit_code,
            0);
  // Every failure is one line on stderr with a non-zero status, parse errors included.
  const std::vector<std::vector<std::string>> bad = {
      {},
      {"bogus"},
      {"encode"},
      {"encode", "-i", in, "-o", dir.file("c.msq"), "--quality", "abc"},
      {"decode", "-i", dir.file("none.msq"), "-o", dir.file("z.pc2")},
      {"decode", "-i", dir.path().string(), "-o", dir.file("z.pc2")},
      {"info", "-i", in + ".unknown"},
      {"encode", "-i", dir.file("none.glb"), "-o", dir.file("c.msq")},
  };
  for (const auto& args : bad) {
    auto r = run_meshseq(args);
    std::string line;
    for (const auto& a : args) line += a + " ";
    EXPECT_NE(r.exit_code, 0) << line;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << line << ": " << r.err;
    EXPECT_EQ(r.err.rfind("meshseq: ", 0), 0u) << line << ": " << r.err;
  }
}

TEST(CodecCli, DemoRunsTheMainJob) {
  TempDir dir;
  auto r = run_meshseq({"demo", "-o", dir.file("demo")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("KG error"), std::string::npos) << r.out;
  for (const char* f : {"sample.glb", "sample.msq", "decoded.glb"}) {
    EXPECT_TRUE(std::filesystem::exists(dir.file("demo/") + f)) << f;
  }
}

}  // namespace
}  // namespace meshseq
