#pragma once
/// @file
/// Suggestions for mistyped names (columns, options, references, model kinds): the one
/// "did you mean ...?" of pamctl's messages, and the hint for a CSV line in another locale.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace pamctl {

/// The edit distance between `a` and `b`: Levenshtein's (insertions, deletions and
/// substitutions of one byte cost 1 each) with a swap of two neighbours also costing 1
/// (optimal string alignment). Case-sensitive.
std::size_t edit_distance(std::string_view a, std::string_view b);

/// The name in `candidates` nearest to `name` by edit_distance (compared case-insensitively),
/// when it is close enough to be a likely typo: at most a third of the longer name's length
/// (at least 1, at most 3 edits), or `name` (3 characters or more) is a prefix of it at most
/// about twice as long. Empty when none is, when
/// `candidates` is empty or when `name` itself is one of them. Ties go to the earlier candidate.
std::string nearest_name(std::string_view name, const std::vector<std::string>& candidates);

/// " (did you mean 'X'?)" for the nearest_name() of `name`, or "" when there is none.
/// `quote` is put around the suggestion (e.g. "'" for names, "" for options like --lr).
std::string did_you_mean(std::string_view name, const std::vector<std::string>& candidates,
                         std::string_view quote = "'");

/// "a, b or c": the names joined for a message.
std::string join_names(const std::vector<std::string>& names, std::string_view last_sep = " or ");

/// " (the file looks ';'-separated: rig logs are comma-separated with '.' decimals)" when
/// `line` holds a ';' ("tab-separated" for a tab): a spreadsheet's export in a locale with
/// decimal commas. "" otherwise.
std::string csv_separator_hint(std::string_view line);

}  // namespace pamctl
