// Complete-or-absent output files: every tool writes through a temporary file in
// the target's directory and renames it over the target, so that a failure never
// leaves a partial or corrupt file behind.
#pragma once

#include <string>
#include <string_view>

namespace bsdf {

// Writes `text` to `path` that way; the file gets mode 0666 less the umask.
// Throws InputError naming the path when it cannot be written.
void write_file_atomic(const std::string& path, std::string_view text);

}  // namespace bsdf
