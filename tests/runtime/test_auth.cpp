// Authenticated messages (runtime/README.md, "Authenticated messages"): the envelope's encoding
// against lcm-gen's, the HMAC against RFC 4231 and an HMAC written here from SHA-256, the key
// file's rules (mode 0600, errors naming the file and key, the key never echoed), and an
// adversary's envelopes: unsigned, unknown key, wrong key, wrong channel, every byte tampered,
// every truncation.
#include <catch2/catch.hpp>

#include <sodium.h>
#include <sys/stat.h>

#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "auth.hpp"
#include "config.hpp"
#include "fixtures.hpp"
#include "tracksettle/signed_envelope_t.hpp"

using namespace ts::runtime;
using namespace ts::runtime::test;

namespace {

Key key(const std::string& id, unsigned char fill) {
  Key k;
  k.id = id;
  for (std::size_t b = 0; b < kKeyBytes; ++b) k.bytes[b] = static_cast<unsigned char>(fill + b);
  return k;
}

std::string hex(const Key& k) {
  static const char* d = "0123456789abcdef";
  std::string s;
  for (unsigned char c : k.bytes) s += {d[c >> 4], d[c & 15]};
  return s;
}

std::string key_file(const std::string& name, const std::string& text, unsigned mode) {
  const std::string path = test_db_path(name);  // a fresh path in this process's test directory
  std::ofstream(path) << text;
  ::chmod(path.c_str(), mode);
  return path;
}

// HMAC-SHA256 from its definition (RFC 2104): H((K ^ opad) || H((K ^ ipad) || m)), K zero-padded
// to SHA-256's 64-byte block; libsodium's SHA-256 only.
std::array<unsigned char, 32> hmac_by_hand(const unsigned char* k, std::size_t kn, const unsigned char* m, std::size_t n) {
  std::array<unsigned char, 64> ipad{}, opad{};
  for (std::size_t i = 0; i < 64; ++i) {
    const unsigned char kb = i < kn ? k[i] : 0;
    ipad[i] = kb ^ 0x36;
    opad[i] = kb ^ 0x5c;
  }
  std::vector<unsigned char> inner(ipad.begin(), ipad.end());
  inner.insert(inner.end(), m, m + n);
  std::array<unsigned char, 32> h{}, out{};
  crypto_hash_sha256(h.data(), inner.data(), inner.size());
  std::vector<unsigned char> outer(opad.begin(), opad.end());
  outer.insert(outer.end(), h.begin(), h.end());
  crypto_hash_sha256(out.data(), outer.data(), outer.size());
  return out;
}

std::vector<unsigned char> a_count() { return encode(message("seg-0", 3, {1, 2, 3})); }

}  // namespace

TEST_CASE("auth: HMAC-SHA256 against RFC 4231 and its definition; the envelope is lcm-gen's encoding",
          "[runtime][auth]") {
  REQUIRE(sodium_init() >= 0);
  // RFC 4231, test case 2: key "Jefe", data "what do ya want for nothing?".
  const std::string k2 = "Jefe", d2 = "what do ya want for nothing?";
  crypto_auth_hmacsha256_state st;
  crypto_auth_hmacsha256_init(&st, reinterpret_cast<const unsigned char*>(k2.data()), k2.size());
  crypto_auth_hmacsha256_update(&st, reinterpret_cast<const unsigned char*>(d2.data()), d2.size());
  std::array<unsigned char, 32> mac{};
  crypto_auth_hmacsha256_final(&st, mac.data());
  const std::array<unsigned char, 32> rfc = {0x5b, 0xdc, 0xc1, 0x46, 0xbf, 0x60, 0x75, 0x4e, 0x6a, 0x04, 0x24,
                                             0x26, 0x08, 0x95, 0x75, 0xc7, 0x5a, 0x00, 0x3f, 0x08, 0x9d, 0x27,
                                             0x39, 0x83, 0x9d, 0xec, 0x58, 0xb9, 0x64, 0xec, 0x38, 0x43};
  CHECK(mac == rfc);
  CHECK(hmac_by_hand(reinterpret_cast<const unsigned char*>(k2.data()), k2.size(),
                     reinterpret_cast<const unsigned char*>(d2.data()), d2.size()) == rfc);
  // The envelope: fields as lcm-gen encodes them, the tag over everything before it.
  const Key k = key("src-a", 7);
  const auto payload = a_count();
  const auto env = seal(k, "TRACK_LOAD", payload.data(), payload.size());
  tracksettle::signed_envelope_t e;
  e.key_id = "src-a";
  e.channel = "TRACK_LOAD";
  e.payload_size = static_cast<std::int32_t>(payload.size());
  e.payload.assign(payload.begin(), payload.end());
  const auto tag = hmac_by_hand(k.bytes.data(), k.bytes.size(), env.data(), env.size() - 32);
  std::copy(tag.begin(), tag.end(), e.tag);
  std::vector<unsigned char> ref(static_cast<std::size_t>(e.getEncodedSize()));
  e.encode(ref.data(), 0, static_cast<int>(ref.size()));
  CHECK(env == ref);
  CHECK(static_cast<std::uint64_t>(tracksettle::signed_envelope_t::getHash()) == 0xa4dabff3be684924ULL);
  // The ring's sealing (the key's HMAC state prepared once) gives the same bytes.
  KeyRing ring;
  ring.add(k);
  std::vector<unsigned char> again;
  REQUIRE(ring.seal("src-a", "TRACK_LOAD", payload.data(), payload.size(), again));
  CHECK(again == env);
  CHECK_FALSE(ring.seal("nobody", "TRACK_LOAD", payload.data(), payload.size(), again));
}

