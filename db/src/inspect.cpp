// describe / runQuery / check: what `fmp db info`, `fmp db query` and `fmp db check` print.
#include "fmp/db/inspect.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>

#include "array_functions.h"
#include "fmp/core/error.h"
#include "fmp/db/database.h"
#include "sql_text.h"

namespace fmp::db {
namespace {

// A broken file can hold millions of violations; a report lists this many and counts the rest.
constexpr size_t kMaxListedProblems = 1000;

using internal::quoteIdentifier;

// Fewest significant digits that read back to the same double; reals keep a decimal point
// so they cannot be mistaken for integers.
std::string formatReal(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[32];
  int precision = 1;
  for (; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, value);
    if (std::strtod(buf, nullptr) == value) break;
  }
  // The shortest round trip of 10 is "1e+01": keep every integer digit below 1e15 ("10.0").
  const double magnitude = std::fabs(value);
  if (magnitude >= 1.0 && magnitude < 1e15) {
    const int digits = static_cast<int>(std::floor(std::log10(magnitude))) + 1;
    if (digits > precision) std::snprintf(buf, sizeof buf, "%.*g", digits, value);
  }
  std::string text = buf;
  if (text.find_first_of(".e") == std::string::npos) text += ".0";
  return text;
}

std::string csvField(const std::string& value) {
  if (value.find_first_of(",\"\r\n") == std::string::npos) return value;
  std::string out = "\"";
  for (char c : value) {
    out += c;
    if (c == '"') out += '"';
  }
  return out + "\"";
}

// Table cells stay on one line.
std::string tableCell(const std::string& value) {
  std::string out;
  for (char c : value) {
    switch (c) {
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// Display width in UTF-8 code points (continuation bytes do not count).
size_t displayWidth(const std::string& text) {
  return static_cast<size_t>(std::count_if(text.begin(), text.end(), [](char c) {
    return (static_cast<unsigned char>(c) & 0xC0u) != 0x80u;
  }));
}

std::string blobText(size_t bytes) { return "<blob " + std::to_string(bytes) + " bytes>"; }

// A cell as text for Table and Csv; `null_text` differs between the two.
std::string cellText(const Statement& row, int column, const std::string& null_text) {
  switch (row.columnType(column)) {
    case ColumnType::Integer:
      return std::to_string(row.columnInt64(column));
    case ColumnType::Float:
      return formatReal(row.columnDouble(column));
    case ColumnType::Text:
      return row.columnText(column);
    case ColumnType::Blob:
      return blobText(row.columnBlob(column).size());
    case ColumnType::Null:
      return null_text;
  }
  return null_text;
}

nlohmann::ordered_json cellJson(const Statement& row, int column) {
  switch (row.columnType(column)) {
    case ColumnType::Integer:
      return row.columnInt64(column);
    case ColumnType::Float: {
      const double value = row.columnDouble(column);
      if (!std::isfinite(value)) return nullptr;  // JSON has no inf
      return value;
    }
    case ColumnType::Text:
      return row.columnText(column);
    case ColumnType::Blob:
      return nlohmann::ordered_json{{"blob_bytes", row.columnBlob(column).size()}};
    case ColumnType::Null:
      return nullptr;
  }
  return nullptr;
}

// JSON object keys must be unique: a repeated column name gets "_2", "_3", ...
std::vector<std::string> uniqueNames(const std::vector<std::string>& names) {
  std::vector<std::string> out;
  for (const std::string& name : names) {
    std::string key = name;
    for (int n = 2; std::find(out.begin(), out.end(), key) != out.end(); ++n) {
      key = name + "_" + std::to_string(n);
    }
    out.push_back(key);
  }
  return out;
}

int64_t pragmaInt(Database& db, const std::string& pragma) {
  Statement statement = db.prepare("PRAGMA " + pragma);
  if (!statement.step()) throw Error(db.path() + ": PRAGMA " + pragma + " returned no row");
  return statement.columnInt64(0);
}

}  // namespace

DbInfo describe(Database& db) {
  DbInfo info;
  info.path = db.path();
  info.schema_version = db.schemaVersion();
  {
    Statement journal = db.prepare("PRAGMA journal_mode");
    if (journal.step()) info.journal_mode = journal.columnText(0);
  }
  info.page_count = pragmaInt(db, "page_count");
  info.page_size = pragmaInt(db, "page_size");
  Statement tables = db.prepare(
      "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite\\_%' "
      "ESCAPE '\\' ORDER BY name");
  while (tables.step()) {
    TableCount count;
    count.table = tables.columnText(0);
    Statement rows = db.prepare("SELECT count(*) FROM " + quoteIdentifier(count.table));
    rows.step();
    count.rows = rows.columnInt64(0);
    info.tables.push_back(count);
  }
  return info;
}

void printInfo(const DbInfo& info, std::ostream& out) {
  out << "path: " << info.path << "\n"
      << "schema_version: " << info.schema_version << "\n"
      << "journal_mode: " << info.journal_mode << "\n"
      << "pages: " << info.page_count << " x " << info.page_size << " bytes\n"
      << "tables:\n";
  size_t width = 0;
  for (const auto& table : info.tables) width = std::max(width, table.table.size());
  for (const auto& table : info.tables) {
    out << "  " << table.table << std::string(width - table.table.size() + 2, ' ') << table.rows
        << "\n";
  }
}

QueryFormat parseQueryFormat(const std::string& name) {
  if (name == "table") return QueryFormat::Table;
  if (name == "csv") return QueryFormat::Csv;
  if (name == "json") return QueryFormat::Json;
  if (name == "markdown") return QueryFormat::Markdown;
  throw Error("--format " + name + ": expected table, csv, json or markdown");
}

int64_t runQuery(Database& db, const std::string& sql, QueryFormat format, std::ostream& out,
                 bool raw_blobs) {
  Statement statement = db.prepare(sql);
  const int columns = statement.columnCount();
  std::vector<std::string> names;
  for (int c = 0; c < columns; ++c) names.push_back(statement.columnName(c));
  int64_t rows = 0;

  // Blob columns that have their shape beside them in the result print as arrays.
  std::vector<int> shape_column(static_cast<size_t>(columns), -1);
  if (!raw_blobs) {
    for (int c = 0; c < columns; ++c) {
      const auto it =
          std::find(names.begin(), names.end(), names[static_cast<size_t>(c)] + "_shape");
      if (it != names.end())
        shape_column[static_cast<size_t>(c)] = static_cast<int>(it - names.begin());
    }
  }
  // The array in column c of the current row (row: 1-based, for messages), or null when c is
  // not such a column.
  const auto arrayCell = [&](int c, int64_t row) -> std::optional<nlohmann::json> {
    const int s = shape_column[static_cast<size_t>(c)];
    if (s < 0 || statement.columnType(c) != ColumnType::Blob ||
        statement.columnType(s) != ColumnType::Text)
      return std::nullopt;
    const std::string& name = names[static_cast<size_t>(c)];
    const bool faces = name.size() >= 5 && name.compare(name.size() - 5, 5, "faces") == 0;
    return internal::arrayJson(statement.columnBlob(c), statement.columnText(s),
                               faces ? "int32" : "",
                               "column '" + name + "', row " + std::to_string(row));
  };
  const auto text = [&](int c, int64_t row, const std::string& null_text) {
    if (const auto a = arrayCell(c, row)) return a->dump();
    return cellText(statement, c, null_text);
  };
  // The next row; an SQL error (fmp_array or fmp_at on a malformed blob, say) names the row it
  // stopped at and the result columns that call the array functions.
  const auto step = [&] {
    try {
      return statement.step();
    } catch (const Error& e) {
      std::string calls;
      for (const std::string& name : names) {
        if (name.find("fmp_array(") != std::string::npos ||
            name.find("fmp_at(") != std::string::npos)
          calls += (calls.empty() ? "" : ", ") + std::string("'") + name + "'";
      }
      throw Error(std::string(e.what()) + " (at result row " + std::to_string(rows + 1) +
                  (calls.empty() ? "" : ", column " + calls) + ")");
    }
  };

  switch (format) {
    case QueryFormat::Table: {
      // Widths need every row first.
      std::vector<std::vector<std::string>> cells;
      cells.emplace_back();
      for (const auto& name : names) cells.back().push_back(tableCell(name));
      while (step()) {
        ++rows;
        cells.emplace_back();
        for (int c = 0; c < columns; ++c) cells.back().push_back(tableCell(text(c, rows, "NULL")));
      }
      if (columns == 0) return rows;
      std::vector<size_t> widths(static_cast<size_t>(columns), 0);
      for (const auto& line : cells) {
        for (size_t c = 0; c < line.size(); ++c)
          widths[c] = std::max(widths[c], displayWidth(line[c]));
      }
      const auto printLine = [&](const std::vector<std::string>& line) {
        for (size_t c = 0; c < line.size(); ++c) {
          out << line[c];
          if (c + 1 < line.size()) out << std::string(widths[c] - displayWidth(line[c]) + 2, ' ');
        }
        out << "\n";
      };
      printLine(cells.front());
      std::vector<std::string> dashes;
      for (size_t width : widths) dashes.push_back(std::string(width, '-'));
      printLine(dashes);
      for (size_t r = 1; r < cells.size(); ++r) printLine(cells[r]);
      break;
    }
    case QueryFormat::Csv: {
      if (columns == 0) {
        while (step()) ++rows;
        return rows;
      }
      for (int c = 0; c < columns; ++c)
        out << (c > 0 ? "," : "") << csvField(names[static_cast<size_t>(c)]);
      out << "\n";
      while (step()) {
        ++rows;
        for (int c = 0; c < columns; ++c) {
          out << (c > 0 ? "," : "") << csvField(text(c, rows, ""));
        }
        out << "\n";
      }
      break;
    }
    case QueryFormat::Markdown: {
      const auto cell = [](const std::string& value) {
        std::string out;
        for (char c : tableCell(value)) out += c == '|' ? std::string("\\|") : std::string(1, c);
        return out;
      };
      if (columns == 0) {
        while (step()) ++rows;
        return rows;
      }
      out << "|";
      for (const auto& name : names) out << " " << cell(name) << " |";
      out << "\n|";
      for (int c = 0; c < columns; ++c) out << "---|";
      out << "\n";
      while (step()) {
        ++rows;
        out << "|";
        for (int c = 0; c < columns; ++c) out << " " << cell(text(c, rows, "")) << " |";
        out << "\n";
      }
      break;
    }
    case QueryFormat::Json: {
      const std::vector<std::string> keys = uniqueNames(names);
      out << "[";
      while (step()) {
        nlohmann::ordered_json object = nlohmann::ordered_json::object();
        for (int c = 0; c < columns; ++c) {
          const auto a = arrayCell(c, rows + 1);
          object[keys[static_cast<size_t>(c)]] =
              a ? nlohmann::ordered_json(*a) : cellJson(statement, c);
        }
        out << (rows == 0 ? "\n" : ",\n")
            << object.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
        ++rows;
      }
      out << (rows == 0 ? "]\n" : "\n]\n");
      break;
    }
  }
  return rows;
}

CheckReport check(Database& db) {
  CheckReport report;
  const auto add = [&](std::string problem) {
    if (report.problems.size() < kMaxListedProblems) report.problems.push_back(std::move(problem));
  };
  size_t total = 0;

  Statement integrity = db.prepare("PRAGMA integrity_check");
  while (integrity.step()) {
    const std::string message = integrity.columnText(0);
    if (message == "ok") continue;
    ++total;
    add("integrity: " + message);
  }

  struct Violation {
    std::string table;
    bool has_rowid;
    int64_t rowid;
    std::string parent;
    int64_t fk_id;
  };
  std::vector<Violation> violations;
  Statement fk_check = db.prepare("PRAGMA foreign_key_check");
  while (fk_check.step()) {
    violations.push_back({fk_check.columnText(0), !fk_check.columnIsNull(1),
                          fk_check.columnInt64(1), fk_check.columnText(2),
                          fk_check.columnInt64(3)});
  }
  for (const Violation& v : violations) {
    ++total;
    if (report.problems.size() >= kMaxListedProblems) continue;
    // Name the child columns and the value that points nowhere.
    Statement fk_list =
        db.prepare("SELECT \"from\" FROM pragma_foreign_key_list(?1) WHERE id = ?2 ORDER BY seq");
    fk_list.bind(1, v.table);
    fk_list.bind(2, v.fk_id);
    std::vector<std::string> from;
    while (fk_list.step()) from.push_back(fk_list.columnText(0));
    std::string detail;
    if (v.has_rowid && !from.empty()) {
      std::string select = "SELECT ";
      for (size_t i = 0; i < from.size(); ++i) {
        select += (i > 0 ? ", " : "") + quoteIdentifier(from[i]);
      }
      select += " FROM " + quoteIdentifier(v.table) + " WHERE rowid = ?1";
      Statement value = db.prepare(select);
      value.bind(1, v.rowid);
      if (value.step()) {
        for (size_t i = 0; i < from.size(); ++i) {
          detail +=
              (i > 0 ? ", " : "") + from[i] + " = " + cellText(value, static_cast<int>(i), "NULL");
        }
      }
    }
    std::string line = "foreign key: " + v.table;
    line += v.has_rowid ? " rowid " + std::to_string(v.rowid) : std::string(" (without rowid)");
    line += ": " + (detail.empty() ? std::string("a reference") : detail) + " has no row in " +
            v.parent;
    add(line);
  }
  if (total > report.problems.size()) {
    report.problems.push_back("... and " + std::to_string(total - report.problems.size()) +
                              " more");
  }
  report.ok = total == 0;
  return report;
}

}  // namespace fmp::db
