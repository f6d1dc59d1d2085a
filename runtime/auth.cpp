#include "auth.hpp"

#include <fcntl.h>
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>

#include <toml++/toml.h>

#include "lcm_reader.hpp"
#include "tracksettle/signed_envelope_t.hpp"

namespace ts::runtime {

struct KeyRing::Impl {
  struct Entry {
    Key key;
    crypto_auth_hmacsha256_state state;  // the key absorbed once (inner and outer pads)
  };
  std::vector<std::unique_ptr<Entry>> entries;
  std::unordered_map<std::string, std::size_t, TransparentHash, std::equal_to<>> index;
};

namespace {

void init_sodium() {
  if (sodium_init() < 0) throw KeyError("libsodium: initialisation failed");
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// The whole file, after checking (on the open descriptor, so the file checked is the file
// read) that it is a regular file nobody but its owner can read or write.
std::string read_private_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw KeyError(path + ": cannot open the key file: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw KeyError(path + ": the key file is not a regular file");
  }
  if ((st.st_mode & 077) != 0) {
    ::close(fd);
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    throw KeyError(path + ": mode " + mode + ": a key file must be readable by its owner only (chmod 600 " + path + ")");
  }
  std::string text(static_cast<std::size_t>(st.st_size), '\0');
  std::size_t got = 0;
  while (got < text.size()) {
    const ssize_t r = ::read(fd, text.data() + got, text.size() - got);
    if (r <= 0) break;
    got += static_cast<std::size_t>(r);
  }
  ::close(fd);
  text.resize(got);
  return text;
}

void put_be32(std::vector<unsigned char>& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<unsigned char>(v >> s));
}

void put_string(std::vector<unsigned char>& out, std::string_view s) {
  put_be32(out, static_cast<std::uint32_t>(s.size() + 1));
  out.insert(out.end(), s.begin(), s.end());
  out.push_back(0);
}

// signed_envelope_t's encoding up to the tag, and room for the tag (the caller fills it).
void encode_unsigned(std::string_view key_id, std::string_view channel, const void* payload, std::size_t size,
                     std::vector<unsigned char>& out) {
  out.clear();
  const auto hash = static_cast<std::uint64_t>(tracksettle::signed_envelope_t::getHash());
  for (int s = 56; s >= 0; s -= 8) out.push_back(static_cast<unsigned char>(hash >> s));
  put_string(out, key_id);
  put_string(out, channel);
  put_be32(out, static_cast<std::uint32_t>(size));
  const auto* p = static_cast<const unsigned char*>(payload);
  out.insert(out.end(), p, p + size);
  out.resize(out.size() + kTagBytes);
}

}  // namespace

KeyRing::KeyRing() : impl_(std::make_unique<Impl>()) { init_sodium(); }
KeyRing::~KeyRing() {
  if (!impl_) return;  // moved from
  for (auto& e : impl_->entries) {
    sodium_memzero(e->key.bytes.data(), kKeyBytes);
    sodium_memzero(&e->state, sizeof e->state);
  }
}
KeyRing::KeyRing(KeyRing&&) noexcept = default;
KeyRing& KeyRing::operator=(KeyRing&&) noexcept = default;

void KeyRing::add(const Key& k) {
  auto e = std::make_unique<Impl::Entry>();
  e->key = k;
  crypto_auth_hmacsha256_init(&e->state, k.bytes.data(), k.bytes.size());
  impl_->index[k.id] = impl_->entries.size();
  impl_->entries.push_back(std::move(e));
}

const Key* KeyRing::find(std::string_view id) const {
  const auto it = impl_->index.find(id);
  return it == impl_->index.end() ? nullptr : &impl_->entries[it->second]->key;
}

std::size_t KeyRing::size() const { return impl_->entries.size(); }