TEST_CASE("auth: an adversary's envelopes are refused for the right reason", "[runtime][auth]") {
  KeyRing ring;
  ring.add(key("src-a", 7));
  ring.add(key("planner", 99));
  const auto payload = a_count();
  const unsigned char* p = nullptr;
  std::size_t n = 0;
  std::string_view id;
  const auto good = seal(key("src-a", 7), "TRACK_LOAD", payload.data(), payload.size());
  REQUIRE(ring.open("TRACK_LOAD", good.data(), good.size(), p, n, id) == AuthResult::Ok);
  CHECK(id == "src-a");
  CHECK(std::vector<unsigned char>(p, p + n) == payload);
  LoadCount lc;
  CHECK(decode_load_count(p, n, lc));
  // The message itself, unsigned.
  CHECK(ring.open("TRACK_LOAD", payload.data(), payload.size(), p, n, id) == AuthResult::Unsigned);
  // Signed by a key the runtime does not hold; by the right id with other bytes (a guess).
  const auto stranger = seal(key("mallory", 7), "TRACK_LOAD", payload.data(), payload.size());
  CHECK(ring.open("TRACK_LOAD", stranger.data(), stranger.size(), p, n, id) == AuthResult::UnknownKey);
  const auto forged = seal(key("src-a", 8), "TRACK_LOAD", payload.data(), payload.size());
  CHECK(ring.open("TRACK_LOAD", forged.data(), forged.size(), p, n, id) == AuthResult::BadTag);
  // Authentic, but meant for another channel (a maintenance channel's envelope replayed here).
  const auto elsewhere = seal(key("planner", 99), "TRACK_MAINTENANCE", payload.data(), payload.size());
  CHECK(ring.open("TRACK_LOAD", elsewhere.data(), elsewhere.size(), p, n, id) == AuthResult::WrongChannel);
  CHECK(ring.open("TRACK_MAINTENANCE", elsewhere.data(), elsewhere.size(), p, n, id) == AuthResult::Ok);
  // Every byte of a signed message tampered with (each of 8 single-bit flips and 0xff), and
  // every truncation, and one byte too many: never accepted, never a crash.
  int tried = 0;
  for (std::size_t i = 0; i < good.size(); ++i) {
    for (const int x : {0x01, 0x02, 0x04, 0x08, 0x10, 0x20, 0x40, 0x80, 0xff}) {
      auto bad = good;
      bad[i] = static_cast<unsigned char>(bad[i] ^ x);
      INFO("byte " << i << " xor " << static_cast<int>(x));
      CHECK(ring.open("TRACK_LOAD", bad.data(), bad.size(), p, n, id) != AuthResult::Ok);
      ++tried;
    }
  }
  CHECK(tried == 9 * static_cast<int>(good.size()));
  for (std::size_t len = 0; len < good.size(); ++len)
    CHECK(ring.open("TRACK_LOAD", good.data(), len, p, n, id) != AuthResult::Ok);
  auto longer = good;
  longer.push_back(0);
  CHECK(ring.open("TRACK_LOAD", longer.data(), longer.size(), p, n, id) == AuthResult::Malformed);
  CHECK(ring.open("TRACK_LOAD", nullptr, 0, p, n, id) == AuthResult::Unsigned);
}

