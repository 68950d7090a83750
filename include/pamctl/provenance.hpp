#pragma once
/// @file
/// Where an output came from: the pamctl version, the command line and the input files that
/// made a model file, a plant file or a rig log (docs/model-format.md, docs/plant-format.md,
/// docs/rig-log.md). The `pamctl` tool fills it for every file it writes; a library user who
/// sets none gets files without it.
///
/// None of these calls is real-time safe.

#include <string>
#include <utility>
#include <vector>

#include <pamctl/fields.hpp>

namespace pamctl {

/// One input file of the command that made an output.
struct ProvenanceInput {
  std::string path;  ///< as given on the command line
  /// What the command read it as: "data" (a rig log), "model", "init" (the model
  /// `train --init` starts from), "plant", "regulator", "reference"; empty if unknown.
  std::string role;
  long long bytes = -1;  ///< its size when it was read [bytes]; -1: unknown
  long long rows = -1;   ///< data rows (rig logs); -1: unknown or not a table

  /// The fields (for the Python bindings; the JSON is provenance.cpp's).
  [[nodiscard]] static auto fields() {
    using S = ProvenanceInput;
    return field_list<S>(
        "ProvenanceInput", RangeNotation::kInequality,
        field("path", &S::path, "", "as given on the command line"),
        field("role", &S::role, "", "what the command read it as (data, model, plant, ...)"),
        field("bytes", &S::bytes, "bytes", "its size when read (-1: unknown)").any_value(),
        field("rows", &S::rows, "", "data rows (-1: unknown or not a table)").any_value());
  }
};

/// The provenance of an output file. Every field is optional: empty strings, no inputs.
struct Provenance {
  std::string pamctl_version;  ///< e.g. "0.1.0"
  /// The command line, each word quoted as a POSIX shell reads it back (quote_command_line);
  /// empty when the file was not written by the `pamctl` tool.
  std::string command;
  std::vector<ProvenanceInput> inputs;  ///< in the order the command read them
  std::string created_utc;              ///< ISO 8601 UTC, "2026-12-21T10:50:00Z"

  /// True when no field is set (then writers leave the provenance out).
  bool empty() const noexcept;

  /// The fields (for the Python bindings; the JSON is provenance.cpp's).
  [[nodiscard]] static auto fields() {
    using S = Provenance;
    return field_list<S>(
        "Provenance", RangeNotation::kInequality,
        field("pamctl_version", &S::pamctl_version, "", "the pamctl version that wrote it"),
        field("command", &S::command, "", "the command line, shell-quoted"),
        field("inputs", &S::inputs, "", "the input files, in the order read"),
        field("created_utc", &S::created_utc, "", "when, ISO 8601 UTC"));
  }
};

/// Longest command line recorded [bytes]; a longer one is cut and ends with "..." (a rig-log
/// line may be 1 MiB at most; docs/rig-log.md).
inline constexpr std::size_t kMaxCommandBytes = 65536;

/// One word quoted so that a POSIX shell (and bash) reads it back unchanged: bare when it has
/// only letters, digits and `_@%+=:,./-`; in single quotes when it is printable UTF-8
/// (`'` written as `'\''`); as ANSI-C `$'...'` with `\n`, `\t`, `\xHH` escapes when it holds
/// a control character or invalid UTF-8. The result has no control characters, no line breaks
/// and no leading or trailing blanks, so it fits a rig-log metadata value and a JSON string.
std::string quote_shell_word(const std::string& word);

/// The words joined by single blanks, each through quote_shell_word(), cut after
/// kMaxCommandBytes ("..." then ends it).
std::string quote_command_line(const std::vector<std::string>& words);

/// Splits text written by quote_command_line() back into its words (bare words, '...' and
/// $'...' quoting, backslash escapes). The inverse of quote_command_line() for uncut lines.
std::vector<std::string> split_shell_words(const std::string& text);

/// The current time, UTC, as ISO 8601 to the second: "2026-12-21T10:50:00Z".
std::string utc_now_iso8601();

/// An input record for `path` with its current size (-1 when it cannot be stat'ed, e.g. a
/// pipe) and `rows` (-1: not a table).
ProvenanceInput describe_input(const std::string& path, const std::string& role,
                               long long rows = -1);

/// Rig-log metadata keys of the provenance (docs/rig-log.md): `pamctl_version`, `command`,
/// one `input` line per input file and `created_utc`.
namespace meta_key {
inline constexpr const char* kVersion = "pamctl_version";
inline constexpr const char* kCommand = "command";
inline constexpr const char* kInput = "input";
inline constexpr const char* kCreated = "created_utc";
}  // namespace meta_key

/// Puts `p` into rig-log metadata: removes every provenance key already there (those a command
/// inherits from the rig log it read: that file keeps its own) and appends `pamctl_version`,
/// `command`, one `input` per input (`<path quoted as a shell word> role=<r> bytes=<n>
/// rows=<n>`, unknown parts left out) and `created_utc`, each only when set.
void set_provenance_metadata(std::vector<std::pair<std::string, std::string>>& metadata,
                             const Provenance& p);

/// Reads the provenance keys of rig-log metadata back (absent keys give empty fields; an
/// `input` value that does not parse keeps its whole text as the path).
Provenance provenance_from_metadata(
    const std::vector<std::pair<std::string, std::string>>& metadata);

/// The provenance as a JSON object (text): {"pamctl_version", "command", "inputs": [{"path",
/// "role", "bytes", "rows"}], "created_utc"}, unset fields left out. A path that is not
/// printable UTF-8 is stored quoted by quote_shell_word().
std::string provenance_to_json(const Provenance& p);

/// Parses the JSON object text of a file's `provenance` field. Throws ModelError(file,
/// "provenance.<field>", ...) naming the malformed field: not an object, a string field that
/// is not a string, `inputs` not an array of objects, an input without a string `path`, a
/// `bytes` or `rows` that is not an integer >= 0. Unknown fields are ignored.
Provenance provenance_from_json(const std::string& json_text, const std::string& file);

}  // namespace pamctl
