"""Writing output files by pamctl's data-safety rules (docs/errors.md, "Data safety").

``check_outputs(outputs, inputs)`` is what a program calls before it does any work (as every
pamctl command does), and ``write_output(path, data)`` is what every pure-Python writer of the package uses (figures,
the report, converted model files). With the compiled core it is the core's
``pamctl::write_output()``, the routine of every C++ writer and of the tool; without it (a
machine that only plots CSV files) ``_write_output_py`` applies the same rules:

- ``-``: standard output;
- a new path or a regular file: written to a temporary file beside it, flushed and renamed
  into place (an existing file keeps its permission bits);
- a symlink: followed, its final target replaced, the link kept;
- a character device, FIFO or socket: written in place, never replaced;
- a folder, block device, dangling symlink or symlink loop, a file with other hard links, a
  missing or unwritable folder: refused with an ``OSError`` naming the path and what to do.
"""
import os
import socket
import stat
import sys
import tempfile

try:
    from ._pamctl import check_outputs as _core_check_outputs
    from ._pamctl import write_output as _core_write_output
except ImportError:  # the compiled core is not built: the same rules in Python
    _core_check_outputs = None
    _core_write_output = None


def _refuse(path, what):
    raise OSError("cannot write '%s': %s" % (path, what))


def _check_folder(path, target):
    folder = os.path.dirname(target) or "."
    if not os.path.exists(folder):
        _refuse(path, "the folder '%s' does not exist (create it first)" % folder)
    if not os.path.isdir(folder):
        _refuse(path, "'%s' is not a folder" % folder)
    if not os.access(folder, os.W_OK | os.X_OK):
        _refuse(path, "the folder '%s' is not writable" % folder)


def _resolve(path):
    """(target, kind) with kind 'stream' or 'file'; raises OSError for what is refused."""
    if path == "":
        raise OSError("cannot write '': the path is empty")
    if path == "-":
        return path, "stream"
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        _check_folder(path, path)
        return path, "file"
    target = path
    if stat.S_ISLNK(st.st_mode):
        try:
            target = os.path.realpath(path, strict=True)
        except OSError as e:
            if "loop" in str(e).lower() or getattr(e, "errno", None) == 40:
                _refuse(path, "it is a symlink loop")
            _refuse(path, "it is a symlink to '%s', which does not exist (pamctl does not write "
                    "through a dangling symlink: create the target first, or write elsewhere)"
                    % os.readlink(path))
        st = os.stat(target)
    if stat.S_ISDIR(st.st_mode):
        _refuse(path, "it is a folder; name a file inside it")
    if stat.S_ISBLK(st.st_mode):
        _refuse(path, "it is a block device; pamctl writes files, not disks")
    if stat.S_ISCHR(st.st_mode) or stat.S_ISFIFO(st.st_mode) or stat.S_ISSOCK(st.st_mode):
        return target, "stream"
    if not stat.S_ISREG(st.st_mode):
        _refuse(path, "it is not a regular file")
    if st.st_nlink > 1:
        _refuse(path, "the file has %d hard links; replacing it would leave the other names on "
                "the old content (write to a new name, or remove the other links first)"
                % st.st_nlink)
    if not os.access(target, os.W_OK):
        _refuse(path, "the file is read-only (make it writable, or write elsewhere)")
    _check_folder(path, target)
    return target, "file"


def _write_output_py(path, data):
    """The data-safety rules in Python, for a machine without the compiled core."""
    if isinstance(data, str):
        data = data.encode("utf-8")
    target, kind = _resolve(os.fspath(path))
    if kind == "stream":
        if target == "-":
            sys.stdout.flush()
            sys.stdout.buffer.write(data)
            sys.stdout.buffer.flush()
        elif stat.S_ISSOCK(os.stat(target).st_mode):
            with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
                s.connect(target)
                s.sendall(data)
        else:
            with open(target, "wb", buffering=0) as f:
                f.write(data)
        return
    folder = os.path.dirname(os.path.abspath(target))
    mode = os.stat(target).st_mode & 0o7777 if os.path.exists(target) else None
    fd, tmp = tempfile.mkstemp(prefix=os.path.basename(target) + ".tmp.", dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, mode if mode is not None else 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_output(path, data):
    """Writes `data` (bytes or str) to `path` by the data-safety rules; OSError (or the core's
    IoError, a subclass of pamctl.Error) naming the path when it cannot."""
    path = os.fspath(path)
    if _core_write_output is None:
        _write_output_py(path, data)
        return
    if isinstance(data, str):
        data = data.encode("utf-8")
    _core_write_output(path, data)


def _identity(path):
    try:
        st = os.stat(path)
        return ("inode", st.st_dev, st.st_ino)
    except OSError:
        return ("path", os.path.realpath(path))


def _check_outputs_py(outputs, inputs):
    seen = []
    for option, path in outputs:
        if not path:
            raise OSError("%s: the path is empty; expected a file name" % option)
        try:
            _resolve(path)
        except OSError as e:
            raise OSError("%s: %s" % (option, e)) from None
        oid = None if path == "-" else _identity(path)
        for in_option, in_path in inputs:
            if not in_path or in_path == "-" or not os.path.exists(in_path):
                continue
            if oid == _identity(in_path):
                raise OSError("%s '%s' is the same file as the input %s '%s': pamctl never "
                              "writes over its inputs; choose another %s"
                              % (option, path, in_option, in_path, option))
        for other_option, other_path, other_id in seen:
            if (path == "-" and other_path == "-") or (oid is not None and oid == other_id):
                raise OSError("%s '%s' is the same as %s '%s': each output needs its own file"
                              % (option, path, other_option, other_path))
        seen.append((option, path, oid))


def check_outputs(outputs, inputs):
    """Checks outputs before any work: lists of (option, path). Raises OSError (the core's
    IoError is one) when an output cannot be written safely (an empty path too: list only the
    outputs given), is one of the inputs (same file by path, symlink or hard link) or repeats
    another output. Empty or None input paths are skipped (options not given)."""
    outputs = [(o, os.fspath(p) if p is not None else "") for o, p in outputs]
    inputs = [(o, os.fspath(p) if p is not None else "") for o, p in inputs]
    if _core_check_outputs is None:
        _check_outputs_py(outputs, inputs)
    else:
        _core_check_outputs(outputs, inputs)