KeyRing KeyRing::load(const std::string& path) {
  const std::string text = read_private_file(path);
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    throw KeyError(path + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  KeyRing ring;
  for (const auto& [k, v] : root) {
    if (k.str() != "keys") throw KeyError(path + ": " + std::string(k.str()) + ": unknown key (expected a [keys] table)");
  }
  const toml::table* keys = root["keys"].as_table();
  if (!keys || keys->empty()) throw KeyError(path + ": keys: no keys (expected [keys] ID = \"64 hex digits\")");
  for (const auto& [k, v] : *keys) {
    const std::string id(k.str());
    const std::string where = path + ": keys." + id;
    if (!valid_id(id)) throw KeyError(where + ": a key id must have 1-63 characters, none of them a control character");
    const auto hex = v.value<std::string>();
    // The key itself is never echoed in a message.
    if (!hex || hex->size() != 2 * kKeyBytes)
      throw KeyError(where + ": expected a string of 64 hex digits (32 bytes)" +
                     (hex ? ", got " + std::to_string(hex->size()) + " characters" : std::string()));
    Key key;
    key.id = id;
    for (std::size_t b = 0; b < kKeyBytes; ++b) {
      const int hi = hex_digit((*hex)[2 * b]), lo = hex_digit((*hex)[2 * b + 1]);
      if (hi < 0 || lo < 0) throw KeyError(where + ": expected 64 hex digits (0-9, a-f), found another character");
      key.bytes[b] = static_cast<unsigned char>(16 * hi + lo);
    }
    ring.add(key);
  }
  return ring;
}

bool is_envelope(const void* data, std::size_t size) {
  Reader r(data, size);
  std::int64_t hash = 0;
  return data && r.sint(hash) && hash == tracksettle::signed_envelope_t::getHash();
}

AuthResult KeyRing::open(std::string_view channel, const void* data, std::size_t size, const unsigned char*& payload,
                         std::size_t& payload_size, std::string_view& key_id) const {
  if (!is_envelope(data, size)) return AuthResult::Unsigned;
  Reader r(data, size);
  std::int64_t hash = 0;
  std::string_view meant;
  std::int32_t n = 0;
  const unsigned char* tag = nullptr;
  if (!r.sint(hash) || !r.str(key_id) || !r.str(meant) || !r.sint(n) || n < 0 ||
      !r.raw(static_cast<std::size_t>(n), payload) || !r.raw(kTagBytes, tag) || !r.done()) {
    return AuthResult::Malformed;
  }
  payload_size = static_cast<std::size_t>(n);
  const auto it = impl_->index.find(key_id);
  if (it == impl_->index.end()) return AuthResult::UnknownKey;
  crypto_auth_hmacsha256_state st = impl_->entries[it->second]->state;  // a copy: no allocation
  unsigned char mac[kTagBytes];
  crypto_auth_hmacsha256_update(&st, static_cast<const unsigned char*>(data), size - kTagBytes);
  crypto_auth_hmacsha256_final(&st, mac);
  sodium_memzero(&st, sizeof st);
  if (crypto_verify_32(mac, tag) != 0) return AuthResult::BadTag;
  // Authentic, but sent to another channel than it was signed for (a replay onto this one).
  if (meant != channel) return AuthResult::WrongChannel;
  return AuthResult::Ok;
}

bool KeyRing::seal(std::string_view key_id, std::string_view channel, const void* payload, std::size_t size,
                   std::vector<unsigned char>& out) const {
  const auto it = impl_->index.find(key_id);
  if (it == impl_->index.end()) return false;
  encode_unsigned(key_id, channel, payload, size, out);
  crypto_auth_hmacsha256_state st = impl_->entries[it->second]->state;
  crypto_auth_hmacsha256_update(&st, out.data(), out.size() - kTagBytes);
  crypto_auth_hmacsha256_final(&st, out.data() + out.size() - kTagBytes);
  sodium_memzero(&st, sizeof st);
  return true;
}

std::vector<unsigned char> seal(const Key& key, std::string_view channel, const void* payload, std::size_t size) {
  init_sodium();
  std::vector<unsigned char> out;
  encode_unsigned(key.id, channel, payload, size, out);
  crypto_auth_hmacsha256(out.data() + out.size() - kTagBytes, out.data(), out.size() - kTagBytes, key.bytes.data());
  return out;
}

}  // namespace ts::runtime
