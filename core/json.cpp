#include "json.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <vector>

#include "error.hpp"

namespace compctl {

nlohmann::json double_to_json(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return x;
}

double double_from_json(const nlohmann::json& j, const std::string& field) {
  if (j.is_number()) return j.get<double>();
  if (j.is_string()) {
    const auto& s = j.get_ref<const std::string&>();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
    if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
  }
  throw StateError("'" + field + "' must be a number, got " + j.dump());
}

std::uint64_t count_from_json(const nlohmann::json& j, const std::string& field) {
  if (!j.is_number_integer() || (!j.is_number_unsigned() && j.get<std::int64_t>() < 0))
    throw StateError("'" + field + "' must be an integer >= 0, got " + quoted_prefix(j.dump()));
  return j.get<std::uint64_t>();
}

nlohmann::json vector_to_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(double_to_json(v[i]));
  return a;
}

Eigen::VectorXd vector_from_json(const nlohmann::json& j, const std::string& field) {
  if (!j.is_array()) throw StateError("'" + field + "' must be an array of numbers, got " + j.dump());
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i)
    v[static_cast<Eigen::Index>(i)] = double_from_json(j[i], field + "[" + std::to_string(i) + "]");
  return v;
}

nlohmann::json matrix_to_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) rows.push_back(vector_to_json(m.row(r).transpose()));
  return rows;
}

Eigen::MatrixXd matrix_from_json(const nlohmann::json& j, const std::string& field) {
  if (!j.is_array()) throw StateError("'" + field + "' must be an array of rows, got " + j.dump());
  if (j.empty()) return Eigen::MatrixXd(0, 0);
  const auto cols = static_cast<Eigen::Index>(j[0].size());
  Eigen::MatrixXd m(static_cast<Eigen::Index>(j.size()), cols);
  for (std::size_t r = 0; r < j.size(); ++r) {
    Eigen::VectorXd row = vector_from_json(j[r], field + "[" + std::to_string(r) + "]");
    if (row.size() != cols) throw StateError("'" + field + "': rows of unequal length");
    m.row(static_cast<Eigen::Index>(r)) = row.transpose();
  }
  return m;
}

namespace {

// Writes text to path (created or truncated); returns 0 or the errno of the failing call. sync: fsync before
// closing, so that a file system that allocates late (ext4) reports a full disk here.
int write_whole_file(const std::string& path, const std::string& text, bool sync) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return errno;
  const char* next = text.data();
  std::size_t left = text.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, next, left);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      ::close(fd);
      return error;
    }
    next += n;
    left -= static_cast<std::size_t>(n);
  }
  if (sync && ::fsync(fd) != 0) {
    const int error = errno;
    ::close(fd);
    return error;
  }
  return ::close(fd) == 0 ? 0 : errno;
}

// "<name>.tmp.<pid>" of a process that no longer runs: what write_file_atomically() leaves when killed.
bool stale_temporary(const std::string& name) {
  const std::size_t at = name.rfind(".tmp.");
  if (at == std::string::npos || at + 5 == name.size()) return false;
  const std::string digits = name.substr(at + 5);
  if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return false;
  const auto pid = static_cast<pid_t>(std::stol(digits));
  return pid != ::getpid() && ::kill(pid, 0) != 0 && errno == ESRCH;
}

}  // namespace

void write_file_atomically(const std::string& path, const std::string& text) {
  std::filesystem::path temp(path);
  temp += ".tmp." + std::to_string(::getpid());
  if (const int error = write_whole_file(temp.string(), text, false)) {
    ::unlink(temp.c_str());
    throw std::runtime_error("cannot write '" + path + "' (through '" + temp.string() + "'): " + std::strerror(error));
  }
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    const int error = errno;
    ::unlink(temp.c_str());
    throw std::runtime_error("cannot rename '" + temp.string() + "' to '" + path + "': " + std::strerror(error));
  }
}

void prepare_output_folder(const std::string& dir, const std::string& field) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw ConfigError(
        field, "'" + dir + "'",
        "cannot be created as a folder" + (ec ? ": " + ec.message() : std::string(": a file is in the way")));
  const std::string probe = (fs::path(dir) / (".compctl-write-test." + std::to_string(::getpid()))).string();
  const int error = write_whole_file(probe, "compctl checks that this folder takes files\n", true);
  ::unlink(probe.c_str());
  if (error) throw ConfigError(field, "'" + dir + "'", std::string("is not writable: ") + std::strerror(error));
  for (const auto& entry : fs::directory_iterator(dir, ec))
    if (entry.is_regular_file(ec) && stale_temporary(entry.path().filename().string())) fs::remove(entry.path(), ec);
}

nlohmann::json parse_json(const std::string& text, const std::string& field, const std::string& value) {
  using Event = nlohmann::json::parse_event_t;
  // The keys of each object being read, innermost last: nlohmann keeps the last of two equal keys silently.
  std::vector<std::set<std::string>> keys;
  const auto check = [&](int depth, Event event, nlohmann::json& parsed) {
    if ((event == Event::object_start || event == Event::array_start) && depth >= kMaxJsonDepth)
      throw ConfigError(
          field, value,
          "nests deeper than " + std::to_string(kMaxJsonDepth) + " levels of arrays and objects (the limit)");
    if (event == Event::object_start) keys.emplace_back();
    if (event == Event::object_end) keys.pop_back();
    if (event == Event::key && !keys.back().insert(parsed.get<std::string>()).second)
      throw ConfigError(field, value,
                        "gives the key \"" + quoted_prefix(parsed.get<std::string>()) +
                            "\" twice in one object (which one counts would be a guess)");
    return true;
  };
  try {
    return nlohmann::json::parse(text, check);
  } catch (const nlohmann::json::parse_error& e) {
    throw ConfigError(field, value, std::string("is not valid JSON: ") + e.what());
  } catch (const nlohmann::json::out_of_range& e) {
    // 1e999: nlohmann's text is "[json.exception.out_of_range.406] number overflow parsing '1e999'".
    const std::string what = e.what();
    const std::size_t start = what.find("] ");
    throw ConfigError(field, value,
                      "holds a number beyond a double's range (" +
                          (start == std::string::npos ? what : what.substr(start + 2)) + ")");
  }
}

std::string read_text_file(const std::string& path, const std::string& field) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(field, "'" + path + "'", "cannot be opened");
  std::string text;
  std::vector<char> piece(std::size_t{1} << 16);
  while (in) {
    in.read(piece.data(), static_cast<std::streamsize>(piece.size()));
    text.append(piece.data(), static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxJsonFileBytes)
      throw ConfigError(
          field, "'" + path + "'",
          "is larger than " + std::to_string(kMaxJsonFileBytes >> 20) + " MiB (the limit of a file compctl reads)");
  }
  if (in.bad()) throw ConfigError(field, "'" + path + "'", "cannot be read");
  return text;
}

nlohmann::json read_json_file(const std::string& path) {
  return parse_json(read_text_file(path, "file"), "file", "'" + path + "'");
}

}  // namespace compctl
