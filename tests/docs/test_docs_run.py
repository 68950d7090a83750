"""Every code example in README.md and docs/*.md runs as written (issue 17).

A fence's language says what happens to it:

- ``cpp``: compiled against the built library (one CMake project of all C++ examples, against
  the build tree's exported ``pamctl::pamctl``); a block with ``int main(`` is also run, at its
  place in the doc. A block without ``main`` must be a complete translation unit.
- ``python``: run by the interpreter the bindings were built for, with the built module on
  ``PYTHONPATH``, one fresh process per block (so each example carries its own imports).
- ``sh``, ``bash``: run by ``bash -euo pipefail`` with the built ``pamctl`` first on ``PATH``.
  Background jobs (``&``) must be waited for by the block; whatever is left when the block ends
  or times out is killed with its process group.
- ``console``: the lines after ``$ `` (with ``\\`` continuations) run as ``sh``; the other
  lines are the output shown and are not checked.
- ``text`` (usage synopses, output, equations), ``json``, ``csv``, ``cmake``: not run.

Any other language, a fence without one, or an indented (4-space) code block fails: every
example says what it is. The blocks of one doc run top to bottom in one scratch folder, so an
example may use the files an earlier one of the same doc made. The scratch folder also holds
symbolic links to the repository's top-level folders (``bindings``, ``tests``, ...), so
commands run from the repository root (``bindings/python/pamctl/convert.py ...``) run as
written.

The README's first block, its two setup commands (install packages, build, run the demo or
the suite), is the one exception, by position: it stays as it is, a fence without a language,
and is never run (test_readme_opens_with_the_two_setup_commands_which_are_not_run checks it).

HTML comments on the lines just before a fence (not shown by a Markdown viewer) change that:

- ``<!-- docs-run: skip REASON -->``: not run (measurements that take tens of minutes, builds
  of another preset, real-time runs); the reason is required and printed.
- ``<!-- docs-run: needs MODULE -->``: skipped when the Python module MODULE cannot be imported
  (an optional tool such as python3-torch that pamctl does not depend on).
- ``<!-- docs-run: replace "OLD" "NEW" REASON -->`` (one or more lines): run with OLD replaced
  by NEW, for a measurement recipe whose figures need a long run (``--epochs 150`` run as
  ``--epochs 2``): the commands, options and files are checked, the doc keeps the recipe.

Environment (set by tests/docs/CMakeLists.txt): PAMCTL_SOURCE_DIR, PAMCTL_TOOL,
PAMCTL_DOCS_PACKAGE_DIR (folder of the build tree's pamctlConfig.cmake), PAMCTL_CMAKE,
PAMCTL_CXX, PAMCTL_CMAKE_GENERATOR, PAMCTL_HAVE_FASTDDS (0/1), PYTHONPATH. Set
PAMCTL_DOCS_KEEP_GOING=1 to run a doc's later blocks after a failure (all failures reported).
"""
import glob
import os
import re
import signal
import subprocess
import sys
import time

import pytest

