// A key that names what a cached result was made from: strings, and files by path, size and
// modification time (a changed, replaced or touched input changes the key). SHA-256 (OpenSSL),
// so the key is the same in every build and process, unlike std::hash.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace twintex {

class ContentKey {
 public:
  ContentKey();
  ~ContentKey();
  ContentKey(const ContentKey&) = delete;
  ContentKey& operator=(const ContentKey&) = delete;

  // Each part is length-prefixed, so that ("ab", "c") and ("a", "bc") differ.
  void Add(std::string_view bytes);
  // The path, and the file's size and modification time ("missing" when it does not exist);
  // a folder: every regular file under it, in name order.
  void AddFile(const std::filesystem::path& path);
  // The running executable (its size and time): a rebuilt twintex may texture differently.
  void AddExecutable();
  // Lower-case hex of the digest of everything added so far.
  std::string Hex() const;

 private:
  struct Digest;
  Digest* digest_;
};

}  // namespace twintex
