#include "io/log_reader.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <unordered_map>

#include <sys/stat.h>

#include <fmt/format.h>

namespace diffctl {

int LogTable::Column(std::string_view name) const {
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (columns[c] == name) return static_cast<int>(c);
  }
  return -1;
}

double LogTable::At(std::size_t row, int col) const {
  if (col < 0 || row >= values.size()) return std::numeric_limits<double>::quiet_NaN();
  const std::vector<double>& r = values[row];
  return static_cast<std::size_t>(col) < r.size() ? r[static_cast<std::size_t>(col)]
                                                  : std::numeric_limits<double>::quiet_NaN();
}

std::string_view LogTable::Text(std::size_t row, int col) const {
  if (col < 0 || static_cast<std::size_t>(col) >= text.size()) return {};
  const TextColumn& c = text[static_cast<std::size_t>(col)];
  if (row >= c.ids.size()) return {};
  return c.strings[c.ids[row]];
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// The cell as a number; false when it is not one (empty cells are NaN and
// "numeric"). Accepts what std::from_chars does (incl. "nan", "inf") and a
// leading '+'.
bool ParseNumber(std::string_view cell, double* out) {
  if (cell.empty()) {
    *out = kNaN;
    return true;
  }
  if (cell.front() == ' ' || cell.back() == ' ' || cell.front() == '\t' || cell.back() == '\t') {
    cell = Trim(cell);
    if (cell.empty()) {
      *out = kNaN;
      return true;
    }
  }
  const char* begin = cell.data();
  const char* end = begin + cell.size();
  if (*begin == '+' && cell.size() > 1) ++begin;
  const auto [ptr, ec] = std::from_chars(begin, end, *out);
  if (ptr == end && ec == std::errc()) return true;
  if (ptr == end && ec == std::errc::result_out_of_range) {  // 1e999, 1e-999: ±inf, ±0
    *out = std::strtod(std::string(cell).c_str(), nullptr);
    return true;
  }
  *out = kNaN;
  return false;
}

// A cell for a message: at most 40 bytes.
std::string Shown(std::string_view cell) {
  return cell.size() <= 40 ? std::string(cell) : std::string(cell.substr(0, 37)) + "...";
}

class Reader {
 public:
  explicit Reader(const std::string& path) { log_.path = path; }

  LogTable Read() {
    struct FileCloser {
      void operator()(std::FILE* f) const { std::fclose(f); }
    };
    std::unique_ptr<std::FILE, FileCloser> file(std::fopen(log_.path.c_str(), "rb"));
    if (!file) {
      throw std::runtime_error(
          fmt::format("{}: cannot open the log: {}", log_.path, std::strerror(errno)));
    }
    struct stat st {};
    if (fstat(fileno(file.get()), &st) == 0 && S_ISDIR(st.st_mode)) {
      throw std::runtime_error(fmt::format("{}: cannot read the log: it is a directory", log_.path));
    }
    file_size_ = st.st_size > 0 ? static_cast<std::size_t>(st.st_size) : 0;

    std::vector<char> buf(std::size_t{1} << 22);
    std::size_t begin = 0, end = 0;
    bool eof = false;
    while (true) {
      const void* nl =
          begin < end ? std::memchr(buf.data() + begin, '\n', end - begin) : nullptr;
      if (nl == nullptr) {
        if (eof) {
          if (begin < end) Line(std::string_view(buf.data() + begin, end - begin));
          break;
        }
        std::memmove(buf.data(), buf.data() + begin, end - begin);
        end -= begin;
        begin = 0;
        if (end == buf.size()) buf.resize(buf.size() * 2);  // a line longer than the buffer
        const std::size_t n = std::fread(buf.data() + end, 1, buf.size() - end, file.get());
        if (n == 0) {
          if (std::ferror(file.get())) {
            throw std::runtime_error(fmt::format("{}:{}: cannot read the log: {}", log_.path,
                                                 line_ + 1, std::strerror(errno)));
          }
          eof = true;
        }
        end += n;
        continue;
      }
      const std::size_t stop = static_cast<std::size_t>(static_cast<const char*>(nl) - buf.data());
      Line(std::string_view(buf.data() + begin, stop - begin));
      begin = stop + 1;
    }
    if (log_.columns.empty()) {
      throw std::runtime_error(fmt::format("{}:{}: no header: the log is empty", log_.path,
                                           std::max<std::size_t>(line_, 1)));
    }
    if (short_line_ != 0) {
      log_.warnings.push_back(fmt::format(
          "{}:{}: the last row is cut short ({}), as by a run that stopped while writing it: "
          "left out",
          log_.path, short_line_, short_row_));
    }
    const std::size_t rows = log_.values.size();
    for (LogTable::TextColumn& c : log_.text) {
      if (!c.ids.empty()) c.ids.resize(rows, 0);
    }
    return std::move(log_);
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw std::runtime_error(fmt::format("{}:{}: {}", log_.path, line_, what));
  }

  void Line(std::string_view line) {
    ++line_;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_ == 1 && line.starts_with("\xEF\xBB\xBF")) line.remove_prefix(3);  // UTF-8 BOM
    if (Trim(line).empty()) return;
    if (log_.columns.empty()) {
      Header(line);
    } else {
      Row(line);
    }
  }

  void Header(std::string_view line) {
    bool all_numeric = true, any_name = false;
    std::size_t pos = 0;
    while (true) {
      const std::size_t comma = line.find(',', pos);
      const std::string_view name =
          Trim(line.substr(pos, comma == std::string_view::npos ? std::string_view::npos
                                                                : comma - pos));
      double v;
      if (!name.empty()) {
        any_name = true;
        if (!ParseNumber(name, &v)) all_numeric = false;
      }
      log_.columns.emplace_back(name);
      if (comma == std::string_view::npos) break;
      pos = comma + 1;
    }
    if (any_name && all_numeric) {
      Fail(fmt::format("no header: the first line is data ({} numbers); a log starts with its "
                       "column names (t,x,y,h,...)",
                       log_.columns.size()));
    }
    std::unordered_map<std::string_view, std::size_t> seen;
    for (std::size_t c = 0; c < log_.columns.size(); ++c) {
      if (log_.columns[c].empty()) Fail(fmt::format("header: column {} has no name", c + 1));
      const auto [it, added] = seen.emplace(log_.columns[c], c);
      if (!added) {
        Fail(fmt::format("header: column '{}' appears twice (columns {} and {})",
                         Shown(log_.columns[c]), it->second + 1, c + 1));
      }
    }
    t_col_ = log_.Column("t");
    if (t_col_ < 0) Fail("header: no 't' column (the cycle's time [s])");
    log_.text.resize(log_.columns.size());
    last_text_.assign(log_.columns.size(), 0);
    maps_.resize(log_.columns.size());
  }

  std::uint32_t Intern(std::size_t col, std::string_view cell) {
    LogTable::TextColumn& c = log_.text[col];
    const std::uint32_t last = last_text_[col];
    if (last != 0 && c.strings[last] == cell) return last;
    auto& map = maps_[col];
    const auto it = map.find(std::string(cell));
    std::uint32_t id;
    if (it != map.end()) {
      id = it->second;
    } else {
      id = static_cast<std::uint32_t>(c.strings.size());
      c.strings.emplace_back(cell);
      map.emplace(std::string(cell), id);
    }
    last_text_[col] = id;
    return id;
  }

  void Row(std::string_view line) {
    if (short_line_ != 0) {  // a short row with rows after it was not cut: malformed
      line_ = short_line_;
      Fail(short_row_);
    }
    const std::size_t ncols = log_.columns.size();
    const std::size_t row = log_.values.size();
    if (row == 0 && file_size_ > 0) {  // reserve from the size of the first row
      log_.values.reserve(file_size_ / std::max<std::size_t>(line.size() + 1, 16) + 16);
    }
    std::vector<double>& values = log_.values.emplace_back(ncols, kNaN);
    std::size_t col = 0;
    const char* p = line.data();
    const char* const end = p + line.size();
    while (true) {
      const char* comma = static_cast<const char*>(std::memchr(p, ',', static_cast<std::size_t>(end - p)));
      const char* stop = comma != nullptr ? comma : end;
      if (col >= ncols) {
        std::size_t fields = ncols + 1;
        for (const char* q = stop; q < end; ++q) fields += *q == ',';
        log_.values.pop_back();
        Fail(fmt::format("{} fields, the header has {}", fields, ncols));  // fields > 1
      }
      const std::string_view cell(p, static_cast<std::size_t>(stop - p));
      double v;
      if (!ParseNumber(cell, &v)) {
        LogTable::TextColumn& tc = log_.text[col];
        if (tc.ids.size() < row) tc.ids.resize(row, 0);
        tc.ids.push_back(Intern(col, Trim(cell)));
      }
      values[col] = v;
      ++col;
      if (comma == nullptr) break;
      p = comma + 1;
    }
    if (col != ncols) {
      // Too few fields: the cut of a run that stopped mid-row, if no row follows.
      log_.values.pop_back();
      short_row_ = fmt::format("{} field{}, the header has {}", col, col == 1 ? "" : "s", ncols);
      short_line_ = line_;
      return;
    }
    const double t = values[static_cast<std::size_t>(t_col_)];
    if (!std::isfinite(t)) {
      const std::string shown = Shown(log_.Text(row, t_col_));
      log_.values.pop_back();
      Fail(fmt::format("t is not a number ('{}')", shown));
    }
    if (row > 0 && t < last_t_) {
      log_.values.pop_back();
      Fail(fmt::format("t = {} is before the previous row's t = {}: rows must be in time order", t,
                       last_t_));
    }
    last_t_ = t;
  }

  LogTable log_;
  std::size_t line_ = 0;
  std::size_t file_size_ = 0;
  int t_col_ = -1;
  double last_t_ = 0.0;
  std::size_t short_line_ = 0;  // a row with too few fields (0: none yet)
  std::string short_row_;       // and what was wrong with it
  std::vector<std::uint32_t> last_text_;
  std::vector<std::unordered_map<std::string, std::uint32_t>> maps_;
};

}  // namespace

LogTable ReadLog(const std::string& path) { return Reader(path).Read(); }

std::size_t RowAt(const LogTable& log, double t) {
  const int col = log.Column("t");
  if (col < 0 || log.values.empty()) return 0;
  const std::size_t c = static_cast<std::size_t>(col);
  // The first row with t_row > t, minus one.
  const auto it = std::upper_bound(
      log.values.begin(), log.values.end(), t,
      [c](double value, const std::vector<double>& row) { return value < row[c]; });
  const std::size_t after = static_cast<std::size_t>(it - log.values.begin());
  return after == 0 ? 0 : after - 1;
}

}  // namespace diffctl
