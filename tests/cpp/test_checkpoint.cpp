#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>

#include "nsga2_fixtures.hpp"
#include "sensorplan/checkpoint.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/nsga2.hpp"
#include "sensorplan/problems.hpp"

using namespace sensorplan;
using sensorplan::fixtures::zdt_settings;

// Through the engine, which writes and reads its checkpoints.
TEST(Nsga2, ResumedRunEndsBitIdenticalToAnUninterruptedOne) {
  auto zdt2 = make_zdt(2, 30);
  const std::string path = ::testing::TempDir() + "nsga2_resume.ckpt";
  std::remove(path.c_str());
  Nsga2Settings s = zdt_settings(30);
  s.record_history = true;
  Nsga2 whole(*zdt2, s);
  run_nsga2(whole, s, {});

  Nsga2Settings first = s;
  first.checkpoint_path = path;
  first.checkpoint_every = 5;
  Nsga2 interrupted(*zdt2, first);
  int on_disk_at_7 = -1;
  run_nsga2(interrupted, first, [&](const Nsga2& e) {
    if (e.generation() == 7) {
      Nsga2Settings peek = first;
      peek.resume = true;
      on_disk_at_7 = Nsga2(*zdt2, peek).generation();
    }
    return e.generation() == 12;
  });
  EXPECT_EQ(on_disk_at_7, 5);

  Nsga2Settings second = first;
  second.resume = true;
  Nsga2 resumed(*zdt2, second);
  EXPECT_EQ(resumed.generation(), 12);
  run_nsga2(resumed, second, {});
  EXPECT_EQ(resumed.generation(), 30);
  EXPECT_EQ(resumed.evaluations(), whole.evaluations());
  EXPECT_TRUE(resumed.population().X == whole.population().X);
  EXPECT_TRUE(resumed.population().F == whole.population().F);
  ASSERT_EQ(resumed.history().size(), whole.history().size());
  EXPECT_TRUE(resumed.history()[20].X == whole.history()[20].X);
  std::remove(path.c_str());
}

TEST(Nsga2, RefusesForeignMissingOrDamagedCheckpoints) {
  auto zdt1 = make_zdt(1, 30);
  const std::string path = ::testing::TempDir() + "nsga2_foreign.ckpt";
  Nsga2Settings s = zdt_settings(3);
  s.checkpoint_path = path;
  s.checkpoint_tag = "scenario-a";
  Nsga2 engine(*zdt1, s);
  run_nsga2(engine, s, {});

  Nsga2Settings r = s;
  r.resume = true;
  auto zdt1_20 = make_zdt(1, 20);
  EXPECT_THROW(Nsga2(*zdt1_20, r), InvalidArgument);
  r.checkpoint_tag = "scenario-b";
  EXPECT_THROW(Nsga2(*zdt1, r), InvalidArgument);
  r.checkpoint_tag = "scenario-a";
  r.pop_size = 50;
  EXPECT_THROW(Nsga2(*zdt1, r), InvalidArgument);
  r.pop_size = 100;
  EXPECT_EQ(Nsga2(*zdt1, r).generation(), 3);

  {  // cut the file short
    std::ifstream in(path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  }
  EXPECT_THROW(Nsga2(*zdt1, r), ParseError);
  std::remove(path.c_str());
  EXPECT_THROW(Nsga2(*zdt1, r), FileNotFound);
}

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {(std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()};
}

void spit(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string resume_error(Problem& problem, const Nsga2Settings& s) {
  try {
    Nsga2 engine(problem, s);
  } catch (const ParseError& e) {
    return e.what();
  }
  return "resumed";
}

}  // namespace

// Every byte is covered by the CRC-32: a flipped bit in the body (where the end marker and the array
// shapes cannot see it) is refused as corrupted; a version-1 file (no CRC) is named as older.
TEST(Checkpoint, RefusesFlippedBitsAndTheOlderFormat) {
  auto zdt1 = make_zdt(1, 30);
  const std::string path = ::testing::TempDir() + "checkpoint_crc.ckpt";
  Nsga2Settings s = zdt_settings(3);
  s.checkpoint_path = path;
  Nsga2 engine(*zdt1, s);
  run_nsga2(engine, s, {});
  const std::string good = slurp(path);
  Nsga2Settings r = s;
  r.resume = true;
  ASSERT_EQ(resume_error(*zdt1, r), "resumed");
  for (size_t at : {good.size() / 3, good.size() / 2, good.size() - 40}) {  // inside the population's doubles
    std::string bad = good;
    bad[at] = static_cast<char>(bad[at] ^ 0x10);
    spit(path, bad);
    EXPECT_NE(resume_error(*zdt1, r).find("is corrupted"), std::string::npos) << at;
  }
  std::string v1 = good.substr(0, good.size() - 4);  // drop the CRC: the version-1 layout
  v1[8] = 1;
  spit(path, v1);
  EXPECT_NE(resume_error(*zdt1, r).find("format version 1, written by an older sensorplan"), std::string::npos);
  std::remove(path.c_str());
}
