#pragma once
/// @file
/// Writing output files without ever destroying data (docs/errors.md, "Data safety"). Every
/// writer of pamctl goes through write_output(): the tool's commands, the model, plant and
/// rig-log writers, and the Python `write()` / `save()` calls. The rules, by what the path
/// names when the write happens:
///
/// | the output path is                   | what write_output() does                           |
/// |--------------------------------------|----------------------------------------------------|
/// | `-`                                  | writes to standard output                          |
/// | nothing yet                          | creates the file atomically (temporary + rename)   |
/// | a regular file                       | replaces it atomically, keeping its permissions    |
/// | a symlink                            | follows it, replaces its final target atomically; the
/// link stays a link | | a character device, FIFO or socket   | writes into it in place; it is
/// never replaced      | | a folder, block device, dangling or looping symlink, a regular file with
/// other hard links | refuses (IoError), touching nothing |
///
/// A command checks its outputs first, with check_outputs(): before it reads a file or runs an
/// epoch, an output that is one of its inputs (the same file by path, symlink or hard link) or
/// whose folder is missing or unwritable is refused.
///
/// None of these calls is real-time safe: they allocate, do file I/O and throw.

#include <string>
#include <vector>

namespace pamctl {

/// How write_output() treats an output path.
enum class OutputKind {
  kNewFile,      ///< nothing there yet: created atomically
  kRegularFile,  ///< an existing regular file (or a symlink's target): replaced atomically
  kStream,       ///< `-`, a character device, a FIFO or a socket: written in place
};

/// An output path as resolved by resolve_output().
struct OutputTarget {
  std::string path;      ///< the path as given
  std::string resolved;  ///< the file written: the final target of a symlink, else `path`
  OutputKind kind = OutputKind::kNewFile;
  bool via_symlink = false;  ///< `path` is a symlink (kept as it is)
};

/// Resolves an output path the way write_output() will write it, and checks that it can be
/// written, without touching the disk. Throws IoError naming the path, what it is and what to
/// do for: an empty path; a folder; a block device; a dangling symlink or a symlink loop; a
/// regular file with other hard links (replacing it would leave the other names on the old
/// content); a read-only file; a missing folder, or one that is not a folder or is not
/// writable (a replaced or new file needs room for a temporary file beside it).
OutputTarget resolve_output(const std::string& path);

/// An option of a command and the path given to it, for messages: {"--data", "runs.csv"}.
struct NamedPath {
  std::string option;
  std::string path;
};

/// Checks the outputs of one command before it does any work: each one resolves
/// (resolve_output()); none is the same file as one of `inputs` (same resolved path, or same
/// device and inode: through a symlink or a hard link) or as another output. Inputs that do not
/// exist are ignored here (their reader names them), and so are empty input paths (an option
/// not given); an empty output path is refused (list only the outputs that were given). Throws
/// IoError, e.g. "--out 'runs.csv' is the same file as the input
/// --data 'runs.csv': pamctl never writes over its inputs; choose another --out".
void check_outputs(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs);

/// Writes `contents` to `path` by the rules above. A file is written to a temporary file beside
/// it, flushed to disk (fsync) and renamed over it: an existing file keeps its permission bits
/// (and owner, where the process may set it), and on any failure (full disk, file size limit)
/// the existing file is untouched and no temporary file is left. A stream is written in place
/// (a failure there, e.g. a full device, is an IoError; what was written stays written).
/// SIGINT, SIGTERM, SIGHUP and SIGQUIT are held back on the calling thread until the write is
/// done (or failed), so stopping the program never leaves a partial or temporary file. Throws
/// IoError naming the path and the system's reason.
void write_output(const std::string& path, const std::string& contents);

/// The former name of write_output(), kept for existing callers (same behaviour).
void write_file_atomically(const std::string& path, const std::string& contents);

/// True when `path` holds a result that an interrupted run must not replace: an existing
/// regular file, directly or through a symlink. False for a new path and for streams.
bool holds_result(const std::string& path);

/// Where an interrupted run writes its result when the output already holds one
/// (holds_result()): beside it, with `.interrupted` before the extension:
/// "out/model.json" -> "out/model.interrupted.json", "log" -> "log.interrupted". A symlink's
/// target is not followed: the file goes beside the path the user gave.
std::string interrupted_path(const std::string& path);

/// Where a log that grows during a run is written until the run ends (then renamed into place
/// with finish_growing_output()): "control.csv" -> "control.partial.csv". A run killed without
/// a chance to finish (SIGKILL, power loss) leaves the earlier log untouched and this file
/// beside it.
std::string partial_path(const std::string& path);

/// Moves a finished growing output from `partial` to `path` (atomically, following a symlink
/// at `path` as write_output() does). Throws IoError naming both paths on failure.
void finish_growing_output(const std::string& partial, const std::string& path);

}  // namespace pamctl
