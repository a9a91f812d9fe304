#include "quadnav/io/output.hpp"

#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <mutex>
#include <utility>

#include "quadnav/io/error.hpp"

namespace quadnav::io {
namespace {

// Registry of live temporaries. A fixed table of C strings so that a signal handler can walk
// it without allocating; guarded by a mutex for the normal (non-signal) paths.
constexpr std::size_t kMaxTemporaries = 64;
constexpr std::size_t kMaxPath = 4096;
std::array<std::array<char, kMaxPath>, kMaxTemporaries> g_temp_names{};
std::array<std::array<char, kMaxPath>, kMaxTemporaries> g_temp_finals{};  // the file it becomes
std::array<std::atomic<bool>, kMaxTemporaries> g_temp_used{};
std::mutex g_temp_mutex;

// Registry of committed files (final paths), append-only, readable from a signal handler.
constexpr std::size_t kMaxCompleted = 256;
std::array<std::array<char, kMaxPath>, kMaxCompleted> g_done_names{};
std::atomic<std::size_t> g_done_count{0};

int register_temp(const std::string& name, const std::string& final_path) {
  std::lock_guard<std::mutex> lock(g_temp_mutex);
  if (name.size() + 1 > kMaxPath || final_path.size() + 1 > kMaxPath) return -1;
  for (std::size_t i = 0; i < kMaxTemporaries; ++i) {
    if (!g_temp_used[i].load()) {
      std::memcpy(g_temp_names[i].data(), name.c_str(), name.size() + 1);
      std::memcpy(g_temp_finals[i].data(), final_path.c_str(), final_path.size() + 1);
      g_temp_used[i].store(true);
      return static_cast<int>(i);
    }
  }
  return -1;
}

void register_completed(const std::string& path) {
  std::lock_guard<std::mutex> lock(g_temp_mutex);
  const std::size_t n = g_done_count.load();
  if (n >= kMaxCompleted || path.size() + 1 > kMaxPath) return;
  std::memcpy(g_done_names[n].data(), path.c_str(), path.size() + 1);
  g_done_count.store(n + 1);  // published after the name is complete
}

// write(2) of a NUL-terminated string; errors are ignored (nothing else is possible here).
void put(int fd, const char* text) {
  std::size_t len = 0;
  while (text[len] != '\0') ++len;
  while (len > 0) {
    const ssize_t w = ::write(fd, text, len);
    if (w <= 0) {
      if (w < 0 && errno == EINTR) continue;
      return;
    }
    text += w;
    len -= static_cast<std::size_t>(w);
  }
}

void unregister_temp(const std::string& name) {
  std::lock_guard<std::mutex> lock(g_temp_mutex);
  for (std::size_t i = 0; i < kMaxTemporaries; ++i) {
    if (g_temp_used[i].load() && name == g_temp_names[i].data()) {
      g_temp_used[i].store(false);
      return;
    }
  }
}

}  // namespace

void remove_all_temporaries() {
  for (std::size_t i = 0; i < kMaxTemporaries; ++i) {
    if (g_temp_used[i].load()) {
      ::unlink(g_temp_names[i].data());
      g_temp_used[i].store(false);
    }
  }
}

std::vector<std::string> completed_files() {
  std::lock_guard<std::mutex> lock(g_temp_mutex);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < g_done_count.load(); ++i) out.emplace_back(g_done_names[i].data());
  return out;
}

void interrupt_cleanup(int signal_number, int fd) {
  const int saved_errno = errno;
  char num[16];
  int n = 0;
  for (int v = signal_number < 0 ? 0 : signal_number; n == 0 || v > 0; v /= 10) num[n++] = static_cast<char>('0' + v % 10);
  char sig[24] = "signal ";
  int k = 7;
  while (n > 0) sig[k++] = num[--n];
  sig[k] = '\0';
  put(fd, "quadnav: interrupted by ");
  put(fd, sig);
  put(fd, "; partial outputs removed\n");
  const std::size_t done = g_done_count.load();
  for (std::size_t i = 0; i < done; ++i) {
    put(fd, "quadnav: completed: ");
    put(fd, g_done_names[i].data());
    put(fd, "\n");
  }
  std::size_t removed = 0;
  for (std::size_t i = 0; i < kMaxTemporaries; ++i) {
    if (g_temp_used[i].load()) {
      ::unlink(g_temp_names[i].data());
      g_temp_used[i].store(false);
      put(fd, "quadnav: not completed (removed): ");
      put(fd, g_temp_finals[i].data());
      put(fd, "\n");
      ++removed;
    }
  }
  if (done == 0) put(fd, "quadnav: completed: none\n");
  if (removed == 0) put(fd, "quadnav: not completed (removed): none\n");
  errno = saved_errno;
}

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  temp_path_ = path_ + ".part-" + std::to_string(::getpid());
  file_ = std::fopen(temp_path_.c_str(), "wb");
  if (file_ == nullptr) {
    throw InputError(path_, 0, "", std::string("cannot write: ") + std::strerror(errno));
  }
  register_temp(temp_path_, path_);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    if (file_ != nullptr) std::fclose(file_);
    std::remove(temp_path_.c_str());
    unregister_temp(temp_path_);
  }
}

