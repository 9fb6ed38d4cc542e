// The YAML that headtrack reads, checked before OpenCV's parser sees it.
//
// OpenCV 4.6's YAML parser never returns from some malformed files (tests/fuzz found five kinds: an
// indented first field and a later line less so, document markers after the fields, a list at the top
// followed by end markers, ...). Refusing each pattern once found did not end the findings, so the
// reader now accepts only a stated subset of YAML, checked line by line here, and OpenCV parses only
// text in it. The subset is what OpenCV's FileStorage writes and what headtrack's files use:
//   - UTF-8 text; spaces indent (a tab only inside a comment); lines end in "\n" or "\r\n";
//   - an optional "%YAML:1.0" (or "%YAML 1.x") first line, an optional "---" before the first field, an
//     optional "..." after the last; comments ("# ...") on their own line or after a value;
//   - at the top a map: `key: value`, `key:` opening a nested map or list indented deeper than the key
//     (OpenCV reads no list lined up under its key, and no empty value), `key: !!opencv-matrix` opening
//     a matrix's fields;
//   - list items `- value`, `- key: value` (the item's map continues lined up under its first key) and
//     `-` opening a nested block;
//   - values: plain scalars (no leading indicator character, no ':' or brackets inside; " #" starts a
//     comment), "double" or 'single' quoted text on one line (no tab; escapes \" \\ \n \t \r \'),
//     and flow lists `[a, b]` and maps `{k: v}` that may nest (at most 32 deep) and run over several
//     lines, each indented deeper than its key.
// Keys are [A-Za-z_][A-Za-z0-9_-]*.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace headtrack::io {

// Empty when `text` is in the subset; otherwise "line N: what is wrong".
std::optional<std::string> yaml_subset_error(std::string_view text);

}  // namespace headtrack::io