TEST_CASE("auth: the engine counts refused messages as rejected, by reason, and changes nothing", "[runtime][auth]") {
  Engine e = make_engine();
  const Segment before = *e.find_segment("seg-0");
  for (AuthResult r : {AuthResult::Unsigned, AuthResult::UnknownKey, AuthResult::BadTag, AuthResult::BadTag,
                       AuthResult::WrongChannel, AuthResult::WrongSource, AuthResult::Malformed})
    e.count_unauthenticated(r);
  CHECK(e.counters().received == 7);
  CHECK(e.counters().rejected == 6);
  CHECK(e.counters().malformed == 1);
  CHECK(e.counters().applied == 0);
  const AuthCounters& a = e.auth_counters();
  CHECK(a.unsigned_messages == 1);
  CHECK(a.unknown_key == 1);
  CHECK(a.bad_tag == 2);
  CHECK(a.wrong_channel == 1);
  CHECK(a.wrong_source == 1);
  CHECK(e.find_segment("seg-0")->axles_total == before.axles_total);
}

TEST_CASE("auth: the key file must be the owner's alone, and errors name file and key", "[runtime][auth]") {
  const Key k = key("src-a", 7);
  const std::string text = "# keys per source\n[keys]\nsrc-a = \"" + hex(k) + "\"\nplanner = \"" + hex(key("p", 1)) + "\"\n";
  const std::string ok = key_file("keys_ok.toml", text, 0600);
  KeyRing ring = KeyRing::load(ok);
  CHECK(ring.size() == 2);
  REQUIRE(ring.find("src-a"));
  CHECK(ring.find("src-a")->bytes == k.bytes);
  CHECK(KeyRing::load(key_file("keys_ro.toml", text, 0400)).size() == 2);
  // Readable by the group or others: refused, saying so (mode and the fix).
  for (unsigned mode : {0644u, 0640u, 0604u, 0660u, 0606u}) {
    const std::string f = key_file("keys_open.toml", text, mode);
    char want[16];
    std::snprintf(want, sizeof want, "mode %04o", mode);
    CHECK_THROWS_WITH(KeyRing::load(f), Catch::Contains(f) && Catch::Contains(want) && Catch::Contains("chmod 600"));
  }
  CHECK_THROWS_WITH(KeyRing::load(test_db_path("no_such_keys.toml")), Catch::Contains("cannot open the key file"));
  struct Bad {
    std::string text, want;
  };
  const std::string secret = hex(k).substr(0, 63);
  for (const Bad& b : std::vector<Bad>{
           {"[keys]\nsrc-a = \"" + secret + "\"\n", "keys.src-a: expected a string of 64 hex digits (32 bytes), got 63"},
           {"[keys]\nsrc-a = \"" + secret + "z\"\n", "keys.src-a: expected 64 hex digits (0-9, a-f)"},
           {"[keys]\nsrc-a = 5\n", "keys.src-a: expected a string of 64 hex digits"},
           {"[keys]\n\"bad\\nid\" = \"" + hex(k) + "\"\n", "a key id must have 1-63 characters"},
           {"[keys]\n", "no keys"},
           {"keys = 1\n", "no keys"},
           {"[other]\nx = 1\n", "other: unknown key"},
           {"[keys\n", "keys_bad.toml:1"},
       }) {
    INFO(b.text);
    const std::string f = key_file("keys_bad.toml", b.text, 0600);
    try {
      KeyRing::load(f);
      FAIL("accepted");
    } catch (const KeyError& e) {
      const std::string what = e.what();
      CHECK_THAT(what, Catch::Contains(f) && Catch::Contains(b.want));
      CHECK(what.find(secret) == std::string::npos);  // never echoes key material
    }
  }
}

TEST_CASE("auth: [security] in runtime.toml", "[runtime][auth][config]") {
  const std::string f = key_file("rt_security.toml", "database = \"x.sqlite\"\n[security]\nrequire_auth = true\n", 0644);
  CHECK_THROWS_WITH(load_runtime_config(f), Catch::Contains(f + ": security.require_auth: true needs security.key_file"));
  const std::string g = key_file("rt_security2.toml", "[security]\nrequire_auth = true\nkey_file = \"k.toml\"\n", 0644);
  const RuntimeConfig c = load_runtime_config(g);
  CHECK(c.require_auth);
  CHECK(c.key_file == "k.toml");
  CHECK(c.measurement_channel == "TRACK_MEASUREMENT");
  const std::string h = key_file("rt_security3.toml", "[security]\nrequire_auht = true\n", 0644);
  CHECK_THROWS_WITH(load_runtime_config(h), Catch::Contains("security.require_auht: unknown key"));
}
