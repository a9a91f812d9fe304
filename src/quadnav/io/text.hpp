#pragma once
// Small text helpers shared by the line-based readers (shard files, test fixtures).

#include <string>
#include <string_view>
#include <vector>

namespace quadnav::io {

/// The fields of `text` between separators, untrimmed; n separators give n + 1 fields.
inline std::vector<std::string> split(std::string_view text, char separator) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= text.size(); ++i) {
    if (i == text.size() || text[i] == separator) {
      out.emplace_back(text.substr(start, i - start));
      start = i + 1;
    }
  }
  return out;
}

}  // namespace quadnav::io
