// SHA-256 against the FIPS 180-4 / NIST CAVS example vectors.
#include <string>

#include <catch2/catch.hpp>

#include "aecal/core/error.hpp"
#include "aecal/io/sha256.hpp"
#include "io_test_util.hpp"

using aecal::io::Sha256;
using aecal::io::sha256File;
using aecal::io::sha256Hex;

TEST_CASE("sha256: FIPS 180 example vectors", "[io][sha256]") {
  // FIPS 180-2 Appendix B.1 (one block), B.2 (two blocks), B.3 (one million 'a').
  CHECK(sha256Hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(sha256Hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  CHECK(sha256Hex(std::string(1000000, 'a')) ==
        "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST_CASE("sha256: padding boundaries", "[io][sha256]") {
  // 55 bytes is the longest message that pads within one block, 56 needs a second block and 64
  // is exactly one block of data; digests from coreutils' sha256sum.
  CHECK(sha256Hex(std::string(55, 'a')) ==
        "9f4390f8d30c2dd92ec9f095b65e2b9ae9b0a925a5258e241c9f1e910f734318");
  CHECK(sha256Hex(std::string(56, 'a')) ==
        "b35439a4ac6f0948b6d6f9e3c6af0f5f590ce20f1bde7090ef7970686ec6738a");
  CHECK(sha256Hex(std::string(64, 'a')) ==
        "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb");
}

TEST_CASE("sha256: chunked updates equal one update", "[io][sha256]") {
  std::string message;
  for (int i = 0; i < 1000; ++i) message += static_cast<char>((i * 37 + 11) % 256);
  const std::string whole = sha256Hex(message);
  for (std::size_t chunk : {1u, 3u, 63u, 64u, 65u, 127u, 999u}) {
    Sha256 h;
    for (std::size_t k = 0; k < message.size(); k += chunk) {
      h.update(std::string_view(message).substr(k, chunk));
    }
    CHECK(h.hexDigest() == whole);
  }
}

TEST_CASE("sha256: digest twice is an error, not a wrong digest", "[io][sha256]") {
  Sha256 h;
  h.update("abc");
  (void)h.digest();
  CHECK_THROWS_AS(h.digest(), aecal::InvalidArgument);
  CHECK_THROWS_AS(h.update("x"), aecal::InvalidArgument);
}

TEST_CASE("sha256File: file contents, missing file", "[io][sha256]") {
  aecal::test::ScratchDir dir("sha");
  aecal::test::writeFile(dir / "abc.txt", "abc");
  CHECK(sha256File(dir / "abc.txt") ==
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  try {
    (void)sha256File(dir / "missing.txt");
    FAIL("expected IoError");
  } catch (const aecal::IoError& e) {
    CHECK(std::string(e.what()).find("missing.txt") != std::string::npos);
  }
}
