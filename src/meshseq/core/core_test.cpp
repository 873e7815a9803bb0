#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include "meshseq/core/byte_io.h"
#include "meshseq/core/crc32.h"
#include "meshseq/core/file.h"
#include "meshseq/core/parallel.h"
#include "meshseq/core/sequence.h"
#include "meshseq/core/status.h"
#include "meshseq/testing/testing.h"

namespace meshseq {
namespace {

StatusOr<int> parse_positive(int v) {
  if (v <= 0) return InvalidArgument("{} is not positive", v);
  return v;
}

Status use_parse(int v, int* out) {
  MESHSEQ_ASSIGN_OR_RETURN(*out, parse_positive(v));
  return {};
}

TEST(Status, CarriesCodeMessageAndContext) {
  int out = 0;
  EXPECT_TRUE(use_parse(3, &out).ok());
  EXPECT_EQ(out, 3);
  Status s = use_parse(-2, &out).context("input.pc2");
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "input.pc2: -2 is not positive");
}

TEST(Crc32, MatchesTheStandardCheckValue) {
  const std::string check = "123456789";
  std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(check.data()), check.size());
  EXPECT_EQ(crc32(bytes), 0xCBF43926u);
  // Incremental equals whole.
  EXPECT_EQ(crc32(bytes.subspan(5), crc32(bytes.first(5))), 0xCBF43926u);
  EXPECT_EQ(crc32({}), 0u);
}

TEST(ByteIo, RoundTripsAndStopsAtTheEnd) {
  ByteWriter w;
  w.write_le<uint32_t>(0x01020304);
  w.write_be<int32_t>(-5);
  w.write_le<float>(1.5f);
  w.write_varint(300);
  w.write_varint(~uint64_t{0});
  ByteReader r(w.bytes());
  uint32_t a = 0;
  int32_t b = 0;
  float c = 0;
  uint64_t d = 0, e = 0;
  ASSERT_TRUE(r.read_le(&a));
  ASSERT_TRUE(r.read_be(&b));
  ASSERT_TRUE(r.read_le(&c));
  ASSERT_TRUE(r.read_varint(&d));
  ASSERT_TRUE(r.read_varint(&e));
  EXPECT_EQ(a, 0x01020304u);
  EXPECT_EQ(b, -5);
  EXPECT_EQ(c, 1.5f);
  EXPECT_EQ(d, 300u);
  EXPECT_EQ(e, ~uint64_t{0});
  EXPECT_TRUE(r.at_end());
  EXPECT_FALSE(r.read_le(&a));
  EXPECT_EQ(r.position(), w.size());
  // A truncated varint fails without moving past the end.
  std::vector<uint8_t> bad{0x80, 0x80};
  ByteReader rb(bad);
  EXPECT_FALSE(rb.read_varint(&d));
}

TEST(AtomicOutput, CommitReplacesAndAbandonKeepsTheOldFile) {
  testing::TempDir dir;
  std::string path = dir.file("out.bin");
  testing::write_bytes(path, {1, 2, 3});
  // Without overwrite an existing output is refused before anything happens.
  EXPECT_EQ(AtomicOutput::create(path, false).status().code(), StatusCode::kInvalidArgument);
  {
    auto out = AtomicOutput::create(path, true);
    ASSERT_TRUE(out.ok());
    std::vector<uint8_t> data{9, 9};
    ASSERT_TRUE(out->write(data).ok());
    // Destroyed without commit: the old file stays as it was.
  }
  EXPECT_EQ(testing::read_bytes(path), (std::vector<uint8_t>{1, 2, 3}));
  size_t entries = 0;
  for ([[maybe_unused]] auto& e : std::filesystem::directory_iterator(dir.path())) ++entries;
  EXPECT_EQ(entries, 1u) << "temporary file left behind";
  ASSERT_TRUE(write_file_atomic(path, std::vector<uint8_t>{7}, true).ok());
  EXPECT_EQ(testing::read_bytes(path), (std::vector<uint8_t>{7}));
}

