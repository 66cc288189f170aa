#pragma once
/// \file
/// SHA-256 (FIPS 180-4), for the input checksums of a result. Self-contained, no OpenSSL.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace aecal::io {

/// Incremental SHA-256: update() any number of times, then digest() once.
class Sha256 {
 public:
  Sha256();
  /// Appends bytes to the message.
  void update(const void* data, std::size_t size);
  void update(std::string_view bytes) { update(bytes.data(), bytes.size()); }
  /// Pads, finishes and returns the 32-byte digest; the object must not be updated afterwards.
  std::array<std::uint8_t, 32> digest();
  /// digest() as 64 lowercase hex digits (what `sha256sum` prints).
  std::string hexDigest();

 private:
  void compress(const std::uint8_t* block);
  std::array<std::uint32_t, 8> state_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t length_bytes_ = 0;
  bool finished_ = false;
};

/// SHA-256 of `bytes` as lowercase hex.
std::string sha256Hex(std::string_view bytes);

/// SHA-256 of a file's contents as lowercase hex; IoError naming the path if it cannot be read.
std::string sha256File(const std::filesystem::path& path);

}  // namespace aecal::io
