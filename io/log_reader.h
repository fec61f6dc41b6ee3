// Reading a diffctl CSV log (docs/log.md) whole, for
// `diffctl report` and replays. Numeric cells are parsed with std::from_chars
// (no locale, no allocation per cell); non-numeric cells (e.g. `mode`) are
// interned per column, so a 600 000-row log costs its numbers and a few bytes
// a row for its text.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace diffctl {

/// A CSV log of diffctl (docs/log.md), read whole.
struct LogTable {
  /// The text cells of one column, interned: `ids` is empty when the column
  /// has no non-numeric cell, else one index into `strings` per row
  /// (`strings[0]` is "": an empty or numeric cell).
  struct TextColumn {
    std::vector<std::string> strings{std::string()};
    std::vector<std::uint32_t> ids;
  };

  std::string path;
  std::vector<std::string> columns;         // header names, in order
  std::vector<std::vector<double>> values;  // values[row][col]; NaN when empty or not a number
  std::vector<TextColumn> text;             // text[col]: its non-numeric cells (e.g. mode)
  /// What was read around: "FILE:LINE: the last row is cut short (...): left out".
  std::vector<std::string> warnings;

  int Column(std::string_view name) const;    // -1 when absent
  double At(std::size_t row, int col) const;  // NaN when col < 0 (or out of range)
  /// The cell as written when it is not a number (e.g. the mode), "" for a
  /// numeric or empty cell, or when col < 0.
  std::string_view Text(std::size_t row, int col) const;
  std::size_t rows() const { return values.size(); }
};

/// Reads a log; throws std::runtime_error "FILE:LINE: what is wrong" for a
/// missing file ("FILE: ..."), no header, a row with the wrong number of
/// fields, or a header without a `t` column, an empty or duplicate column
/// name. The one exception: a LAST row with too few fields, as a run leaves
/// when it stops while writing it, is left out with a line in `warnings`. Rows must have a numeric, non-decreasing t (else an error naming the
/// line). Blank lines are skipped; a trailing '\r' (CRLF) is dropped; cells
/// are not quoted (diffctl never writes a comma inside a cell).
LogTable ReadLog(const std::string& path);

/// The row at or before time t (binary search on t); 0 when t is before the
/// first row or the log has none.
std::size_t RowAt(const LogTable& log, double t);

}  // namespace diffctl