TEST(InputFile, ReportsTruncationWithOffset) {
  testing::TempDir dir;
  std::string path = dir.file("in.bin");
  testing::write_bytes(path, {1, 2, 3, 4});
  auto f = InputFile::open(path);
  ASSERT_TRUE(f.ok());
  std::vector<uint8_t> buf(3);
  EXPECT_TRUE(f->read_at(1, buf).ok());
  Status s = f->read_at(2, buf);
  EXPECT_EQ(s.code(), StatusCode::kTruncated);
  EXPECT_NE(s.message().find("offset 2"), std::string::npos) << s.message();
  EXPECT_EQ(InputFile::open(dir.file("missing")).status().code(), StatusCode::kIoError);
}

// copy_frames reads and writes on two threads, or writes a source's blocks
// as they come: frames arrive in order and complete, and a failure on either
// side stops both and is returned.
class CountingSource final : public FrameSource {
 public:
  // block > 0: the source also hands out blocks of that many frames (the
  // last one shorter), as the decoder hands out GOFs; a block fails as a
  // whole when it holds frame fail_at.
  CountingSource(uint32_t frames, uint32_t vertices, int64_t fail_at, uint32_t block = 0)
      : fail_at_(fail_at), block_(block) {
    info_.frame_count = frames;
    info_.vertex_count = vertices;
  }
  const SequenceInfo& info() const override { return info_; }
  const Connectivity* connectivity() const override { return nullptr; }
  Status read_frame(uint32_t index, std::span<float> xyz) override {
    if (int64_t{index} == fail_at_) return Corrupt("frame {} unreadable", index);
    for (size_t i = 0; i < xyz.size(); ++i) xyz[i] = static_cast<float>(index * 1000 + i);
    return {};
  }
  StatusOr<std::span<const float>> read_block(uint32_t index, uint32_t* first) override {
    if (block_ == 0) return std::span<const float>();
    *first = index / block_ * block_;
    const uint32_t n = std::min(block_, info_.frame_count - *first);
    buffer_.assign(size_t{n} * info_.floats_per_frame(), -1.0f);  // what a stale block would show
    for (uint32_t k = 0; k < n; ++k) {
      MESHSEQ_RETURN_IF_ERROR(read_frame(
          *first + k, std::span<float>(buffer_).subspan(k * info_.floats_per_frame(), info_.floats_per_frame())));
    }
    ++blocks_read;
    return std::span<const float>(buffer_);
  }
  uint32_t blocks_read = 0;

 private:
  SequenceInfo info_;
  int64_t fail_at_;
  uint32_t block_;
  std::vector<float> buffer_;
};

class CollectingSink final : public FrameSink {
 public:
  explicit CollectingSink(int64_t fail_at) : fail_at_(fail_at) {}
  Status write_frame(std::span<const float> xyz) override {
    if (static_cast<int64_t>(frames.size()) == fail_at_) return IoError("disk full at frame {}", frames.size());
    frames.emplace_back(xyz.begin(), xyz.end());
    return {};
  }
  Status finish() override {
    finished = true;
    return {};
  }
  std::vector<std::vector<float>> frames;
  bool finished = false;

 private:
  int64_t fail_at_;
};

// Every part of a SharedJob runs exactly once, whether workers take some or
// the caller takes all, and finish() returns only when all are done.
TEST(SharedJob, EveryPartRunsOnceAndFinishWaitsForAll) {
  for (size_t workers : {0u, 1u, 3u}) {
    std::unique_ptr<WorkerPool> pool = workers ? WorkerPool::create(workers) : nullptr;
    for (int round = 0; round < 20; ++round) {
      const uint32_t parts = 1 + 37 * static_cast<uint32_t>(round);
      std::vector<std::atomic<int>> runs(parts);
      std::atomic<uint32_t> done{0};
      auto job = std::make_shared<SharedJob>(parts, [&](uint32_t i) {
        runs[i].fetch_add(1);
        done.fetch_add(1);
      });
      for (size_t t = 0; pool && t < pool->threads(); ++t) pool->submit([job] { job->run(); });
      job->finish();
      EXPECT_EQ(done.load(), parts);
      for (uint32_t i = 0; i < parts; ++i) ASSERT_EQ(runs[i].load(), 1) << i;
    }
  }
}

