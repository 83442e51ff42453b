#include "twintex/io/content_key.h"

#include <gtest/gtest.h>

#include <fstream>

#include "test_util.h"

namespace twintex {
namespace {
namespace fs = std::filesystem;

std::string KeyOf(const std::vector<std::string>& parts, const std::vector<fs::path>& files = {}) {
  ContentKey key;
  for (const std::string& p : parts) key.Add(p);
  for (const fs::path& f : files) key.AddFile(f);
  return key.Hex();
}

TEST(ContentKeyTest, StableAndSensitiveToEveryPart) {
  // SHA-256 of the length-prefixed parts: the same in every build and process.
  EXPECT_EQ(KeyOf({"abc"}), KeyOf({"abc"}));
  EXPECT_EQ(KeyOf({"abc"}).size(), 64u);
  EXPECT_NE(KeyOf({"ab", "c"}), KeyOf({"a", "bc"}));
  EXPECT_NE(KeyOf({"abc"}), KeyOf({"abd"}));
}

TEST(ContentKeyTest, FilesBySizeAndTimeFoldersByTheirFiles) {
  test::TempDir dir;
  const fs::path a = dir / "a.txt", folder = dir / "sparse";
  fs::create_directories(folder);
  std::ofstream(a) << "one";
  std::ofstream(folder / "cameras.txt") << "x";
  const std::string before = KeyOf({}, {a}), folder_before = KeyOf({}, {folder});
  EXPECT_EQ(KeyOf({}, {a}), before);
  std::ofstream(a) << "three";  // another size
  EXPECT_NE(KeyOf({}, {a}), before);
  const std::string resized = KeyOf({}, {a});
  fs::last_write_time(a, fs::last_write_time(a) + std::chrono::seconds(5));  // touched
  EXPECT_NE(KeyOf({}, {a}), resized);
  std::ofstream(folder / "images.txt") << "y";  // a file more in the folder
  EXPECT_NE(KeyOf({}, {folder}), folder_before);
  EXPECT_NE(KeyOf({}, {dir / "missing.ply"}), KeyOf({}, {dir / "other.ply"}));
}

}  // namespace
}  // namespace twintex