SOURCE_DIR = os.environ.get("PAMCTL_SOURCE_DIR",
                            os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
RUN = {"cpp", "python", "sh", "bash", "console"}
NOT_RUN = {"text", "json", "csv", "cmake"}
BLOCK_TIMEOUT_S = 300
SETUP_LINES = ["bash scripts/install-deps.sh && bash scripts/demo.sh",
               "bash scripts/install-deps.sh && bash scripts/test.sh"]


def doc_paths():
    docs = [os.path.join(SOURCE_DIR, "README.md")]
    docs += sorted(glob.glob(os.path.join(SOURCE_DIR, "docs", "*.md")))
    return docs


def rel(path):
    return os.path.relpath(path, SOURCE_DIR)


class Block:
    def __init__(self, doc, line, lang, code, skip, replaces, needs):
        self.doc, self.line, self.lang, self.code = doc, line, lang, code
        self.skip, self.replaces, self.needs = skip, replaces, needs

    @property
    def where(self):
        return "%s:%d (```%s)" % (rel(self.doc), self.line, self.lang)

    @property
    def ident(self):
        return re.sub(r"[^A-Za-z0-9]", "_", "%s_%d" % (rel(self.doc), self.line))

    def runnable_code(self):
        code = self.code
        for old, new in self.replaces:
            if old not in code:
                raise AssertionError("%s: docs-run replace: %r is not in the block" %
                                     (self.where, old))
            code = code.replace(old, new)
        return code


MARK = re.compile(r"^<!--\s*docs-run:\s*(skip|replace|needs)\b(.*?)-->\s*$")
REPLACE = re.compile(r'^\s*"((?:[^"\\]|\\.)*)"\s+"((?:[^"\\]|\\.)*)"\s+\S')


def parse(doc):
    """The fenced blocks of a doc and the problems found (unfenced indented code, bad marks)."""
    lines = open(doc, encoding="utf-8").read().split("\n")
    blocks, problems = [], []
    i = 0
    prev_blank = True
    while i < len(lines):
        line = lines[i]
        if line.startswith("```"):
            lang = line[3:].strip()
            start = i
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            if j == len(lines):
                problems.append("%s:%d: fence not closed" % (rel(doc), start + 1))
                break
            skip, replaces, needs = None, [], []
            k = start - 1
            while k >= 0 and MARK.match(lines[k]):
                kind, arg = MARK.match(lines[k]).groups()
                if kind == "skip":
                    if not arg.strip():
                        problems.append("%s:%d: docs-run skip needs a reason" % (rel(doc), k + 1))
                    skip = arg.strip()
                elif kind == "needs":
                    needs += arg.split()
                else:
                    m = REPLACE.match(arg)
                    if not m:
                        problems.append('%s:%d: expected docs-run replace "OLD" "NEW" REASON' %
                                        (rel(doc), k + 1))
                    else:
                        replaces.insert(0, (m.group(1).replace('\\"', '"'),
                                            m.group(2).replace('\\"', '"')))
                k -= 1
            blocks.append(Block(doc, start + 1, lang, "\n".join(lines[start + 1:j]) + "\n", skip,
                                replaces, needs))
            i = j + 1
            prev_blank = False
            continue
        # An indented code block: 4 spaces after a blank line, not continuing a list item.
        if line.startswith("    ") and line.strip() and prev_blank:
            k = i - 1
            while k >= 0 and not lines[k].strip():
                k -= 1
            in_list = k >= 0 and re.match(r"^(\s*([-*+]|\d+\.)\s|\s{2,}\S)", lines[k])
            if not in_list:
                problems.append("%s:%d: indented code block: fence it with a language "
                                "(```sh, ```text, ...)" % (rel(doc), i + 1))
        prev_blank = not line.strip()
        i += 1
    return blocks, problems


def doc_blocks(doc):
    """The blocks of a doc, the README's setup commands marked as not run."""
    blocks = parse(doc)[0]
    if rel(doc) == "README.md" and blocks and blocks[0].code.strip().split("\n") == SETUP_LINES:
        blocks[0].lang = "sh"
        blocks[0].skip = "the setup itself: installs packages and builds (by position)"
    return blocks


def all_blocks():
    return [b for d in doc_paths() for b in doc_blocks(d)]


# ---------------------------------------------------------------- checks of the docs' text


def test_every_fence_says_whether_it_runs():
    problems = []
    for doc in doc_paths():
        problems += parse(doc)[1]
        for b in doc_blocks(doc):
            if not b.lang:
                problems.append("%s: fence without a language (```text for output)" % b.where)
            elif b.lang not in RUN | NOT_RUN:
                problems.append("%s: unknown fence language; runnable: %s, not run: %s" %
                                (b.where, sorted(RUN), sorted(NOT_RUN)))
            if (b.skip is not None or b.replaces or b.needs) and b.lang not in RUN:
                problems.append("%s: a docs-run mark on a block that is not run" % b.where)
    assert not problems, "\n".join(problems)


def test_readme_opens_with_the_two_setup_commands_which_are_not_run():
    text = open(os.path.join(SOURCE_DIR, "README.md"), encoding="utf-8").read()
    first = parse(os.path.join(SOURCE_DIR, "README.md"))[0][0]
    assert first.code.strip().split("\n") == SETUP_LINES
    assert text.startswith("# pamctl\n\n```\n" + "\n".join(SETUP_LINES) + "\n```\n")
    assert doc_blocks(os.path.join(SOURCE_DIR, "README.md"))[0].skip


def test_the_cli_reference_is_what_the_tool_prints(tmp_path):
    """docs/cli.md is generated from --help: a changed option needs the script run again."""
    out = str(tmp_path / "cli.md")
    subprocess.run(["bash", os.path.join(SOURCE_DIR, "scripts", "gen-cli-doc.sh"),
                    os.environ["PAMCTL_TOOL"], out], check=True, stdout=subprocess.DEVNULL)
    want = open(out, encoding="utf-8").read()
    have = open(os.path.join(SOURCE_DIR, "docs", "cli.md"), encoding="utf-8").read()
    assert have == want, "docs/cli.md is out of date: run scripts/gen-cli-doc.sh " \
        "build/default/bin/pamctl"
    for words in ("node rig", "node control"):
        section = want.split("## pamctl %s\n" % words)[1].split("\n## ")[0]
        assert "--domain" in section, words


# ---------------------------------------------------------------- running


def tool_env(bin_dir):
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([os.path.dirname(os.environ["PAMCTL_TOOL"]), bin_dir,
                                   env.get("PATH", "")])
    env["MPLBACKEND"] = "Agg"
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


@pytest.fixture(scope="session")
def bin_dir(tmp_path_factory):
    """`python3` on PATH is the interpreter the bindings were built for (not a pyenv one)."""
    d = tmp_path_factory.mktemp("bin")
    os.symlink(sys.executable, str(d / "python3"))
    return str(d)


@pytest.fixture(scope="session")
def cpp_programs(tmp_path_factory):
    """Builds every C++ example: {Block.ident: (executable or None, error text)}."""
    blocks = [b for b in all_blocks() if b.lang == "cpp" and b.skip is None]
    d = tmp_path_factory.mktemp("cpp")
    lines = ["cmake_minimum_required(VERSION 3.16)", "project(doc_examples LANGUAGES CXX)",
             "set(CMAKE_CXX_STANDARD 17)", "set(CMAKE_CXX_STANDARD_REQUIRED ON)",
             "find_package(pamctl REQUIRED)"]
    for b in blocks:
        with open(str(d / (b.ident + ".cpp")), "w", encoding="utf-8") as f:
            f.write('#line %d "%s"\n' % (b.line + 1, rel(b.doc)) + b.runnable_code())
        kind = "add_executable(%s" if "int main(" in b.code else "add_library(%s OBJECT"
        lines.append(kind % b.ident + " %s.cpp)" % b.ident)
        lines.append("target_link_libraries(%s PRIVATE pamctl::pamctl)" % b.ident)
    (d / "CMakeLists.txt").write_text("\n".join(lines) + "\n")
    cmake = os.environ.get("PAMCTL_CMAKE", "cmake")
    build = str(d / "build")
    cfg = [cmake, "-S", str(d), "-B", build, "-Dpamctl_DIR=" + os.environ["PAMCTL_DOCS_PACKAGE_DIR"]]
    if os.environ.get("PAMCTL_CXX"):
        cfg.append("-DCMAKE_CXX_COMPILER=" + os.environ["PAMCTL_CXX"])
    if os.environ.get("PAMCTL_CMAKE_GENERATOR"):
        cfg += ["-G", os.environ["PAMCTL_CMAKE_GENERATOR"]]
    r = subprocess.run(cfg, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        return {b.ident: (None, "configuring the C++ examples failed:\n" + r.stdout) for b in blocks}
    keep_going = ["-k", "0"] if "Ninja" in os.environ.get("PAMCTL_CMAKE_GENERATOR", "") else ["-k"]
    subprocess.run([cmake, "--build", build, "-j", "2", "--"] + keep_going,
                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    result = {}
    for b in blocks:
        # Built (or already up to date) when this succeeds; its output is this target's errors.
        r = subprocess.run([cmake, "--build", build, "--target", b.ident], stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True)
        exe = os.path.join(build, b.ident) if "int main(" in b.code else None
        result[b.ident] = (exe, None if r.returncode == 0 else r.stdout)
    return result


def console_commands(code):
    out, cont = [], False
    for line in code.split("\n"):
        if line.startswith("$ ") or cont:
            cmd = line[2:] if line.startswith("$ ") and not cont else line
            out.append(cmd)
            cont = cmd.rstrip().endswith("\\")
    return "\n".join(out) + "\n"


def run_process(argv, cwd, env, what, stdin=None):
    """Runs argv in its own process group; kills the group (background jobs) when it ends."""
    p = subprocess.Popen(argv, cwd=cwd, env=env, stdin=subprocess.PIPE if stdin else None,
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         start_new_session=True)
    try:
        out, _ = p.communicate(stdin, timeout=BLOCK_TIMEOUT_S)
        timed_out = False
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, _ = p.communicate()
        timed_out = True
    try:
        os.killpg(p.pid, signal.SIGKILL)  # what the block left running in the background
    except ProcessLookupError:
        pass
    if timed_out:
        return "%s: did not finish within %d s; output:\n%s" % (what, BLOCK_TIMEOUT_S, out[-4000:])
    if p.returncode != 0:
        return "%s: exit status %d; output:\n%s" % (what, p.returncode, out[-4000:])
    return None


def run_block(b, scratch, env, cpp_programs, script_dir):
    """Runs one block in `scratch`; returns None, an error text, or 'skip: why'."""
    if b.lang == "cpp":
        exe, error = cpp_programs[b.ident]
        if error:
            return "%s: does not compile:\n%s" % (b.where, error[-4000:])
        return run_process([exe], scratch, env, b.where) if exe else None
    for module in b.needs:
        if subprocess.run([sys.executable, "-c", "import " + module], stdout=subprocess.DEVNULL,
                          stderr=subprocess.DEVNULL).returncode != 0:
            return "skip: needs the Python module %s" % module
    code = b.runnable_code()
    if b.lang == "console":
        code = console_commands(code)
    if b.lang != "python" and re.search(r"\bpamctl node\b", code) and \
            os.environ.get("PAMCTL_HAVE_FASTDDS") != "1":
        return "skip: pamctl is built without Fast DDS"
    script = os.path.join(script_dir, b.ident + (".py" if b.lang == "python" else ".sh"))
    with open(script, "w", encoding="utf-8") as f:
        f.write(code)
    if b.lang == "python":
        return run_process([sys.executable, script], scratch, env, b.where)
    return run_process(["bash", "-euo", "pipefail", script], scratch, env, b.where)


def scratch_folder(path):
    """A scratch folder with links to the repository's folders (commands from the root)."""
    os.makedirs(path)
    for name in sorted(os.listdir(SOURCE_DIR)):
        if name.startswith(".") or name in ("build", "out") or \
                not os.path.isdir(os.path.join(SOURCE_DIR, name)):
            continue
        os.symlink(os.path.join(SOURCE_DIR, name), os.path.join(path, name))
    return path


@pytest.mark.parametrize("doc", [rel(d) for d in doc_paths()])
def test_the_examples_of_a_doc_run_in_order(doc, tmp_path, cpp_programs, bin_dir, capsys):
    scratch = scratch_folder(str(tmp_path / "scratch"))
    env = tool_env(bin_dir)
    script_dir = str(tmp_path)
    failures, ran, skipped = [], 0, []
    for b in doc_blocks(os.path.join(SOURCE_DIR, doc)):
        if b.lang not in RUN:
            continue
        if b.skip is not None:
            skipped.append("%s: %s" % (b.where, b.skip))
            with capsys.disabled():
                print("\n  %-40s   skipped  %s" % (b.where, b.skip))
            continue
        start = time.monotonic()
        error = run_block(b, scratch, env, cpp_programs, script_dir)
        with capsys.disabled():
            print("\n  %-40s %6.1f s  %s" % (b.where, time.monotonic() - start,
                                            "ok" if error is None else error.split("\n")[0]))
        if error and error.startswith("skip: "):  # printed above
            skipped.append("%s: %s" % (b.where, error[6:]))
            continue
        ran += 1
        if error:
            failures.append(error)
            if os.environ.get("PAMCTL_DOCS_KEEP_GOING") != "1":
                break
    assert not failures, "\n\n".join(failures)
    if ran == 0 and skipped:
        pytest.skip("; ".join(skipped))
