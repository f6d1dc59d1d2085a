// Authenticated messages (runtime/README.md, "Authenticated messages"): keys per source in a
// key file readable by its owner only, and signed_envelope_t (msgs/) sealed and opened with
// HMAC-SHA256 (libsodium's crypto_auth_hmacsha256). Opening never allocates: the key ring is
// looked up by a view of the envelope's key id, the HMAC state of each key is prepared once.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "engine.hpp"

namespace ts::runtime {

class KeyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr std::size_t kKeyBytes = 32;  // crypto_auth_hmacsha256_KEYBYTES
inline constexpr std::size_t kTagBytes = 32;  // crypto_auth_hmacsha256_BYTES

struct Key {
  std::string id;
  std::array<unsigned char, kKeyBytes> bytes{};
};

class KeyRing {
 public:
  KeyRing();
  ~KeyRing();
  KeyRing(KeyRing&&) noexcept;
  KeyRing& operator=(KeyRing&&) noexcept;
  // The key file (TOML): [keys] ID = "64 hex digits" (32 bytes), one per source or signer.
  // Refused unless its mode gives no access to group or others (0600 or 0400), saying so;
  // errors name the file and key: "FILE: keys.ID: reason". Throws KeyError.
  static KeyRing load(const std::string& path);
  void add(const Key& k);
  const Key* find(std::string_view id) const;
  std::size_t size() const;
  // Opens an envelope that arrived on `channel`: on Ok, `payload` views the inner message in
  // `data` and `key_id` the signer. A datagram that is not an envelope (another fingerprint) is
  // Unsigned; an envelope that does not decode, Malformed.
  AuthResult open(std::string_view channel, const void* data, std::size_t size, const unsigned char*& payload,
                  std::size_t& payload_size, std::string_view& key_id) const;
  // The envelope of `payload` for `channel` signed with key `key_id` into `out` (reused: no
  // allocation once it is large enough); false if there is no such key.
  bool seal(std::string_view key_id, std::string_view channel, const void* payload, std::size_t size,
            std::vector<unsigned char>& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The envelope of `payload` (an encoded LCM message) for `channel`, signed with `key`.
std::vector<unsigned char> seal(const Key& key, std::string_view channel, const void* payload, std::size_t size);
// Whether a datagram is a signed_envelope_t (its fingerprint).
bool is_envelope(const void* data, std::size_t size);

}  // namespace ts::runtime
