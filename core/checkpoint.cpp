#include "checkpoint.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string_view>

#include "error.hpp"
#include "hash.hpp"
#include "json.hpp"

namespace compctl {
namespace {

namespace fs = std::filesystem;

std::string quoted(const std::string& s) { return "'" + s + "'"; }

// A file begins with its checksum, which covers every byte after it (the newline at the end too): a byte-exact
// check of what write() wrote, so that any change, in whitespace too, is found (write_text() joins serialised
// parts, so the text is the one canonical form there is; re-serialising a parsed file would not give it back).
constexpr std::string_view kChecksumHead = "{\"checksum\":\"fnv1a64:";
constexpr std::size_t kChecksumDigits = 16;
constexpr std::string_view kChecksumTail = "\",";

// body: the file's text after the checksum member, beginning with the next member.
std::string with_checksum(const std::string& body) {
  return std::string(kChecksumHead) + hash_text(fnv1a(body)) + std::string(kChecksumTail) + body;
}

// Throws ConfigError naming the file and the field unless text begins with a checksum that matches the rest.
void verify_checksum(const std::string& text, const std::string& file) {
  const std::size_t body_at = kChecksumHead.size() + kChecksumDigits + kChecksumTail.size();
  const std::string_view digits = std::string_view(text).substr(std::min(text.size(), kChecksumHead.size()), 16);
  const bool laid_out = text.size() >= body_at && text.starts_with(kChecksumHead) &&
                        hash_from_text(digits).has_value() &&
                        std::string_view(text).substr(kChecksumHead.size() + kChecksumDigits, 2) == kChecksumTail;
  const std::string damaged = "; it was left as it is: restore it from a copy, or start again in another folder";
  if (!laid_out)
    throw ConfigError("checkpoint", quoted(file),
                      "is damaged: its field 'checksum' (\"fnv1a64:<16 hex digits>\", first in the file) is missing "
                      "or malformed" +
                          damaged);
  const std::string actual = hash_text(fnv1a(std::string_view(text).substr(body_at)));
  if (actual != digits)
    throw ConfigError("checkpoint", quoted(file),
                      "is damaged: its field 'checksum' = fnv1a64:" + std::string(digits) +
                          " does not match its content (fnv1a64:" + actual + ")" + damaged);
}

// The envelope fields every version-1 file must have, with a check of their type.
void require_envelope_field(const nlohmann::json& j, const char* field, bool ok, const std::string& file) {
  if (!j.contains(field) || !ok)
    throw ConfigError("checkpoint", quoted(file),
                      std::string("is not a usable checkpoint: field '") + field + "' is missing or of the wrong type");
}

// An exclusive, non-blocking flock on DIR/checkpoint.lock; ConfigError when another process holds it.
std::shared_ptr<const int> lock_folder(const std::string& dir) {
  const std::string path = (fs::path(dir) / Checkpoint::kLockName).string();
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw ConfigError("checkpoint", quoted(path), std::string("cannot be opened: ") + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int error = errno;
    ::close(fd);
    throw ConfigError("checkpoint", quoted(dir),
                      error == EWOULDBLOCK ? std::string("is in use by another compctl process (it holds ") + path + ")"
                                           : std::string("cannot be locked: ") + std::strerror(error));
  }
  return std::shared_ptr<const int>(new int(fd), [](const int* p) {
    ::close(*p);
    delete p;
  });
}

void first_difference_at(const nlohmann::json& a, const nlohmann::json& b, const std::string& path,
                         std::optional<JsonDifference>& out) {
  if (out || a == b) return;
  if (a.is_object() && b.is_object()) {
    // nlohmann's objects iterate in sorted key order; walk the union of both key sets in that order.
    auto ia = a.begin(), ib = b.begin();
    while (!out && (ia != a.end() || ib != b.end())) {
      const bool take_a = ib == b.end() || (ia != a.end() && ia.key() < ib.key());
      const bool take_b = ia == a.end() || (ib != b.end() && ib.key() < ia.key());
      const std::string key = take_a ? ia.key() : ib.key();
      const std::string sub = path.empty() ? key : path + "." + key;
      if (take_a) {
        out = JsonDifference{sub, *ia, nullptr, false, true};
      } else if (take_b) {
        out = JsonDifference{sub, nullptr, *ib, true, false};
      } else {
        first_difference_at(*ia, *ib, sub, out);
        ++ia;
        ++ib;
      }
    }
    return;
  }
  if (a.is_array() && b.is_array()) {
    const std::size_t n = std::min(a.size(), b.size());
    for (std::size_t i = 0; i < n && !out; ++i)
      first_difference_at(a[i], b[i], path + "[" + std::to_string(i) + "]", out);
    if (!out)
      out = JsonDifference{path + "[" + std::to_string(n) + "]", n < a.size() ? a[n] : nlohmann::json(),
                           n < b.size() ? b[n] : nlohmann::json(), n >= a.size(), n >= b.size()};
    return;
  }
  out = JsonDifference{path, a, b};
}

}  // namespace

std::string Checkpoint::file() const { return (fs::path(dir_) / kFileName).string(); }

bool Checkpoint::exists(const std::string& dir) {
  std::error_code ec;
  return fs::exists(fs::path(dir) / kFileName, ec);
}

Checkpoint Checkpoint::start(const std::string& dir, std::string command, nlohmann::json settings,
                             nlohmann::json identity, std::uint64_t every) {
  if (every == 0) throw ConfigError("checkpoint_every", "0", "must be at least 1");
  if (exists(dir))
    throw ConfigError("checkpoint", quoted(dir),
                      "already holds a checkpoint (" + (fs::path(dir) / kFileName).string() +
                          "), which a new run would overwrite: go on from it with --resume " + dir +
                          ", or choose another folder");
  prepare_output_folder(dir, "--checkpoint");
  std::shared_ptr<const int> lock = lock_folder(dir);
  // Checked again under the lock: another process may have begun here since.
  if (exists(dir))
    throw ConfigError("checkpoint", quoted(dir),
                      "already holds a checkpoint (" + (fs::path(dir) / kFileName).string() +
                          "), which a new run would overwrite: go on from it with --resume " + dir +
                          ", or choose another folder");
  Checkpoint c;
  c.lock_ = std::move(lock);
  c.dir_ = dir;
  c.command_ = std::move(command);
  c.settings_ = std::move(settings);
  c.identity_ = std::move(identity);
  c.every_ = every;
  return c;
}

Checkpoint Checkpoint::open(const std::string& dir, const std::string& command) {
  const std::string file = (fs::path(dir) / kFileName).string();
  if (!exists(dir)) throw ConfigError("resume", quoted(dir), "holds no checkpoint (" + file + " does not exist)");
  std::shared_ptr<const int> lock = lock_folder(dir);
  nlohmann::json j;
  std::string text;
  try {
    text = read_text_file(file, "checkpoint");
    j = parse_json(text, "checkpoint", quoted(file));
  } catch (const ConfigError& e) {
    throw ConfigError(
        "checkpoint", quoted(file),
        "is corrupt (" + e.why() +
            "; e.g. truncated); it was left as it is: repair or remove it, or start again in another folder");
  }
  if (!j.is_object() || j.value("format", std::string()) != kFormat)
    throw ConfigError("checkpoint", quoted(file),
                      std::string("is not a compctl checkpoint (no \"format\": \"") + kFormat + "\")");
  require_envelope_field(j, "version", j.contains("version") && j["version"].is_number_integer(), file);
  if (j["version"].get<std::int64_t>() != kVersion)
    throw ConfigError(
        "checkpoint", quoted(file),
        "has format version " + j["version"].dump() + "; this build reads version " + std::to_string(kVersion) +
            (j["version"] == 1 ? " (version 1 had no checksum: finish that run with the build that began it)" : ""));
  verify_checksum(text, file);
  require_envelope_field(j, "command", j.contains("command") && j["command"].is_string(), file);
  if (j["command"].get<std::string>() != command)
    throw ConfigError(
        "checkpoint", quoted(file),
        "was written by 'compctl " + j["command"].get<std::string>() + "', not 'compctl " + command + "'");
  require_envelope_field(j, "settings", j.contains("settings") && j["settings"].is_object(), file);
  require_envelope_field(j, "identity", j.contains("identity"), file);
  require_envelope_field(
      j, "every", j.contains("every") && j["every"].is_number_unsigned() && j["every"].get<std::uint64_t>() > 0, file);
  require_envelope_field(j, "writes", j.contains("writes") && j["writes"].is_number_unsigned(), file);
  require_envelope_field(j, "state", j.contains("state"), file);
  Checkpoint c;
  c.lock_ = std::move(lock);
  c.dir_ = dir;
  c.command_ = command;
  c.settings_ = std::move(j["settings"]);
  c.identity_ = std::move(j["identity"]);
  c.every_ = j["every"].get<std::uint64_t>();
  c.writes_ = j["writes"].get<std::uint64_t>();
  c.state_ = std::move(j["state"]);
  return c;
}

void Checkpoint::set_every(std::uint64_t every) {
  if (every == 0) throw ConfigError("checkpoint_every", "0", "must be at least 1");
  every_ = every;
}

void Checkpoint::check_identity(const nlohmann::json& identity) const {
  const std::optional<JsonDifference> d = first_difference(identity_, identity);
  if (!d) return;
  // A setting this version records and the checkpoint does not: no value of it would give the checkpoint's results.
  if (d->missing_a)
    throw ConfigError("checkpoint", quoted(file()),
                      "was written by an older compctl, which did not record the setting '" + d->path +
                          "' (this version's is " + d->b.dump() +
                          "); this compctl cannot resume it: start again with --checkpoint in another folder (or "
                          "remove " +
                          dir_ + "), or resume it with the compctl that wrote it");
  throw ConfigError(d->path.empty() ? "settings" : d->path, d->b.dump(),
                    "differs from the setting the checkpoint " + file() + " was made with (" + d->a.dump() +
                        "): resume with the same settings, or start again in another folder");
}

void Checkpoint::restore(const std::function<void(const nlohmann::json& state)>& read) const {
  try {
    read(state_);
  } catch (const std::exception& e) {
    throw ConfigError("checkpoint", quoted(file()), std::string("is not a usable checkpoint: ") + e.what());
  }
}

void Checkpoint::remove_stale_temporaries() const {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir_, ec)) {
    // write_file_atomically() names its temporary file after the target: "<target>.tmp.<pid>".
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file(ec) && name.rfind(std::string(kFileName) + ".tmp.", 0) == 0) fs::remove(entry.path(), ec);
  }
}

