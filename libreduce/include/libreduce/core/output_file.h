// The one output policy of every tool (issue 26): what a path names decides how
// a file is written to it.
//  * Nothing yet, or a regular file: complete or absent. The text goes to a
//    temporary file in the same directory, which is renamed over the target, so
//    a failure or a kill never leaves a partial or corrupt file behind. A new
//    file gets mode 0666 less the umask; a replaced one keeps its mode.
//  * A symbolic link is followed (to its final target, dangling or not): that
//    file is written atomically in its own directory, and the link stays.
//  * A character or block device, a FIFO or a socket, and this process's own
//    descriptors (/dev/stdout, /dev/stderr, /dev/fd/N, /proc/self/fd/N, as bash's
//    `>(...)` passes them), are streams: written directly, in order, never
//    renamed over. /dev/stdout is this process's standard output, at its current
//    offset. A stream cannot be made atomic: a failure part-way (a reader that
//    went away, a full disk) is reported, and what was written stays written.
//  * A directory, a directory part that does not exist or is not a directory,
//    and a chain of more than 40 links are refused.
// Errors are InputError naming the path as given.
#pragma once

#include <string>
#include <string_view>

namespace bsdf {

// Writes `text` to `path` by the policy above.
void write_output_file(const std::string& path, std::string_view text);

// Checks, before any work is done, that `path` can be written by the policy
// above: it resolves the path as write_output_file will (without opening a
// stream, which could block on a FIFO) and for a regular target checks that
// its directory is writable. Throws the InputError write_output_file would.
void check_output_path(const std::string& path);

}  // namespace bsdf
