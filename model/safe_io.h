#pragma once
/// Reading input files and writing output files safely.
///
/// ReadInputFile opens only regular files (following symbolic links): a FIFO, a character or
/// block device, a socket or a directory is refused with a message that says which it is, so
/// a FIFO never blocks and /dev/zero is never read until memory runs out. It reads at most
/// `max_bytes` (default limits::kMaxFileBytes) and refuses a longer file.
///
/// WriteFileAtomic writes to a temporary file in the target's directory, checks every write,
/// flushes it to disk and renames it over the target: a failed write (disk full, /dev/full,
/// no permission) throws and never leaves a truncated result behind. Special targets that
/// cannot be renamed over (/dev/stdout, /dev/null, /dev/full, a FIFO) are written directly,
/// every write checked.
#include "model/input_limits.h"

#include <cstddef>
#include <string>

namespace motif {

/// Contents of the file at `path`. `what` names the file's role in messages ("scene file",
/// "URDF file", ...): "cannot open scene file 'x.json': it is a directory, expected a regular
/// file". Throws InputError.
std::string ReadInputFile(const std::string& path, const std::string& what,
                          std::size_t max_bytes = limits::kMaxFileBytes);

/// Writes `contents` to `path` atomically (see above). `what` names the file in messages
/// ("--output", "primitive file"). Throws InputError if anything fails.
void WriteFileAtomic(const std::string& path, const std::string& contents, const std::string& what);

}  // namespace motif