void AtomicFile::write(std::string_view text) {
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size()) {
    throw InputError(path_, 0, "", std::string("write failed: ") + std::strerror(errno));
  }
}

void AtomicFile::commit() {
  if (committed_) return;
  const bool ok = std::fflush(file_) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || !closed || std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    std::remove(temp_path_.c_str());
    unregister_temp(temp_path_);
    committed_ = true;
    throw InputError(path_, 0, "", std::string("cannot complete the file: ") + std::strerror(errno));
  }
  unregister_temp(temp_path_);
  register_completed(path_);
  committed_ = true;
}

std::string format_double(double v) {
  if (std::isnan(v)) return {};
  std::array<char, 32> buf{};
  const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), res.ptr);
}

CsvWriter::CsvWriter(std::string path, std::vector<std::string> columns)
    : file_(std::move(path)), columns_(std::move(columns)) {
  std::string header;
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    if (i > 0) header += ',';
    header += columns_[i];
  }
  header += '\n';
  file_.write(header);
  line_.reserve(columns_.size() * 16);
}

void CsvWriter::row(const std::vector<std::optional<double>>& cells) {
  line_.clear();
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i > 0) line_ += ',';
    if (cells[i]) line_ += format_double(*cells[i]);
  }
  line_ += '\n';
  file_.write(line_);
}

void CsvWriter::row(const double* cells, std::size_t n) {
  line_.clear();
  std::array<char, 32> buf{};
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) line_ += ',';
    if (!std::isnan(cells[i])) {
      const auto res = std::to_chars(buf.data(), buf.data() + buf.size(), cells[i]);
      line_.append(buf.data(), res.ptr);
    }
  }
  line_ += '\n';
  file_.write(line_);
}

std::string json_escape(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char b[8];
          std::snprintf(b, sizeof b, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
          out += b;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

namespace {
std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";  // JSON has no NaN or Inf
  return format_double(v);
}
}  // namespace

JsonObject& JsonObject::add(const std::string& key, double value) { return add_raw(key, json_number(value)); }
JsonObject& JsonObject::add(const std::string& key, long long value) { return add_raw(key, std::to_string(value)); }
JsonObject& JsonObject::add(const std::string& key, unsigned long long value) {
  return add_raw(key, std::to_string(value));
}
JsonObject& JsonObject::add(const std::string& key, bool value) { return add_raw(key, value ? "true" : "false"); }
JsonObject& JsonObject::add(const std::string& key, const std::string& value) {
  return add_raw(key, json_escape(value));
}
JsonObject& JsonObject::add(const std::string& key, const JsonObject& value) {
  children_.push_back(value);
  items_.push_back({key, {}, static_cast<int>(children_.size() - 1)});
  return *this;
}
JsonObject& JsonObject::add(const std::string& key, const std::vector<double>& values) {
  std::string s = "[";
  for (std::size_t i = 0; i < values.size(); ++i) s += (i ? ", " : "") + json_number(values[i]);
  return add_raw(key, s + "]");
}
JsonObject& JsonObject::add_raw(const std::string& key, const std::string& json) {
  items_.push_back({key, json, -1});
  return *this;
}

std::string JsonObject::str(int indent) const {
  if (items_.empty()) return "{}";
  const std::string pad(static_cast<std::size_t>(indent + 2), ' ');
  std::string out = "{\n";
  for (std::size_t i = 0; i < items_.size(); ++i) {
    const Item& it = items_[i];
    out += pad + json_escape(it.key) + ": ";
    out += it.child >= 0 ? children_[static_cast<std::size_t>(it.child)].str(indent + 2) : it.raw;
    out += i + 1 < items_.size() ? ",\n" : "\n";
  }
  return out + std::string(static_cast<std::size_t>(indent), ' ') + "}";
}

AtomicOstream::AtomicOstream(std::string path) : std::ostream(nullptr), file_(std::move(path)) {
  rdbuf(&buffer_);
  exceptions(std::ios::badbit);
}

// Unbuffered here: AtomicFile's stdio stream buffers.
AtomicOstream::Buffer::int_type AtomicOstream::Buffer::overflow(int_type c) {
  if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
  const char ch = traits_type::to_char_type(c);
  file_.write(std::string_view(&ch, 1));
  return c;
}

std::streamsize AtomicOstream::Buffer::xsputn(const char* s, std::streamsize n) {
  file_.write(std::string_view(s, static_cast<std::size_t>(n)));
  return n;
}

void AtomicOstream::commit() {
  flush();
  file_.commit();
}

void write_text_file(const std::string& path, const std::string& text) {
  AtomicFile f(path);
  f.write(text);
  f.commit();
}

}  // namespace quadnav::io