// A part or task that throws on a worker does not end the process: the
// exception comes out on the calling thread once all the work is done.
TEST(SharedJob, AnExceptionInAPartIsThrownByFinish) {
  for (size_t workers : {0u, 1u, 3u}) {
    std::unique_ptr<WorkerPool> pool = workers ? WorkerPool::create(workers) : nullptr;
    for (uint32_t thrower : {0u, 5u, 99u}) {
      std::atomic<uint32_t> done{0};
      auto job = std::make_shared<SharedJob>(100, [&](uint32_t i) {
        if (i == thrower) throw std::runtime_error("part " + std::to_string(i));
        done.fetch_add(1);
      });
      for (size_t t = 0; pool && t < pool->threads(); ++t) pool->submit([job] { job->run(); });
      try {
        job->finish();
        ADD_FAILURE() << "finish() did not throw";
      } catch (const std::runtime_error& e) {
        EXPECT_EQ(std::string(e.what()), "part " + std::to_string(thrower));
      }
      EXPECT_EQ(done.load(), 99u);  // every other part ran
    }
  }
}

TEST(RunAll, AnExceptionInATaskIsThrownOnTheCallingThread) {
  for (unsigned threads : {1u, 2u, 4u}) {
    std::atomic<int> done{0};
    std::vector<std::function<bool()>> tasks;
    for (int i = 0; i < 16; ++i) {
      tasks.emplace_back([&done, i]() -> bool {
        if (i == 7) throw std::length_error("task 7");
        done.fetch_add(1);
        return true;
      });
    }
    EXPECT_THROW(run_all(tasks, {}, threads), std::length_error) << threads;
    EXPECT_EQ(done.load(), 15) << threads;
  }
}

TEST(CopyFrames, CopiesEveryFrameInOrder) {
  // More frames than the ring holds (64), and a single frame; frame by frame
  // and in blocks.
  for (uint32_t block : {0u, 7u}) {
    for (uint32_t count : {1u, 2u, 200u}) {
      CountingSource source(count, 5, -1, block);
      CollectingSink sink(-1);
      ASSERT_TRUE(copy_frames(source, sink).ok());
      ASSERT_EQ(sink.frames.size(), count);
      EXPECT_TRUE(sink.finished);
      EXPECT_EQ(source.blocks_read, block ? (count + block - 1) / block : 0) << count;
      for (uint32_t k = 0; k < count; ++k) {
        for (size_t i = 0; i < 15; ++i) ASSERT_EQ(sink.frames[k][i], static_cast<float>(k * 1000 + i));
      }
    }
  }
}

TEST(CopyFrames, AReadFailureStopsTheCopyAndIsReturned) {
  for (uint32_t block : {0u, 7u}) {
    for (int64_t fail_at : {0, 1, 63, 64, 150}) {
      CountingSource source(200, 4, fail_at, block);
      CollectingSink sink(-1);
      const Status s = copy_frames(source, sink);
      EXPECT_EQ(s.code(), StatusCode::kCorrupt) << fail_at;
      EXPECT_NE(s.message().find("unreadable"), std::string::npos);
      // In blocks, the frames of the blocks before the failing one.
      EXPECT_EQ(sink.frames.size(), static_cast<size_t>(block ? fail_at / block * block : fail_at));
      EXPECT_FALSE(sink.finished);
    }
  }
}

TEST(CopyFrames, AWriteFailureStopsTheReaderAndIsReturned) {
  for (uint32_t block : {0u, 7u}) {
    for (int64_t fail_at : {0, 5, 199}) {
      CountingSource source(200, 4, -1, block);
      CollectingSink sink(fail_at);
      const Status s = copy_frames(source, sink);
      EXPECT_EQ(s.code(), StatusCode::kIoError) << fail_at;
      EXPECT_EQ(sink.frames.size(), static_cast<size_t>(fail_at));
      EXPECT_FALSE(sink.finished);
      if (block) {
        EXPECT_EQ(source.blocks_read, fail_at / block + 1) << "no block read past the failure";
      }
    }
  }
}

}  // namespace
}  // namespace meshseq
