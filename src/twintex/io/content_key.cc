#include "twintex/io/content_key.h"

#include <fmt/format.h>
#include <openssl/evp.h>

#include <algorithm>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace twintex {
namespace fs = std::filesystem;

struct ContentKey::Digest {
  EVP_MD_CTX* ctx = nullptr;
};

ContentKey::ContentKey() : digest_(new Digest) {
  digest_->ctx = EVP_MD_CTX_new();
  if (!digest_->ctx || EVP_DigestInit_ex(digest_->ctx, EVP_sha256(), nullptr) != 1) {
    EVP_MD_CTX_free(digest_->ctx);
    delete digest_;
    throw std::runtime_error("ContentKey: cannot initialise SHA-256");
  }
}

ContentKey::~ContentKey() {
  EVP_MD_CTX_free(digest_->ctx);
  delete digest_;
}

void ContentKey::Add(std::string_view bytes) {
  const std::string length = fmt::format("{}:", bytes.size());
  EVP_DigestUpdate(digest_->ctx, length.data(), length.size());
  EVP_DigestUpdate(digest_->ctx, bytes.data(), bytes.size());
}

void ContentKey::AddFile(const fs::path& path) {
  Add(path.string());
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) return Add("missing");
  if (fs::is_directory(status)) {
    std::vector<fs::path> files;
    for (auto it = fs::recursive_directory_iterator(path, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec))
      if (it->is_regular_file(ec)) files.push_back(it->path());
    std::sort(files.begin(), files.end());
    Add(fmt::format("folder of {}", files.size()));
    for (const fs::path& f : files) AddFile(f);
    return;
  }
  const auto size = fs::file_size(path, ec);
  const auto time = fs::last_write_time(path, ec).time_since_epoch().count();
  Add(fmt::format("{} bytes, time {}", ec ? 0 : size, ec ? 0 : time));
}

void ContentKey::AddExecutable() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  Add("twintex " TWINTEX_VERSION);
  if (!ec) AddFile(self);
}

std::string ContentKey::Hex() const {
  // Digest a copy, so that more can still be added.
  EVP_MD_CTX* copy = EVP_MD_CTX_new();
  unsigned char bytes[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (!copy || EVP_MD_CTX_copy_ex(copy, digest_->ctx) != 1 ||
      EVP_DigestFinal_ex(copy, bytes, &n) != 1) {
    EVP_MD_CTX_free(copy);
    throw std::runtime_error("ContentKey: SHA-256 failed");
  }
  EVP_MD_CTX_free(copy);
  std::string hex;
  for (unsigned int i = 0; i < n; ++i) hex += fmt::format("{:02x}", bytes[i]);
  return hex;
}

}  // namespace twintex
