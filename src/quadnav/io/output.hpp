#pragma once
// Output files that never look whole before they are: each is written under a temporary name
// in the same directory and renamed into place by commit(). A file that is destroyed without
// commit() removes its temporary. Every live temporary is registered so that a signal handler
// can remove them all (remove_all_temporaries()).

#include <cstdio>
#include <optional>
#include <ostream>
#include <streambuf>
#include <string>
#include <string_view>
#include <vector>

namespace quadnav::io {

class AtomicFile {
 public:
  /// Opens `path`'s temporary for writing; throws InputError if it cannot.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(std::string_view text);
  /// Flushes, closes and renames the temporary to the final path. Throws on I/O failure.
  void commit();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::string temp_path_;
  std::FILE* file_{nullptr};
  bool committed_{false};
};

/// An std::ostream onto an AtomicFile, for writers that take a stream (telemetry's raw.csv and
/// errors.json): the same temporary, registry and commit(). A write error throws from the stream
/// operation (badbit is an exception here), so a failed write is never silent.
class AtomicOstream final : public std::ostream {
 public:
  explicit AtomicOstream(std::string path);
  /// Flushes and commits the file (AtomicFile::commit).
  void commit();
  const std::string& path() const { return file_.path(); }

 private:
  class Buffer final : public std::streambuf {
   public:
    explicit Buffer(AtomicFile& file) : file_(file) {}

   protected:
    int_type overflow(int_type c) override;
    std::streamsize xsputn(const char* s, std::streamsize n) override;

   private:
    AtomicFile& file_;
  };
  AtomicFile file_;
  Buffer buffer_{file_};
};

/// Removes every temporary of an uncommitted AtomicFile (async-signal-tolerant: unlink only).
void remove_all_temporaries();

/// Final paths of the files this process committed, in commit order (the first 256 are kept).
std::vector<std::string> completed_files();

/// For a signal handler (async-signal-safe: unlink(2) and write(2) only, no allocation): removes
/// every live temporary and writes to `fd` one line per committed file ("quadnav: completed:
/// PATH") and per removed one ("quadnav: not completed (removed): PATH"), after a first line
/// naming the signal.
void interrupt_cleanup(int signal_number, int fd);

/// Shortest text that reads back to the same double ("" for NaN, i.e. an empty CSV cell).
std::string format_double(double v);

/// A CSV table written row by row: header first, then rows of optional cells.
class CsvWriter {
 public:
  CsvWriter(std::string path, std::vector<std::string> columns);
  const std::vector<std::string>& columns() const { return columns_; }
  /// One row; std::nullopt or NaN gives an empty cell. Size must equal the column count.
  void row(const std::vector<std::optional<double>>& cells);
  void row(const double* cells, std::size_t n);
  void commit() { file_.commit(); }

 private:
  AtomicFile file_;
  std::vector<std::string> columns_;
  std::string line_;
};

/// A small JSON object writer (keys in insertion order), for summary.json files.
class JsonObject {
 public:
  JsonObject& add(const std::string& key, double value);
  JsonObject& add(const std::string& key, long long value);
  JsonObject& add(const std::string& key, unsigned long long value);
  /// std::uint64_t and std::size_t (unsigned long on LP64), the counters' type, without a cast.
  JsonObject& add(const std::string& key, unsigned long value) { return add(key, static_cast<unsigned long long>(value)); }
  JsonObject& add(const std::string& key, int value) { return add(key, static_cast<long long>(value)); }
  JsonObject& add(const std::string& key, bool value);
  JsonObject& add(const std::string& key, const std::string& value);
  JsonObject& add(const std::string& key, const char* value) { return add(key, std::string(value)); }
  JsonObject& add(const std::string& key, const JsonObject& value);
  JsonObject& add(const std::string& key, const std::vector<double>& values);
  JsonObject& add_raw(const std::string& key, const std::string& json);
  std::string str(int indent = 0) const;
  bool empty() const { return items_.empty(); }

 private:
  struct Item {
    std::string key;
    std::string raw;   // the value's JSON text, unless child >= 0
    int child{-1};     // index into children_ for a nested object
  };
  std::vector<Item> items_;
  std::vector<JsonObject> children_;
};

std::string json_escape(const std::string& s);

/// Writes `text` to `path` atomically.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace quadnav::io