void Checkpoint::write(const nlohmann::json& state) { write_text(state.dump()); }

void Checkpoint::write_text(const std::string& state_text) {
  std::lock_guard lock(*mutex_);
  const nlohmann::json envelope = {{"format", kFormat},     {"version", kVersion},   {"command", command_},
                                   {"settings", settings_}, {"identity", identity_}, {"every", every_},
                                   {"writes", writes_ + 1}};
  // The envelope's members, then the state as the last one: "{...}" becomes "{..., "state": STATE}".
  // After the checksum, the envelope's members, then the state as the last one: "{...}" becomes
  // "{"checksum":"...", ..., "state": STATE}".
  std::string body = envelope.dump();
  body.erase(0, 1);
  body.pop_back();
  body += ",\"state\":";
  body += state_text;
  body += "}\n";
  write_file_atomically(file(), with_checksum(body));
  ++writes_;
}

std::string Checkpoint::seal(nlohmann::json checkpoint) {
  if (checkpoint.is_object()) checkpoint.erase("checksum");
  std::string body = checkpoint.dump();
  if (body.size() < 2 || body.front() != '{') throw std::invalid_argument("Checkpoint::seal: not a JSON object");
  body.erase(0, 1);
  return with_checksum(body + "\n");
}

std::optional<JsonDifference> first_difference(const nlohmann::json& a, const nlohmann::json& b) {
  std::optional<JsonDifference> out;
  first_difference_at(a, b, "", out);
  return out;
}

}  // namespace compctl
